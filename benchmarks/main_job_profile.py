"""Where the README's main job spends its time, and the floor the physics sets under it.
Prints figures; asserts nothing.

Runs ``bcfe identify``, ``bcfe fit-bound`` and ``bcfe run`` (the README's chain, default
options; the install is not part of it) as child processes into a temporary folder, and
prints per stage: the wall time, the CPU time of the stage's processes, the control ticks
the stage simulated and the physics floor ``ticks × (one bare mj_step) / workers`` — one
MuJoCo step per tick of the same model (the Indy7 scene with the plate), timed from a
compiled loop in this process before the stages run. The floor is a lower bound: identify's
ticks are the logged sweep rows (the gain probes before each sweep are not counted) and
every other part of a tick (controller, noise, recording) is left out.

    python benchmarks/main_job_profile.py [--workers N] [--keep DIR]
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bcfe_tools.parallel import default_workers


def bare_mj_step_s(steps: int = 40000) -> float:
    """CPU seconds per bare ``mj_step`` of the Indy7 scene with the plate, from a compiled loop
    (MuJoCo's C function by address, as benchmarks/bench_closed_loop.py times it)."""
    import mujoco

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_closed_loop import _mj_steps
    from bcfe_tools.config import default_config
    from bcfe_tools.plant import Plant, load_profile
    from bcfe_tools.plant import _kernels as pk
    from bcfe_tools.robot import load_robot
    from bcfe_tools.scenarios import build_scenario
    from bcfe_tools.scenarios.simulate import make_scene

    robot, cfg = load_robot("indy7"), default_config("indy7")
    sc = build_scenario("exp2", robot, duration=1.0)
    plant = Plant(robot, load_profile("indy7_default"), seed=0, scene=make_scene(sc, ideal=False),
                  rate_hz=cfg.control_rate_hz)
    d = mujoco.MjData(plant.model)
    MJ = pk.mj_pack(pk.mj_step_address(), plant.model, d, 1)
    _mj_steps(MJ, 10)
    best = np.inf
    for _ in range(3):
        mujoco.mj_resetData(plant.model, d)
        d.qpos[:] = sc.q0
        t0 = time.thread_time()
        _mj_steps(MJ, steps)
        best = min(best, time.thread_time() - t0)
    return best / steps


def _stage(cmd: list[str]) -> tuple[float, float]:
    """Run ``cmd``; (wall [s], CPU of the children [s]). Exits on a failed stage."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        sys.exit(f"{' '.join(cmd)} exited {r.returncode}:\n{r.stderr[-2000:]}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=default_workers(), help="--workers of identify and run")
    ap.add_argument("--keep", type=Path, default=None, help="write the stages' outputs here (default: a temporary folder)")
    a = ap.parse_args()
    step = bare_mj_step_s()
    work = a.keep or Path(tempfile.mkdtemp(prefix="bcfe-main-job-"))
    bcfe = [sys.executable, "-c", "from bcfe_cli.entry import main; main()"]
    w = ["--workers", str(a.workers)]
    rows = []
    wall, cpu = _stage([*bcfe, "identify", "--out", str(work / "identify"), *w])
    ident = json.loads((work / "identify" / "identification.json").read_text())
    import pyarrow.parquet as pq

    ticks = pq.ParquetFile(work / "identify" / "log.parquet").metadata.num_rows
    rows.append(("identify", wall, cpu, ticks, ident.get("timings_s", {})))
    wall, cpu = _stage([*bcfe, "fit-bound", str(work / "identify"), "--out", str(work / "fit-bound")])
    rows.append(("fit-bound", wall, cpu, 0, {}))
    wall, cpu = _stage([*bcfe, "run", "--config", str(work / "fit-bound"), "--out", str(work / "run"), *w])
    m = json.loads((work / "run" / "metrics.json").read_text())
    rate = float(m["control_rate_hz"])
    ticks = int(sum(round(r["duration_s"] * rate) * r["n_seeds"] for r in m["runs"]))
    rows.append(("run", wall, cpu, ticks, {"runs": len(m["runs"]), "seeds": m["n_seeds"]}))

    print(f"bare mj_step: {step * 1e6:.2f} us per tick; workers {a.workers}; load average "
          f"{os.getloadavg()[0]:.1f} at the end")
    print("| stage | wall [s] | CPU [s] | ticks simulated | physics floor [s] | wall / floor | notes |")
    print("|---|---|---|---|---|---|---|")
    for name, wall, cpu, ticks, notes in rows:
        floor = ticks * step / (a.workers if ticks else 1)
        ratio = f"{wall / floor:.1f}" if floor > 0 else "–"
        note = ", ".join(f"{k} {v:.1f}" if isinstance(v, float) else f"{k} {v}" for k, v in notes.items())
        print(f"| {name} | {wall:.1f} | {cpu:.1f} | {ticks} | {floor:.1f} | {ratio} | {note} |")
    total = sum(r[1] for r in rows)
    print(f"| all | {total:.1f} | {sum(r[2] for r in rows):.1f} | {sum(r[3] for r in rows)} | "
          f"{sum(r[3] for r in rows) * step / a.workers:.1f} | | |")
    if a.keep is None:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
