"""Benchmark and accuracy table of `bcfe identify` (docs/identify.md).

Runs the full 6-joint `bcfe identify` with defaults on a plant profile, prints the wall
time split into simulation and fitting, then compares the fit with the profile's ground
truth (this script, like the accuracy tests, may read the profile):

- LuGre Fc, Fs, σ2 (target within 5 %), vs (20 %), σ0 (30 %), σ1 (no target) per joint;
- the static model's RMS residual over the plateau means against the RMS residual of the
  same model fitted (same code) to the noise-free true steady-state curve at the same
  plateau velocities (target ratio ≤ 1.5).

    python benchmarks/bench_identify.py [--robot indy7] [--plant indy7_default] [--workers 2] [--seed 0]
    python benchmarks/bench_identify.py --robot ur5 --from DIR   # the table of an existing identify output
    python benchmarks/bench_identify.py --sweeps [--joints joint0,joint5]   # + the sweep loops timed

With ``--sweeps`` it first times each joint's simulated sweep (``sweep.sweep_joint``, default
design) with the compiled tick loop and with the Python loop in this process, one after the
other, and prints both times, their ratio and whether the two logs are bit-identical.
"""
from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app
from bcfe_tools.friction import lugre_steady_state
from bcfe_tools.identify.fit_steady import fit_static
from bcfe_tools.plant import load_profile

TARGETS = {"Fc": 5.0, "Fs": 5.0, "sigma2": 5.0, "vs": 20.0, "sigma0": 30.0, "sigma1": None}


def accuracy(doc: dict, profile) -> list[dict]:
    """Per joint: relative errors [%] of the LuGre parameters and the static RMS ratio."""
    rows = []
    for name, j in doc["joints"].items():
        truth = profile.joints[name]
        err = {k: 100.0 * (j["lugre"][k] - getattr(truth, k)) / getattr(truth, k) for k in TARGETS}
        v = np.array([p["velocity"] for p in j["plateaus"]])
        f_true = lugre_steady_state(v, truth.Fc, truth.Fs, truth.vs, truth.sigma2)
        best = fit_static(v, f_true, name)
        rows.append({"joint": name, **err, "static_rms": j["static_rms"], "static_rms_true": best.rms,
                     "ratio": j["static_rms"] / best.rms})
    return rows


def time_fits(log_path: Path, doc: dict) -> dict[str, float]:
    """Median wall time [s] of each fit on joint0's data of the run (the same calls as the pipeline)."""
    from bcfe_tools.identify.fit_presliding import fit_presliding
    from bcfe_tools.identify.fit_steady import fit_lugre_steady
    from bcfe_tools.identify.log import Log, read_log
    from bcfe_tools.identify.pipeline import identify_joint
    from bcfe_tools.identify.samples import friction_samples
    from bcfe_tools.robot import load_robot

    robot = load_robot(doc["robot"])
    log = read_log(log_path, robot)
    name = next(iter(doc["joints"]))
    s = friction_samples(Log(t=log.t, joints={name: log.joints[name]}), robot)[name]
    ji = identify_joint(name, s)
    v = np.array([p.velocity for p in ji.points])
    f = np.array([p.friction for p in ji.points])
    segs = [(s.t[a.start:a.stop], s.q[a.start:a.stop], s.friction[a.start:a.stop]) for a in ji.presliding_segments]
    calls = {f"static ({len(v)} plateaus)": lambda: fit_static(v, f, name),
             "LuGre steady state": lambda: fit_lugre_steady(v, f, name),
             f"LuGre presliding ({sum(len(x[0]) for x in segs)} samples)":
                 lambda: fit_presliding(segs, ji.lugre_steady.params, name)}
    out = {}
    for label, call in calls.items():
        ts = []
        for _ in range(3):
            t0 = time.perf_counter()
            call()
            ts.append(time.perf_counter() - t0)
        out[f"{name} {label}"] = float(np.median(ts))
    return out


def load_average() -> str:
    """The 1, 5 and 15-min load averages of /proc/loadavg ("n/a" where there is none)."""
    try:
        return " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "n/a"


def time_sweeps(robot_name: str, plant: str, joints: list[str] | None, seed: int) -> None:
    """Per joint: wall time [s] of the sweep with the compiled and with the Python tick loop."""
    from bcfe_tools.identify.design import SweepDesign
    from bcfe_tools.identify.sweep import sweep_joint
    from bcfe_tools.robot import load_robot

    robot, profile = load_robot(robot_name), load_profile(plant)
    names = joints or list(robot.joint_names)
    tiny = SweepDesign(n_speeds=2, plateau_s=0.1, centres=1, probe_levels=1, probe_s=0.2, ramp_s=0.1)
    for mode in ("compiled", "python"):  # compile / load the kernels outside the timings
        sweep_joint(robot, profile, 0, tiny, seed, loop_mode=mode)
    print(f"sweep tick loop per joint ({robot_name}, {plant}, default design, seed {seed}; wall [s]):")
    print("joint     ticks   compiled   python   python/compiled  same log")
    tot = {"compiled": 0.0, "python": 0.0}
    for name in names:
        k = robot.joint_index(name)
        logs, wall = {}, {}
        for mode in ("compiled", "python"):
            t0 = time.perf_counter()
            logs[mode] = sweep_joint(robot, profile, k, SweepDesign(), seed, loop_mode=mode)
            wall[mode] = time.perf_counter() - t0
            tot[mode] += wall[mode]
        a, b = logs["compiled"], logs["python"]
        same = np.array_equal(a.t, b.t) and all(
            np.array_equal(getattr(a.joints[j], f), getattr(b.joints[j], f))
            for j in robot.joint_names for f in ("q", "dq", "tau", "temp"))
        print(f"{name:8s} {a.t.size:6d} {wall['compiled']:10.2f} {wall['python']:8.2f} "
              f"{wall['python'] / wall['compiled']:17.2f}  {'yes' if same else 'NO'}")
    print(f"{'all':8s} {'':6s} {tot['compiled']:10.2f} {tot['python']:8.2f} {tot['python'] / tot['compiled']:17.2f}"
          f"  (load average {load_average()})")


def print_table(rows: list[dict], title: str) -> bool:
    print(f"\n{title}")
    head = "joint    " + " ".join(f"{k:>8s}" for k in TARGETS) + "  static_rms  true_fit_rms  ratio"
    print(head)
    ok = True
    for r in rows:
        cells = []
        for k, lim in TARGETS.items():
            bad = lim is not None and abs(r[k]) > lim
            ok &= not bad
            cells.append(f"{r[k]:+7.1f}{'!' if bad else ' '}")
        bad = r["ratio"] > 1.5
        ok &= not bad
        print(f"{r['joint']:8s} " + " ".join(cells) +
              f"  {r['static_rms']:10.3f}  {r['static_rms_true']:12.3f}  {r['ratio']:5.2f}{'!' if bad else ''}")
    print("targets: Fc, Fs, sigma2 ±5 %, vs ±20 %, sigma0 ±30 %, ratio ≤ 1.5 ('!' marks a miss)")
    return ok


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="indy7")
    ap.add_argument("--plant", default=None, help="plant profile (default: <robot>_default)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sweeps", action="store_true",
                    help="first time each joint's sweep with the compiled and the Python tick loop")
    ap.add_argument("--joints", default=None, help="with --sweeps: comma-separated joints to time (default all)")
    ap.add_argument("--from", dest="src", type=Path, default=None,
                    help="compare this identify output folder's identification.json instead of running identify")
    args = ap.parse_args()
    plant = args.plant or f"{args.robot}_default"
    if args.src is not None:
        doc = json.loads((args.src / "identification.json").read_text())
        ok = print_table(accuracy(doc, load_profile(plant)), f"accuracy of {args.src} against {plant}")
        print("plateaus: " + ", ".join(f"{n} {j['n_plateaus']}" for n, j in doc["joints"].items()))
        print("all targets met" if ok else "some targets missed")
        return
    if args.sweeps:
        time_sweeps(args.robot, plant, args.joints.split(",") if args.joints else None, args.seed)
    load = load_average()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "identify"
        t0, c0 = time.perf_counter(), time.process_time()
        code = run_guarded(app, ["identify", "--robot", args.robot, "--plant", plant, "--workers", str(args.workers),
                                 "--seed", str(args.seed), "--out", str(out)])
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        if code != 0:
            raise SystemExit(f"bcfe identify failed with exit code {code}")
        doc = json.loads((out / "identification.json").read_text())
        fit_times = time_fits(out / "log.parquet", doc)
    t = doc["timings_s"]
    print(f"bcfe identify --robot {args.robot} --plant {plant} --workers {args.workers}: wall {wall:.1f} s, "
          f"CPU of this process {cpu:.1f} s (simulation {t['simulation']:.1f} s, fitting {t['fitting']:.1f} s "
          f"of which friction samples "
          f"{t['friction_samples']:.1f} s; targets: total ≤ 60 s, fitting ≤ 10 s); "
          f"load average before {load}, after {load_average()}")
    print("per-joint fit times (median of 3 calls, this machine): " + "; ".join(
        f"{k} {1e3 * v:.0f} ms" for k, v in fit_times.items()))
    print("sweep damping check (gain on the swept joint's PID, Kd [N m s/rad], probe trials): " + "; ".join(
        f"{j} x{sw['gain']:.3g} Kd {sw['kd']:.3g} ({len(sw['damping_trials'])}"
        f"{'' if sw['damping_accepted'] else ', not accepted'})" for j, sw in doc.get("sweep", {}).items()))
    ok = print_table(accuracy(doc, load_profile(plant)), f"accuracy against {plant}")
    print("all targets met" if ok else "some targets missed")


if __name__ == "__main__":
    main()
