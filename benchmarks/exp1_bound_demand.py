"""What Exp1 asks of the compensation, per joint, against the fitted bound f_i(|q̇|): how often
the λ law clips τ_a, what the real plant's friction leaves to the compensation once the
feed-forward has applied, and which friction effect that excess comes from.

One seed of Exp1 on the default Indy7 plant (drive noise on) at the config's rate, with the
config's fitted bound (``--scale joint1=1.682`` multiplies one joint's table first; repeat it
for several joints), in the Python loop with a recording plant and controller. Per tick and
joint it keeps the controller's τ_a, f(|q̇|) and τ̂_f, and the plant's true friction τ_f with
the state it was computed from (true q, q̇, the lagged link-side load τ_L, the temperature).
This is an analysis script: it reads the plant profile (ground truth) to split τ_f into the
profile's terms (bcfe_tools/plant/_kernels.py ``friction_pre``):

    τ_f = [Fc + (Fs − Fc) e^{−(q̇/vs)²}] sign(q̇) + σ2 q̇          base (the profile's nominal law)
        + k_L |τ_L| sign(q̇)                                        load-dependent Coulomb
        + [Fc + (Fs − Fc) e^{−(q̇/vs)²}] ripple(q) sign(q̇)          position ripple
        + (thermal drift)                                           the rest of the steady state
        + (τ_f − its steady state at the true q̇)                   LuGre dynamics (presliding, reversals)

and the demand d = τ_f − τ̂_f = misfit r + sign deficit + ff velocity + load + ripple + thermal
+ dynamics, with r = base − τ_model(q̇, exact sign) at the true q̇ (what fit-bound's table g
bounds), the sign deficit τ_model(q̇, exact sign) − τ_model(q̇, tanh(q̇/w)) (what the tick's
smoothed sign withholds) and ff velocity = τ̂_f at the true q̇ − τ̂_f as the tick computed it
(at the nominal plant's velocity). For each
part it prints its mean of |part| on the ticks where |d| > f, and its signed mean there
projected on sign(d) (what it contributes to the excess).

    python -W ignore benchmarks/exp1_bound_demand.py --config runs/<stamp>/fit-bound/bcfe.toml \\
        [--duration 20] [--seed 0] [--scale joint1=1.682] [--rms-only] [--effects-off load_dependent_coulomb,ripple]

``--rms-only`` runs the compiled loop without recording (for the ablation table) and prints
the Exp1 RMS against the ideal motion and the clip fraction per joint; with ``--scenario exp2``
(``--rms-only`` only) it prints `bcfe run`'s Exp2 peak plate force, push displacement and return
time for the same table instead.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

import bcfe_tools.plant as plant_mod
from bcfe_tools.bounds.demand import tick_feedforward
from bcfe_tools.config import BoundTable, load_config
from bcfe_tools.control import BoundedNric
from bcfe_tools.plant import _kernels as kern
from bcfe_tools.plant import load_profile
from bcfe_tools.robot import load_robot
from bcfe_tools.scenarios.registry import build_scenario
from bcfe_tools.scenarios.report import run_metrics
from bcfe_tools.scenarios.simulate import simulate
from bcfe_tools.scenarios.trace import fitted_run, ideal_run

PARTS = ("misfit r", "sign deficit", "ff velocity", "load Coulomb", "ripple", "thermal", "LuGre dynamics")


def scaled(cfg, factors: dict[str, float]):
    """``cfg`` with joint j's bound table × factors[j]."""
    bound = dict(cfg.bound)
    for j, s in factors.items():
        b = bound[j]
        bound[j] = BoundTable(np.asarray(b.velocity, float), s * np.asarray(b.value, float))
    return cfg.replace(bound=bound)


def recording_plant(store: list):
    """A Plant that appends (τ_f, τ_L, T, q, q̇) of each control period after stepping."""

    class Recording(plant_mod.Plant):
        def step(self, tau_cmd):
            m = super().step(tau_cmd)
            S = self._S
            store.append((S[kern.S_TAUF].copy(), S[kern.S_LOAD].copy(), S[kern.S_T].copy(),
                          self.data.qpos.copy(), self.data.qvel.copy()))
            return m

    return Recording


def recording_controller(store: list):
    """A BoundedNric that appends the tick's τ̂_f after each step."""

    class Recording(BoundedNric):
        def step(self, t, q, dq, target):
            out = super().step(t, q, dq, target)
            store.append(self.live("tau_ff").copy())
            return out

    return Recording


def steady_parts(prof, names, q, v, load, temp):
    """The profile's steady-state friction split into (base, load, ripple, thermal) [N m], (T, n)."""
    eff = prof.effects
    out = [np.zeros_like(v) for _ in range(4)]
    t_ref = prof.thermal.reference
    for i, j in enumerate(names):
        p = prof.joints[j]
        sgn = np.sign(v[:, i])
        st = np.exp(-(v[:, i] / p.vs) ** 2)
        level = p.Fc + (p.Fs - p.Fc) * st
        rip = (p.ripple1 * np.sin(q[:, i] + p.ripple1_phase) + p.ripple2 * np.sin(2 * q[:, i] + p.ripple2_phase)
               if eff.ripple else 0.0)
        cT = 1.0 - p.temp_coeff_coulomb * (temp[:, i] - t_ref) if eff.thermal else 1.0
        s2 = p.sigma2 * (1.0 - p.temp_coeff_viscous * (temp[:, i] - t_ref)) if eff.thermal else p.sigma2
        extra = p.load_coeff * np.abs(load[:, i]) if eff.load_dependent_coulomb else 0.0
        full = (level * (1.0 + rip) * cT + extra) * sgn + s2 * v[:, i]
        base = level * sgn + p.sigma2 * v[:, i]
        out[0][:, i] = base
        out[1][:, i] = extra * sgn
        out[2][:, i] = level * rip * sgn
        out[3][:, i] = full - base - out[1][:, i] - out[2][:, i]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", required=True)
    ap.add_argument("--duration", type=float, default=None, help="Exp1 length [s] (default: the full rectangle)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--scale", action="append", default=[], help="JOINT=FACTOR: that joint's bound × FACTOR")
    ap.add_argument("--rms-only", action="store_true")
    ap.add_argument("--scenario", choices=("exp1", "exp2"), default="exp1", help="exp2: with --rms-only only")
    ap.add_argument("--effects-off", default="", help="plant effects switched off, comma-separated "
                    "(load_dependent_coulomb, ripple, thermal): which of them the excess needs")
    ap.add_argument("--v-rest", type=float, default=0.005,
                    help="true |q̇| below which a tick counts as at rest or reversing [rad/s] (default 0.005)")
    args = ap.parse_args()
    robot, prof = load_robot("indy7"), load_profile("indy7_default")
    if args.effects_off:
        prof = prof.with_effects(**{e: False for e in args.effects_off.split(",")})
    cfg = scaled(load_config(args.config), {k: float(v) for k, v in (s.split("=") for s in args.scale)})
    sc = build_scenario("exp1", robot, **({} if args.duration is None else {"duration": args.duration}))
    ideal = simulate(ideal_run("exp1"), sc, robot, cfg, prof, args.seed)
    names = robot.joint_names
    t0 = time.perf_counter()
    if args.scenario == "exp2":
        if not args.rms_only:
            raise SystemExit("--scenario exp2 needs --rms-only")
        sc2 = build_scenario("exp2", robot)
        tr = simulate(fitted_run("exp2"), sc2, robot, cfg, prof, args.seed)
        m = run_metrics(sc2, tr, simulate(ideal_run("exp2"), sc2, robot, cfg, prof, args.seed))
        rt = m.get("return_time_s")
        print(f"scale {' '.join(args.scale) or 'none'}: Exp2 peak plate {m['peak_plate_force_n']:.1f} N, push "
              f"{1e3 * m['push_displacement_m']:.1f} mm, return {'never' if rt is None else f'{rt:.3f} s'} "
              f"(seed {args.seed})")
        return
    if args.rms_only:
        tr = simulate(fitted_run("exp1"), sc, robot, cfg, prof, args.seed)
        m = run_metrics(sc, tr, ideal)
        clip = np.mean(np.abs(tr.tau_a) > tr.bound * (1 + 1e-9), axis=0)
        print(f"scale {' '.join(args.scale) or 'none'}{'; off: ' + args.effects_off if args.effects_off else ''}: Exp1 RMS {1e3 * m['rms_position_error_m']:.3f} mm; clipped "
              + ", ".join(f"{j} {100 * c:.1f} %" for j, c in zip(names, clip))
              + f" (seed {args.seed}, {sc.duration:g} s, wall {time.perf_counter() - t0:.0f} s)")
        return
    prec, crec = [], []
    orig = plant_mod.Plant
    plant_mod.Plant = recording_plant(prec)
    try:
        tr = simulate(fitted_run("exp1"), sc, robot, cfg, prof, args.seed, controller=recording_controller(crec),
                      loop="python")
    finally:
        plant_mod.Plant = orig
    m = run_metrics(sc, tr, ideal)
    T = len(tr.t)
    # the plant's record is of the step after tick k (it produced the measurement of tick k+1):
    # align tick k's commanded compensation with the friction of the step it was applied over
    tau_f, load, temp, q, v = (np.array([r[k] for r in prec]) for k in range(5))
    ff = np.array(crec)[: T - 1]
    tau_a, f, dqm = tr.tau_a[: T - 1], tr.bound[: T - 1], tr.dq[: T - 1]
    d = tau_f - ff
    base, lpart, rpart, tpart = steady_parts(prof, names, q, v, load, temp)
    dyn = tau_f - (base + lpart + rpart + tpart)
    exact, smooth = np.zeros_like(v), np.zeros_like(v)
    for i, j in enumerate(names):  # the config's model at the true velocity: exact sign, the tick's tanh sign
        par = cfg.friction[j]
        exact[:, i] = par.steady_state(v[:, i], sign=np.sign(v[:, i]))
        smooth[:, i] = tick_feedforward(par, v[:, i])
    parts = (base - exact, exact - smooth, smooth - ff, lpart, rpart, tpart, dyn)
    clip = np.abs(tau_a) > f * (1 + 1e-9)
    over = np.abs(d) > f
    rest = np.abs(v) < args.v_rest
    print(f"Exp1, fitted bound{' scaled ' + ' '.join(args.scale) if args.scale else ''}, seed {args.seed}, "
          f"{sc.duration:g} s, {cfg.control_rate_hz:g} Hz: RMS {1e3 * m['rms_position_error_m']:.3f} mm "
          f"(wall {time.perf_counter() - t0:.0f} s)\n")
    print("| joint | clipped ticks | |d| > f (of which at rest) | |d| 99 % [N m] | f at Exp1 |q̇| (median) [N m] | |τ_a| 99 % [N m] "
          "| |q̇| median [rad/s] | |τ_L| mean [N m] |")
    print("|---|---|---|---|---|---|---|---|")
    for i, j in enumerate(names):
        print(f"| {j} | {100 * clip[:, i].mean():.1f} % | {100 * over[:, i].mean():.1f} % ({100 * (over[:, i] & rest[:, i]).mean():.1f} %) | "
              f"{np.quantile(np.abs(d[:, i]), 0.99):.2f} | {np.median(f[:, i]):.2f} | "
              f"{np.quantile(np.abs(tau_a[:, i]), 0.99):.2f} | {np.median(np.abs(dqm[:, i])):.3f} | "
              f"{np.mean(np.abs(load[:, i])):.1f} |")
    print(f"\nOn the sliding ticks (true |q̇| ≥ {args.v_rest:g} rad/s) where |d| > f: each part's mean projected on "
          "sign(d) [N m] (what it adds to |d|), and over all sliding ticks its RMS [N m]")
    print("| joint | ticks | " + " | ".join(PARTS) + " | RMS: " + " | ".join(PARTS) + " |")
    print("|---|---|" + "---|" * (2 * len(PARTS)))
    for i, j in enumerate(names):
        slide = ~rest[:, i]
        sel = over[:, i] & slide
        s = np.sign(d[sel, i])
        proj = [float(np.mean(p[sel, i] * s)) if sel.any() else float("nan") for p in parts]
        rms = [float(np.sqrt(np.mean(p[slide, i] ** 2))) for p in parts]
        print(f"| {j} | {int(sel.sum())} | " + " | ".join(f"{x:+.2f}" for x in proj) + " | "
              + " | ".join(f"{x:.2f}" for x in rms) + " |")

    edges = (0.0, args.v_rest, 0.01, 0.02, 0.05, np.inf)
    print("\nBy true |q̇| [rad/s]: share of the run's ticks, share of those with |d| > f, |d| 99 % / f median [N m]")
    print("| joint | " + " | ".join(f"{lo:g}–{hi:g}" for lo, hi in zip(edges, edges[1:])) + " |")
    print("|---|" + "---|" * (len(edges) - 1))
    for i, j in enumerate(names):
        cells = []
        for lo, hi in zip(edges, edges[1:]):
            sel = (np.abs(v[:, i]) >= lo) & (np.abs(v[:, i]) < hi)
            cells.append("–" if not sel.any() else
                         f"{100 * sel.mean():.0f} %, {100 * over[sel, i].mean():.0f} % over, "
                         f"{np.quantile(np.abs(d[sel, i]), 0.99):.1f} / {np.median(f[sel, i]):.1f}")
        print(f"| {j} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
