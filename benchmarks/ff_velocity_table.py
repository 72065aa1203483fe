"""Feed-forward velocity table of docs/control.md: which velocity the friction
feed-forward τ̂_f(q̇) is evaluated at — the measured q̇_r (differenced, filtered encoder, with
the drive's noise and latency), the nominal plant's q̇_n, or the reference q̇_d (the desired
trajectory's joint velocity, J(q_n)⁻¹ v_d) — and the width w of its sign smoothing
tanh(q̇/w), against the measured velocity noise. Exp1 (tracking) and/or Exp2 (free motion,
plate contact, push) with the config's fitted bound and/or α = 15, medians and 95 %
intervals over the plant seeds; also the RMS of the command jitter (second difference of τ,
the 'hunting' symptom) of joint0 and the worst joint, and Exp2's peak plate force.

    python benchmarks/ff_velocity_table.py --config runs/<stamp>/fit-bound/bcfe.toml \\
        [--scenario exp1 --scenario exp2] [--ff nominal --ff reference] [--width 0.002 --width 0.01] \\
        [--run a15] [--seeds 5] [--duration SECONDS (default: the full scenario)] [--workers 2]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from bcfe_tools.config import default_config, load_config
from bcfe_tools.plant import Plant, load_profile
from bcfe_tools.robot import load_robot
from bcfe_tools.scenarios.registry import build_scenario
from bcfe_tools.scenarios.report import run_metrics
from bcfe_tools.scenarios.simulate import simulate
from bcfe_tools.scenarios.stats import median_ci
from bcfe_tools.scenarios.trace import bounded_run, fitted_run, ideal_run

RUNS = {"fitted": lambda sc: fitted_run(sc), "a15": lambda sc: bounded_run(sc, 15.0)}
_CACHE: dict = {}


def velocity_noise(robot, profile, rate_hz: float, seconds: float = 2.0) -> np.ndarray:
    """σ of the measured q̇ [rad/s] per joint with the arm held still by gravity
    compensation + a stiff joint PD on the true state (what the encoder path adds)."""
    from bcfe_tools.dynamics import RigidBody

    rb = RigidBody(robot)
    plant = Plant(robot, profile, seed=0, rate_hz=rate_hz)
    q0 = build_scenario("exp1", robot).q0
    plant.reset(q0)
    dq = []
    for _ in range(int(seconds * rate_hz)):
        q, v = plant.true_q, plant.true_dq
        m = plant.step(rb.gravity(q) + 2000.0 * (q0 - q) - 100.0 * v)
        dq.append(m.dq - plant.true_dq)
    return np.std(np.array(dq)[len(dq) // 2:], axis=0)


def _context(config, scenario: str, duration):
    key = (config, scenario, duration)
    if key not in _CACHE:
        robot, prof = load_robot("indy7"), load_profile("indy7_default")
        cfg = default_config("indy7") if config is None else load_config(config)
        sc = build_scenario(scenario, robot, **({} if duration is None else {"duration": duration}))
        ideal = simulate(ideal_run(scenario), sc, robot, cfg, prof, 0)
        _CACHE[key] = (robot, prof, cfg, sc, ideal)
    return _CACHE[key]


def job(item) -> dict:
    """One (config, scenario, duration, ff velocity, width, run, seed) simulation → its numbers."""
    config, scenario, duration, ffv, width, run, seed = item
    robot, prof, cfg, sc, ideal = _context(config, scenario, duration)
    tr = simulate(RUNS[run](scenario), sc, robot, cfg, prof, seed, ff_velocity=ffv, sign_width=width)
    m = run_metrics(sc, tr, ideal)
    jit = np.sqrt(np.mean(np.diff(tr.tau, 2, axis=0) ** 2, axis=0))
    return {"rms": m["rms_position_error_m"] * 1e3, "free": (m.get("rms_position_error_free_m") or np.nan) * 1e3,
            "plate": m.get("peak_plate_force_n") or np.nan, "jit0": float(jit[0]), "jitmax": float(jit.max()),
            "faults": int(tr.fault.sum())}


def _cell(values, fmt: str) -> str:
    m, lo, hi = median_ci(values)
    return f"{m:{fmt}} [{lo:{fmt}}, {hi:{fmt}}]"


def main() -> None:
    from bcfe_tools.parallel import parallel_map

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=None)
    ap.add_argument("--scenario", action="append", choices=("exp1", "exp2"))
    ap.add_argument("--ff", action="append", choices=("measured", "nominal", "reference"))
    ap.add_argument("--width", action="append", type=float)
    ap.add_argument("--run", action="append", choices=tuple(RUNS))
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--duration", type=float, default=None)
    ap.add_argument("--workers", type=int, default=1)
    args = ap.parse_args()
    scenarios = args.scenario or ["exp1"]
    ffs = args.ff or ["nominal", "measured", "reference"]
    widths = args.width or [0.002, 0.01, 0.05]
    runs = args.run or ["fitted", "a15"]
    robot, prof = load_robot("indy7"), load_profile("indy7_default")
    cfg = default_config("indy7") if args.config is None else load_config(args.config)
    sigma = velocity_noise(robot, prof, cfg.control_rate_hz)
    print("measured-velocity noise at rest [rad/s]:", np.array2string(sigma, precision=5))
    combos = [(s, f, w, r) for s in scenarios for f in ffs for w in widths for r in runs]
    items = [(args.config, s, args.duration, f, w, r, seed) for s, f, w, r in combos for seed in range(args.seeds)]
    t0 = time.perf_counter()
    out = parallel_map(job, items, workers=args.workers, label="run")
    print("| scenario | ff velocity | sign width w [rad/s] | run | RMS pos [mm] | RMS pos free [mm] | "
          "peak plate [N] | joint0 Δ²τ RMS [N m] | worst joint Δ²τ RMS [N m] | fault ticks |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for i, (s, f, w, r) in enumerate(combos):
        res = out[i * args.seeds:(i + 1) * args.seeds]
        col = {k: [x[k] for x in res] for k in res[0]}
        plate = _cell(col["plate"], ".1f") if s == "exp2" else "–"
        free = _cell(col["free"], ".3f") if s == "exp2" else "–"
        print(f"| {s} | {f} | {w:g} | {r} | {_cell(col['rms'], '.3f')} | {free} | {plate} | "
              f"{_cell(col['jit0'], '.3f')} | {_cell(col['jitmax'], '.3f')} | {sum(col['faults'])} |", flush=True)
    dur = "full" if args.duration is None else f"first {args.duration:g} s"
    print(f"{args.seeds} seeds, {dur}, config {args.config or 'bundled defaults'}, {cfg.control_rate_hz:g} Hz, "
          f"{args.workers} workers; wall {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
