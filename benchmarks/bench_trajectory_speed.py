"""Trajectory mode's wall time on a long excitation log of a 7-joint arm, before and after its
speed-ups, in the same run: the friction fits' NLPs built with scalar (SX) expressions and the
consistency solve started from the prior ("before"), against vector (MX) expressions with a
QR-reduced grid start and the consistency solve warm-started from the unconstrained least
squares ("after"). Prints both times, their ratio and the largest differences of the results.

    python benchmarks/bench_trajectory_speed.py [--robot panda] [--duration 120] [--seed 0]

The log is tests/synthlogs.arm_excitation (τ = RNEA of the model + the static-model truth +
noise, q̇ noise 1e-3 rad/s, τ noise 0.05 N m), read through read_log.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import synthlogs as S  # noqa: E402


def _run(log, rob, fast: bool):
    from bcfe_tools.identify import fit_steady
    from bcfe_tools.identify.trajectory import identify_trajectory

    saved = fit_steady.LARGE_N
    fit_steady.LARGE_N = saved if fast else 10 ** 12
    try:
        t0 = time.perf_counter()
        joints, rep = identify_trajectory(log, rob, warm_start=fast)
        return time.perf_counter() - t0, joints, rep
    finally:
        fit_steady.LARGE_N = saved


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--robot", default="panda")
    ap.add_argument("--duration", type=float, default=120.0)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    from bcfe_tools.identify.log import read_log
    from bcfe_tools.robot import load_robot

    rob = load_robot(a.robot)
    frame = S.arm_excitation(rob, a.duration, a.seed)
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "excitation.parquet"
        frame.to_parquet(path, index=False)
        log = read_log(path, rob)
    print(f"{a.robot}: {rob.n} joints, {a.duration:g} s at 1 kHz ({len(log)} samples)")
    t_after, j_after, r_after = _run(log, rob, True)
    t_before, j_before, r_before = _run(log, rob, False)
    print(f"before (SX fits, consistency from the prior): {t_before:.1f} s ({r_before.consistency_status})")
    print(f"after  (MX fits, warm-started consistency):   {t_after:.1f} s ({r_after.consistency_status})")
    print(f"speed-up: {t_before / t_after:.2f}x")
    print("joint            Fc truth  Fc before  Fc after   |ΔFc|    |ΔFv1|   fit rms before / after [N m]")
    for nm in rob.joint_names:
        b, f = j_before[nm].static.params, j_after[nm].static.params
        print(f"{nm:16s} {S.TRUTH['Fc']:8.4f} {b['Fc']:10.5f} {f['Fc']:9.5f} {abs(b['Fc'] - f['Fc']):8.2e} "
              f"{abs(b['Fv1'] - f['Fv1']):8.2e}   {r_before.fit_rms[nm]:.5f} / {r_after.fit_rms[nm]:.5f}")
    diff = np.max([abs(r_before.fit_rms[n] - r_after.fit_rms[n]) for n in rob.joint_names])
    print(f"largest fit-rms difference: {diff:.2e} N m")


if __name__ == "__main__":
    main()
