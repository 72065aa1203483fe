"""Why a bounded run does or does not come back within 2 mm after Exp2's push: the state of
the NRIC of eq. (3) on every joint before the push, at the release and after it.

For each run (the config's fitted bound and α = 15 by default), one seed of the full Exp2 on
the default Indy7 plant at the config's rate, recording the controller's nominal state q_n
every tick. At each time it prints, per joint: the real joint's offset from the ideal motion
q_r − q_ideal and the nominal plant's q_n − q_ideal [mrad], the integral ∫e_rn of eq. (3)
[mrad s], τ_a and the bound f [N m], and the TCP error [mm]. A real joint that stays off
while q_n is back on the ideal motion and |τ_a| < f is held there by the NRIC itself, not by
the bound: τ_a = K_c (ė + Kp e + KI ∫e) with a ∫e charged during the push points away from q_n
until KI e has unwound it.

    python -W ignore benchmarks/exp2_return_cause.py --config runs/<stamp>/fit-bound/bcfe.toml \\
        [--run fitted --run a15] [--seed 0] [--at 29 --at 31.4 ...]
"""
from __future__ import annotations

import argparse

import numpy as np

from bcfe_tools.config import load_config
from bcfe_tools.control import BoundedNric
from bcfe_tools.plant import load_profile
from bcfe_tools.robot import load_robot
from bcfe_tools.scenarios.registry import build_scenario
from bcfe_tools.scenarios.report import run_metrics
from bcfe_tools.scenarios.simulate import simulate
from bcfe_tools.scenarios.trace import bounded_run, fitted_run, ideal_run

RUNS = {"fitted": lambda: fitted_run("exp2"), "a15": lambda: bounded_run("exp2", 15.0),
        "a5": lambda: bounded_run("exp2", 5.0)}


def _recording(store: list):
    """A BoundedNric that appends the nominal state q_n [rad] each tick works with (before the
    tick advances it) to ``store``."""

    class Recording(BoundedNric):
        def step(self, t, q, dq, target):
            store.append(self.live("q_n").copy())
            return super().step(t, q, dq, target)

    return Recording


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", required=True)
    ap.add_argument("--run", action="append", choices=tuple(RUNS))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--at", action="append", type=float, help="times [s] to print (default: around the push)")
    args = ap.parse_args()
    robot, prof = load_robot("indy7"), load_profile("indy7_default")
    cfg = load_config(args.config)
    sc = build_scenario("exp2", robot)
    push = sc.push
    times = args.at or [push.t_start - 0.5, push.t_start + push.duration / 2, push.t_release,
                        push.t_release + 0.5, push.t_release + 1.5, sc.duration - 0.1]
    ideal = simulate(ideal_run("exp2"), sc, robot, cfg, prof, args.seed)
    dt = 1.0 / float(cfg.control_rate_hz)
    for run in args.run or ["fitted", "a15"]:
        qn: list = []
        tr = simulate(RUNS[run](), sc, robot, cfg, prof, args.seed, controller=_recording(qn))
        qn = np.array(qn)
        m = run_metrics(sc, tr, ideal)
        integral = np.cumsum(qn - tr.q, axis=0) * dt  # ∫e_rn as the tick integrates it (e = q_n − q_r)
        err = np.linalg.norm(tr.p - ideal.p, axis=1) * 1e3
        rt = m.get("return_time_s")
        print(f"\n{tr.spec.name} (seed {args.seed}): return within 2 mm "
              f"{'never' if rt is None else f'after {rt:.2f} s'}, final offset {1e3 * (m.get('final_offset_m') or np.nan):.2f} mm, "
              f"push {1e3 * m['push_displacement_m']:.1f} mm, peak plate {m.get('peak_plate_force_n') or np.nan:.1f} N")
        print("| t [s] | TCP err [mm] | joint | q_r − q_ideal [mrad] | q_n − q_ideal [mrad] | ∫e [mrad s] | τ_a [N m] | f [N m] |")
        print("|---|---|---|---|---|---|---|---|")
        for ts in times:
            i = min(int(np.searchsorted(tr.t, ts)), len(tr.t) - 1)
            for j, name in enumerate(tr.joint_names):
                print(f"| {tr.t[i]:.2f} | {err[i]:.2f} | {name} | {1e3 * (tr.q[i, j] - ideal.q[i, j]):+.2f} | "
                      f"{1e3 * (qn[i, j] - ideal.q[i, j]):+.3f} | {1e3 * integral[i, j]:+.1f} | {tr.tau_a[i, j]:+.2f} | "
                      f"{tr.bound[i, j]:.2f} |")


if __name__ == "__main__":
    main()
