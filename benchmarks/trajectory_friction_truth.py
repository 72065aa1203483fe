"""Where trajectory mode's friction samples differ from the plant's nominal friction, with the
plant's ground truth (docs/identify.md section 6).

    python benchmarks/trajectory_friction_truth.py [--duration 30] [--seed 0] [--plant indy7_default]

Runs bench_trajectory.py's Fourier excitation on the plant, recording every step's ground
truth (true q, q̇, applied friction, temperature, applied torque, MuJoCo's q̈), identifies
it in trajectory mode (default, true model), and prints per joint and |q̇| bin (log-spaced,
0.03 rad/s to the 99th percentile) the mean friction relative to the plant's *nominal*
steady curve (the profile's LuGre Fc, Fs, vs, σ2 at the reference temperature, no load, no
ripple), in % of it:

- est: trajectory mode's friction samples τ − Y_B β, offset removed;
- true: the friction the plant applied at those samples;
- steady: the plant's steady friction law at the sample's true state (q, q̇, temperature,
  link-side load τ_applied − τ_f − J_rotor q̈, unlagged), and its parts thermal / load /
  ripple (each effect alone on the nominal curve);
- est−true (what filtering, q̈ and the inertial parameters cost) and true−steady (the
  friction's own dynamics: bristles, presliding after reversals).

The plant is used for ground truth only; identification sees the log.
"""
from __future__ import annotations

import argparse

import numpy as np


def steady_law(jt, q, v, temp, load, t_ref, thermal=True, load_on=True, ripple=True):
    """The plant's steady friction [N m] at velocity v with its effects (docs/plant.md's laws)."""
    scale = np.ones_like(v)
    if ripple:
        scale = scale + jt.ripple1 * np.sin(q + jt.ripple1_phase) + jt.ripple2 * np.sin(2 * q + jt.ripple2_phase)
    s2 = jt.sigma2 * np.ones_like(v)
    if thermal:
        dT = temp - t_ref
        scale = scale * (1 - jt.temp_coeff_coulomb * dT)
        s2 = s2 * (1 - jt.temp_coeff_viscous * dT)
    extra = jt.load_coeff * np.abs(load) if load_on else 0.0
    fc, fs = jt.Fc * scale + extra, jt.Fs * scale + extra
    return np.sign(v) * (fc + (fs - fc) * np.exp(-(v / jt.vs) ** 2)) + s2 * v


def run_with_truth(robot, profile, design, seed):
    """run_excitation with every step's ground truth recorded: (log, truth (T, 6, n)), the rows
    true q, true q̇, friction, temperature, link-side load, applied torque."""
    from bcfe_tools.identify.excitation import run_excitation

    rows = []

    def record(i, plant):
        arm = np.asarray(plant.model.dof_armature, float)
        tf, ta = plant.friction_torque, plant.applied_torque
        rows.append((plant.true_q, plant.true_dq, tf, plant.temperature, ta - tf - arm * plant.data.qacc, ta))

    log = run_excitation(robot, profile, design, seed=seed, on_step=record)
    return log, np.array(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=30.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--plant", default="indy7_default")
    args = ap.parse_args()

    from bcfe_tools.identify.excitation import Excitation
    from bcfe_tools.identify.trajectory import REVERSAL_SPEED, identify_trajectory
    from bcfe_tools.plant import load_profile
    from bcfe_tools.robot import load_robot

    robot = load_robot("indy7")
    profile = load_profile(args.plant)
    t_ref = profile.thermal.reference
    log, truth = run_with_truth(robot, profile, Excitation(duration=args.duration, seed=args.seed), args.seed)
    joints, _ = identify_trajectory(log, robot)
    print(f"plant {args.plant}, {args.duration:g} s excitation, seed {args.seed}; mean friction in % of the "
          "nominal steady curve at the sample's filtered speed")
    for k, nm in enumerate(robot.joint_names):
        ji, jt = joints[nm], profile.joints[nm]
        s = ji.samples
        idx = np.searchsorted(log.t, s.t - 1e-9)  # the 100-Hz samples' rows of the log
        q, v, tf, temp, load = (truth[idx, a, k] for a in range(5))
        vf = s.dq
        f_est = s.friction - ji.offset
        nom = steady_law(jt, q, vf, temp, load, t_ref, thermal=False, load_on=False, ripple=False)
        full = steady_law(jt, q, v, temp, load, t_ref)
        parts = {key: steady_law(jt, q, v, temp, load, t_ref, **{o: o == key for o in ("thermal", "load_on", "ripple")})
                 - steady_law(jt, q, v, temp, load, t_ref, thermal=False, load_on=False, ripple=False)
                 for key in ("thermal", "load_on", "ripple")}
        moving = np.abs(vf) >= REVERSAL_SPEED
        hi = float(np.percentile(np.abs(log.joints[nm].dq), 99))
        edges = np.geomspace(REVERSAL_SPEED, hi, 9)
        print(f"\n{nm}: temperature {temp[moving].min():.2f}-{temp[moving].max():.2f} °C, |load| mean "
              f"{np.abs(load[moving]).mean():.2f} N m")
        print(f"  {'|q̇| bin [rad/s]':>16} {'n':>5} {'est':>6} {'true':>6} {'steady':>6} | {'therm':>6} {'load':>6} "
              f"{'ripple':>6} | {'est−true':>8} {'true−steady':>11}")
        for a, b in zip(edges[:-1], edges[1:]):
            sel = moving & (np.abs(vf) >= a) & (np.abs(vf) < b)
            if sel.sum() < 5:
                continue
            sg, ref = np.sign(vf[sel]), np.mean(np.abs(nom[sel]))
            pct = lambda x: 100 * np.mean(sg * x[sel]) / ref  # noqa: E731
            print(f"  {a:7.3f} – {b:<6.3f} {int(sel.sum()):5d} {pct(f_est) - 100:+6.2f} {pct(tf) - 100:+6.2f} "
                  f"{pct(full) - 100:+6.2f} | {pct(parts['thermal']):+6.2f} {pct(parts['load_on']):+6.2f} "
                  f"{pct(parts['ripple']):+6.2f} | {pct(f_est - tf):+8.2f} {pct(tf - full):+11.2f}")


if __name__ == "__main__":
    main()
