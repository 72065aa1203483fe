"""Which joint's bound, and which speed range of it, limits Exp1 tracking of a fitted bound:
one-joint ablations of the config's f_i(|q̇|) against the arm's α·s·w constant, and what the
compensation has to supply per joint in the motion the controller runs.

Runs (one seed of Exp1 unless --duration; RMS TCP error against the ideal motion, the metric
of `bcfe run`):

- ``fitted``, ``a<α>``: the config's bound and the arm's constant α·s·w (`simulate.arm_bound`);
- ``j<k>=a<α>``: the fitted bound with joint k's table replaced by the constant's value;
- ``a<α>,j<k>=fitted``: the constant with joint k's table replaced by the fitted one;
- ``fitted x<c>``: every fitted table scaled by c;
- ``fitted+rest<v>=a<α>``: below |q̇| = v the bound raised to the constant's value (above it
  the fitted table); ``fitted+cruise<v>=a<α>``: the same above v; a suffix ``@k,l`` raises
  only joints k, l.

Without --run, --stats or --split: fitted, a<α> and both one-joint swaps for every joint.

With --stats, per joint, on the nric run (unbounded: τ_a is all the compensation the loop
asks for) and on the fitted run: Exp1's peak |q̇|, velocity reversals of the ideal motion,
and per |q̇| range the time share, the 99 % quantile of |τ_a| and the fitted bound there; then
the two stiffnesses a near-rest demand meets (the NRIC's and the nominal plant's, each
divided into the plant's static friction Fs, read here for attribution only). With --split
RUN (repeatable, no other runs unless --run): where RUN's error is, per joint — the nominal
plant off the ideal motion against the real joint off the nominal plant. --kp/--ki replace
the NRIC gains for a diagnosis (never written to a config).

    python -W ignore benchmarks/exp1_bound_ablation.py --robot ur5 --config /tmp/v3u/fb/bcfe.toml \\
        [--run fitted --run a15 --run j1=a15 --run "fitted+rest0.03=a15@0,1" ...] [--alpha 15]
        [--seed 0] [--duration 16] [--stats] [--split fitted --split nric] [--kp 25,... --ki 6.25,...]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from bcfe_tools.config import load_config
from bcfe_tools.config.controller import BoundTable
from bcfe_tools.control.bound import ConstantBound, FittedBound, NoBound
from bcfe_tools.plant import load_profile
from bcfe_tools.robot import load_robot
from bcfe_tools.scenarios.registry import build_scenario
from bcfe_tools.scenarios.report import run_metrics
from bcfe_tools.scenarios.simulate import arm_bound, simulate
from bcfe_tools.scenarios.trace import RunSpec, ideal_run


def _constant_values(robot, alpha: float) -> np.ndarray:
    """The arm's constant bound α·s·w per joint [N m]."""
    b = arm_bound(ConstantBound(alpha), robot)
    return np.asarray(b.weights, dtype=float) * alpha


def _tables(cfg, robot) -> list[BoundTable]:
    return [cfg.bound[j] for j in robot.joint_names]


def _with_tables(cfg, robot, tables) -> object:
    return cfg.replace(bound={j: t for j, t in zip(robot.joint_names, tables)})


def _raised(table: BoundTable, level: float, v: float, below: bool) -> BoundTable:
    """``table`` raised to ``level`` below (or above) |q̇| = v [rad/s], on a fine grid."""
    grid = np.unique(np.concatenate([[0.0], np.geomspace(1e-4, 5.0, 400), [v * 0.999, v, v * 1.001]]))
    f = table.evaluate(grid)
    mask = grid <= v if below else grid >= v
    return BoundTable(grid, np.where(mask, np.maximum(f, level), f))


def variant(name: str, cfg, robot, alpha: float):
    """(cfg, bound) of a run name."""
    const = _constant_values(robot, alpha)
    fitted = _tables(cfg, robot)
    if name == "fitted":
        return cfg, FittedBound()
    if name == "nric":
        return cfg, NoBound()
    if name.startswith("a") and "," not in name and "=" not in name:
        return cfg, ConstantBound(float(name[1:]))
    if name.startswith("fitted x"):
        c = float(name.split("x", 1)[1])
        return _with_tables(cfg, robot, [BoundTable(t.velocity, c * t.value) for t in fitted]), FittedBound()
    if name.startswith("fitted+rest") or name.startswith("fitted+cruise"):  # [@k,l,...]: only those joints
        below = name.startswith("fitted+rest")
        body, _, only = name.partition("@")
        v, lev = body.split("rest" if below else "cruise", 1)[1].split("=a")
        lv = _constant_values(robot, float(lev))
        joints = {int(k) for k in only.split(",")} if only else set(range(robot.n))
        return _with_tables(cfg, robot, [_raised(t, c, float(v), below) if k in joints else t
                                         for k, (t, c) in enumerate(zip(fitted, lv))]), FittedBound()
    if name.startswith("j") and "=a" in name:  # j<k>=a<α>: fitted, joint k at the constant
        k, lev = name[1:].split("=a")
        k = int(k)
        tabs = list(fitted)
        tabs[k] = BoundTable.constant(_constant_values(robot, float(lev))[k])
        return _with_tables(cfg, robot, tabs), FittedBound()
    if name.startswith("a") and ",j" in name and name.endswith("=fitted"):  # a<α>,j<k>=fitted
        a, k = name[1:].split(",j")
        k = int(k.split("=")[0])
        tabs = [BoundTable.constant(c) for c in _constant_values(robot, float(a))]
        tabs[k] = fitted[k]
        return _with_tables(cfg, robot, tabs), FittedBound()
    raise SystemExit(f"unknown run {name!r}")


def _quantile(x: np.ndarray, q: float = 0.99) -> float:
    return float(np.quantile(x, q)) if x.size else float("nan")


def _reversals(dq: np.ndarray, band: float = 2e-3) -> int:
    """Velocity reversals of one joint: sign changes of q̇ [rad/s] outside ±band (hysteresis)."""
    s = np.sign(dq[np.abs(dq) > band])
    return int(np.sum(s[1:] != s[:-1]))


def _recording(store: list):
    """A BoundedNric that appends the nominal state q_n [rad] of each tick to ``store``."""
    from bcfe_tools.control import BoundedNric

    class Recording(BoundedNric):
        def step(self, t, q, dq, target):
            store.append(self.live("q_n").copy())
            return super().step(t, q, dq, target)

    return Recording


def split(name: str, sc, robot, cfg, prof, seed: int, alpha: float, ideal) -> None:
    """Where run ``name``'s error is, per joint: the nominal plant off the ideal motion
    (q_n − q_ideal: the excess Λτ_a has moved it) against the real joint off the nominal plant
    (q_r − q_n: what the bounded compensation has not rejected) [mrad RMS], and the excess
    Λτ_a itself [N m RMS]; the time share with |τ_a| > f."""
    c, bound = variant(name, cfg, robot, alpha)
    qn: list = []
    tr = simulate(RunSpec("exp1", "x", bound), sc, robot, c, prof, seed, controller=_recording(qn))
    qn = np.array(qn)
    m = run_metrics(sc, tr, ideal)
    excess = tr.tau_a - tr.to_real
    print(f"\n{name} (seed {seed}): Exp1 RMS {1e3 * m['rms_position_error_m']:.3f} mm")
    print("| joint | q_r − q_ideal [mrad RMS] | q_n − q_ideal | q_r − q_n | Λτ_a [N m RMS] | |τ_a| > f [% of time] |")
    print("|---|---|---|---|---|---|")
    rms = lambda x: float(np.sqrt(np.mean(x ** 2)))
    for i, j in enumerate(robot.joint_names):
        print(f"| {j} | {1e3 * rms(tr.q[:, i] - ideal.q[:, i]):.3f} | {1e3 * rms(qn[:, i] - ideal.q[:, i]):.3f} | "
              f"{1e3 * rms(tr.q[:, i] - qn[:, i]):.3f} | {rms(excess[:, i]):.3f} | "
              f"{100 * np.mean(np.abs(excess[:, i]) > 1e-9):.1f} |", flush=True)


SPEED_BINS = (0.0, 0.003, 0.01, 0.03, np.inf)  # rad/s: the |q̇| ranges of the per-joint table


def stats(tr, cfg, robot, label: str, ideal=None) -> None:
    """Per joint: Exp1's motion (peak |q̇|, reversals of the ideal motion, time share per
    |q̇| range of SPEED_BINS) and, per range, the 99 % quantile of |τ_a| (what the compensation
    asks for) against the median of the config's bound f there."""
    dq = np.abs(tr.dq)
    f = np.column_stack([cfg.bound[j].evaluate(dq[:, i]) for i, j in enumerate(robot.joint_names)])
    edges = SPEED_BINS
    names = [f"{lo:g}–{hi:g}" for lo, hi in zip(edges[:-1], edges[1:])]
    print(f"\n{label}: per joint and |q̇| range [rad/s] {', '.join(names)}: time share [%], "
          "|τ_a| 99 % quantile / median f [N m]")
    print("| joint | peak |q̇| [rad/s] | reversals | " + " | ".join(names) + " |")
    print("|---|---|---|" + "---|" * len(names))
    for i, j in enumerate(robot.joint_names):
        rev = _reversals((ideal if ideal is not None else tr).dq[:, i])
        ta = np.abs(tr.tau_a[:, i])
        cells = []
        for lo, hi in zip(edges[:-1], edges[1:]):
            m = (dq[:, i] >= lo) & (dq[:, i] < hi)
            cells.append(f"{100 * m.mean():.0f}: {_quantile(ta[m]):.2f} / {np.median(f[m, i]):.2f}" if m.any() else "–")
        print(f"| {j} | {dq[:, i].max():.3f} | {rev} | " + " | ".join(cells) + " |", flush=True)


def stiffness(sc, robot, cfg, prof) -> None:
    """Per joint, the two stiffnesses a near-rest demand meets: the NRIC's quasi-static one
    (K + γ⁻²)·Kp of eq. (3) when the bound lets τ_a through, and the nominal plant's
    M_ii(q0)·K_d/M_d (eq. (8)'s task-space gains seen from joint i) when the excess goes to it;
    each divided into the plant's static friction Fs (read here for attribution only) [mrad]."""
    from bcfe_tools.dynamics import RigidBody

    n = cfg.nric
    k_nric = (np.asarray(n.K) + 1.0 / np.asarray(n.gamma) ** 2) * np.asarray(n.Kp)
    ts = cfg.task_gains
    w2 = float(np.asarray(ts.K_d)[0] / np.asarray(ts.M_d)[0])
    M = np.diag(RigidBody(robot).mass_matrix(np.asarray(sc.q0)))
    print("\n| joint | Fs [N m] | Kp | (K + γ⁻²)·Kp [N m/rad] | Fs / that [mrad] | M_ii(q0) [kg m²] | M_ii·K_d/M_d [N m/rad] | Fs / that [mrad] |")
    print("|---|---|---|---|---|---|---|---|")
    for i, j in enumerate(robot.joint_names):
        fs = prof.joints[j].Fs
        print(f"| {j} | {fs:.2f} | {float(np.asarray(n.Kp)[i]):g} | {k_nric[i]:.0f} | {1e3 * fs / k_nric[i]:.2f} | "
              f"{M[i]:.3f} | {M[i] * w2:.0f} | {1e3 * fs / (M[i] * w2):.1f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="ur5")
    ap.add_argument("--profile", default=None, help="plant profile (default <robot>_default)")
    ap.add_argument("--config", required=True)
    ap.add_argument("--run", action="append")
    ap.add_argument("--alpha", type=float, default=15.0, help="the constant of the one-joint swaps [Indy7-equivalent N m]")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--duration", type=float, default=None)
    ap.add_argument("--stats", action="store_true", help="per-joint motion and compensation tables (nric, fitted)")
    ap.add_argument("--kp", default=None, help="diagnosis only: the NRIC's Kp of eq. (3) per joint, comma-separated")
    ap.add_argument("--ki", default=None, help="diagnosis only: the NRIC's KI per joint, comma-separated")
    ap.add_argument("--split", action="append", help="runs whose error to split into nominal and real parts")
    args = ap.parse_args()
    robot = load_robot(args.robot)
    prof = load_profile(args.profile or f"{args.robot}_default")
    cfg = load_config(args.config)
    gains = {k: np.array([float(x) for x in v.split(",")]) for k, v in (("Kp", args.kp), ("KI", args.ki)) if v}
    if gains:  # a diagnosis: the arm's own gains stay in every config bcfe writes
        cfg = cfg.replace(nric=cfg.nric.model_copy(update=gains))
    sc = build_scenario("exp1", robot, **({} if args.duration is None else {"duration": args.duration}))
    t0 = time.perf_counter()
    ideal = simulate(ideal_run("exp1"), sc, robot, cfg, prof, args.seed)
    a = args.alpha
    runs = args.run if args.run is not None else [] if (args.split or args.stats) else (["fitted", f"a{a:g}"] + [f"j{k}=a{a:g}" for k in range(robot.n)]
                        + [f"a{a:g},j{k}=fitted" for k in range(robot.n)])
    print(f"| run | Exp1 RMS [mm] | max [mm] |\n|---|---|---|")
    for name in runs:
        c, bound = variant(name, cfg, robot, a)
        tr = simulate(RunSpec("exp1", "x", bound), sc, robot, c, prof, args.seed)
        m = run_metrics(sc, tr, ideal)
        print(f"| {name} | {1e3 * m['rms_position_error_m']:.3f} | {1e3 * m['max_position_error_m']:.3f} |", flush=True)
    if args.stats:
        for name in ("nric", "fitted"):
            c, bound = variant(name, cfg, robot, a)
            tr = simulate(RunSpec("exp1", name, bound), sc, robot, c, prof, args.seed)
            stats(tr, cfg, robot, f"{name} (seed {args.seed})", ideal)
    if args.stats:
        stiffness(sc, robot, cfg, prof)
    for name in args.split or []:
        split(name, sc, robot, cfg, prof, args.seed, a, ideal)
    print(f"\n{args.robot}, config {args.config}, seed {args.seed}, α = {a:g}, NRIC Kp {[float(x) for x in cfg.nric.Kp]} KI {[float(x) for x in cfg.nric.KI]}; wall {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
