"""Feed-forward velocity table of docs/control.md: which velocity the friction
feed-forward τ̂_f(q̇) is evaluated at — the measured q̇_r (differenced, filtered encoder, with
the drive's noise and latency), the nominal plant's q̇_n — and the width w of its sign
smoothing tanh(q̇/w), against the measured velocity noise. Exp1 with the config's fitted
bound (and α = 15), medians and 95 % intervals over the plant seeds; also the RMS of
joint0's command jitter (second difference of τ, the 'hunting' symptom).

    python benchmarks/ff_velocity_table.py --config runs/<stamp>/fit-bound/bcfe.toml \
        [--seeds 5] [--duration 12]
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=None)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--duration", type=float, default=12.0)
    args = ap.parse_args()
    robot, prof = load_robot("indy7"), load_profile("indy7_default")
    cfg = default_config("indy7") if args.config is None else load_config(args.config)
    sigma = velocity_noise(robot, prof, cfg.control_rate_hz)
    print("measured-velocity noise at rest [rad/s]:", np.array2string(sigma, precision=5))
    sc = build_scenario("exp1", robot, duration=args.duration)
    ideal = simulate(ideal_run("exp1"), sc, robot, cfg, prof, 0)
    t0 = time.perf_counter()
    print("| ff velocity | sign width w [rad/s] | run | RMS pos [mm] | joint0 Δ²τ RMS [N m] | fault ticks |")
    print("|---|---|---|---|---|---|")
    for ffv in ("nominal", "measured"):
        for width in (0.002, 0.01, 0.05):
            for spec in (fitted_run("exp1"), bounded_run("exp1", 15.0)):
                rms, jit, faults = [], [], 0
                for seed in range(args.seeds):
                    tr = simulate(spec, sc, robot, cfg, prof, seed, ff_velocity=ffv, sign_width=width)
                    rms.append(run_metrics(sc, tr, ideal)["rms_position_error_m"] * 1e3)
                    jit.append(float(np.sqrt(np.mean(np.diff(tr.tau[:, 0], 2) ** 2))))
                    faults += int(tr.fault.sum())
                (m, lo, hi), (mj, lj, hj) = median_ci(rms), median_ci(jit)
                print(f"| {ffv} | {width:g} | {spec.name} | {m:.3f} [{lo:.3f}, {hi:.3f}] | "
                      f"{mj:.3f} [{lj:.3f}, {hj:.3f}] | {faults} |", flush=True)
    print(f"{args.seeds} seeds, Exp1 first {args.duration:g} s, config {args.config or 'bundled defaults'}, "
          f"{cfg.control_rate_hz:g} Hz; wall {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
