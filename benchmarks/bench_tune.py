"""`bcfe tune` scaling: runs per second with 1 and 2 workers, local processes and Ray.

Workload: the study's runs (adapter ``run_scenario``) of ``--candidates`` constant-bound
candidates α·w on the bundled defaults, Exp1 and Exp2 each, seed 0, at ``--speed`` — the
same tasks for every engine and worker count, no cache. Each figure includes the worker
start-up (spawn, imports, the first ideal motion per worker); Ray's instance start-up
(``ray.init``) is timed separately and not included. The results of every configuration are
checked equal to the first one's. Prints figures; asserts nothing about speed.

    python benchmarks/bench_tune.py [--candidates 4] [--speed 0.06]
"""
from __future__ import annotations

import argparse
import time

from bcfe_tools.config import default_config
from bcfe_tools.parallel import parallel_map
from bcfe_tools.studies.adapter import RunTask, StudyScenarios, run_scenario
from bcfe_tools.studies.candidates import alpha_candidate


def tasks(n: int, speed: float) -> list[RunTask]:
    base = default_config("indy7")
    cands = [alpha_candidate(base, a) for a in [5.0 * (k + 1) for k in range(n)]]
    return [RunTask(c.name, c.toml, c.mode, sc, 0, StudyScenarios(speed=speed)) for c in cands for sc in ("exp1", "exp2")]


def timed(items, workers: int, engine: str) -> tuple[float, list]:
    t0 = time.perf_counter()
    out = parallel_map(run_scenario, items, workers=workers, engine=engine, label="run")
    return time.perf_counter() - t0, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--candidates", type=int, default=4)
    ap.add_argument("--speed", type=float, default=0.06)
    a = ap.parse_args()
    items = tasks(a.candidates, a.speed)
    print(f"{len(items)} runs ({a.candidates} candidates x exp1, exp2) at {a.speed} m/s")
    ref = None
    rows = []
    for engine in ("local", "ray"):
        for workers in (1, 2):
            init = 0.0
            if engine == "ray":
                import ray

                t0 = time.perf_counter()
                ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
                init = time.perf_counter() - t0
            try:
                wall, out = timed(items, workers, engine)
            finally:
                if engine == "ray":
                    ray.shutdown()
            same = "reference" if ref is None else ("identical" if out == ref else "DIFFERENT")
            ref = out if ref is None else ref
            rows.append((engine, workers, wall, len(items) / wall, init, same))
            print(f"  {engine:5s} workers={workers}: {wall:6.1f} s, {len(items) / wall:5.2f} runs/s"
                  + (f" (ray.init {init:.1f} s not included)" if engine == "ray" else "") + f", results {same}")
    base = {e: r for e, w, _, r, _, _ in rows if w == 1}
    for e, w, _, r, _, _ in rows:
        if w == 2:
            print(f"  {e}: 2 workers / 1 worker = {r / base[e]:.2f}x")


if __name__ == "__main__":
    main()
