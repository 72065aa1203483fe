"""Trajectory-mode acceptance: a Fourier excitation of the bundled Indy7
plant, identified with the true model and with a model whose link masses and COMs are
perturbed by ±20 %, against the plateau sweeps of the same plant.

    python benchmarks/bench_trajectory.py [--duration 30] [--seed 0] [--sweep-dir DIR] [--plant P] [--no-load-variant]

Prints, per joint: the excited speed range (the 1st to 99th percentile of |q̇| over the
samples trajectory mode used: faster than REVERSAL_SPEED and REVERSAL_TRAVEL past a
reversal), the largest relative difference over that range of trajectory mode's friction
curves, with the true and with the perturbed model (targets 5 % and 10 %), against the
sweep of the same plant: its paper's static model (Fc, Fv1, Fv2) against A: the sweep's
static curve; B: the sweep's static model refitted to its plateaus inside the range; C: the
sweep's plateau means inside the range (model-free); and its LuGre steady-state curve
(Stribeck + viscous) against L: the sweep's LuGre steady-state curve, the same model on both
sides (also over REVERSAL_SPEED … the 99th percentile of every |q̇|, "L @cut"). From the
sweep alone: A vs C (how far the sweep's own static curve is from its own plateau means
over the range) and floor D (the smallest difference any static-model curve can have to
the sweep's LuGre curve over the range: what the static model's shape allows); docs/identify.md
section 6 says why both matter. Also the trajectory fit's inertial correction and condition
number. The sweep identification is run once (default design, all joints) unless
--sweep-dir names an existing identify folder; --plant runs both experiments on another
profile (e.g. one with effects switched off). Everything is printed for trajectory mode as it
is by default and with its load-dependent Coulomb term (``load_coulomb=True``: the static
model at zero load, the plateau sweeps' condition; --no-load-variant skips it).
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from bcfe_tools.identify.trajectory import LOAD_SPAN, REVERSAL_SPEED


def perturbed_model(robot, rel: float, seed: int):
    """The robot's pinocchio model with every link mass and COM lever scaled by 1 ± U(0, rel)
    (sign random; the rotational inertia about the COM kept)."""
    import pinocchio as pin

    rng = np.random.default_rng(seed)
    model = robot.pinocchio_model()
    for i in range(1, model.njoints):
        In = model.inertias[i]
        fm = 1 + rel * rng.choice([-1, 1]) * rng.uniform(0.5, 1.0)
        fc = 1 + rel * rng.choice([-1, 1]) * rng.uniform(0.5, 1.0)
        model.inertias[i] = pin.Inertia(In.mass * fm, In.lever * fc, In.inertia)
    return model


def curve_error(p_traj: dict, p_ref: dict, lo: float, hi: float, curve=None) -> float:
    """max over |q̇| in [lo, hi] of |F_traj − F_ref| / |F_ref|, F the ``curve`` of each parameter
    set (default the static model's; :func:`~bcfe_tools.identify.fit_steady.lugre_curve` for
    LuGre's steady state)."""
    from bcfe_tools.identify.fit_steady import static_curve

    curve = static_curve if curve is None else curve
    v = np.geomspace(lo, hi, 200)
    b = curve(p_ref, v)
    return float(np.max(np.abs(curve(p_traj, v) - b) / np.abs(b)))


def lugre_error(p_traj: dict, p_ref: dict, lo: float, hi: float) -> float:
    """:func:`curve_error` of LuGre steady-state curves."""
    from bcfe_tools.identify.fit_steady import lugre_curve

    return curve_error(p_traj, p_ref, lo, hi, lugre_curve)


def excited_range(joint) -> tuple[float, float]:
    """(1st, 99th) percentile of |q̇| [rad/s] over the samples trajectory mode used for ``joint``
    (a JointIdentification): the speeds its curves rest on."""
    from bcfe_tools.identify.trajectory import used_mask

    s = joint.samples
    lo, hi = np.percentile(np.abs(s.dq[used_mask(s.q, s.dq)]), [1, 99])
    return float(lo), float(hi)


def static_floor(p_lugre: dict, lo: float, hi: float) -> float:
    """min over the static model's parameters of max over [lo, hi] of |F_static − D| / D: how
    close any curve Fc + Fv1 (1 − exp(−v/Fv2)) can come to D (Chebyshev fit: a linear program
    in Fc, Fv1 for each Fv2 of a grid, refined around the best)."""
    from scipy.optimize import linprog

    from bcfe_tools.identify.fit_steady import lugre_curve

    v = np.geomspace(lo, hi, 200)
    d = lugre_curve(p_lugre, v)

    def minimax(fv2: float) -> float:
        e = 1 - np.exp(-v / fv2)
        # variables Fc, Fv1, t: minimise t with |Fc + Fv1 e − d| ≤ t d
        a = np.column_stack([np.ones_like(v), e, -d])
        b = np.column_stack([-np.ones_like(v), -e, -d])
        r = linprog([0, 0, 1], A_ub=np.vstack([a, b]), b_ub=np.concatenate([d, -d]),
                    bounds=[(None, None), (0, None), (0, None)], method="highs")
        return float(r.fun) if r.status == 0 else np.inf

    grid = np.geomspace(0.2 * lo, 1e3 * hi, 60)
    vals = [minimax(f) for f in grid]
    k = int(np.argmin(vals))
    fine = np.geomspace(grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)], 40)
    return float(min(vals[k], *(minimax(f) for f in fine)))


def refit_in_range(ref: dict, lo: float, hi: float, name: str) -> dict:
    """The sweep's static model refitted to its own plateaus with lo ≤ |q̇| ≤ hi (same model,
    same speeds as the trajectory sees; the full sweep's curve is shaped by slower plateaus)."""
    from bcfe_tools.identify.fit_steady import fit_static

    pv = np.array([p["velocity"] for p in ref["plateaus"]])
    pf = np.array([p["friction"] for p in ref["plateaus"]])
    sel = (np.abs(pv) >= lo) & (np.abs(pv) <= hi)
    return fit_static(pv[sel], pf[sel], name).params


def plateau_error(p_traj: dict, ref: dict, lo: float, hi: float) -> float:
    """max over the sweep's plateau speeds in [lo, hi] of |F_traj(v) − f̄(v)| / f̄(v), f̄ the
    mean |friction| (offset removed) of every plateau at that speed (both directions, every
    centre: averages the ripple as the sweep design does). Model-free reference."""
    from bcfe_tools.identify.fit_steady import static_curve

    pv = np.array([p["velocity"] for p in ref["plateaus"]])
    pf = np.array([p["friction"] for p in ref["plateaus"]]) - ref["offset"]["value"]
    speeds = np.unique(np.round(np.abs(pv), 4))
    speeds = speeds[(speeds >= lo) & (speeds <= hi)]
    err = 0.0
    for s in speeds:
        m = np.abs(np.round(np.abs(pv), 4) - s) < 1e-12
        fbar = float(np.mean(np.abs(pf[m])))
        f = float(static_curve(p_traj, np.array([s]))[0])
        err = max(err, abs(f - fbar) / fbar)
    return err


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=30.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sweep-dir", type=Path, default=None)
    ap.add_argument("--joints", default=None, help="comma-separated subset (default: all)")
    ap.add_argument("--no-load-variant", action="store_true",
                    help="skip the variant with the load-dependent Coulomb term (half the fits)")
    ap.add_argument("--plant", default="indy7_default",
                    help="plant profile of both experiments (bundled name or .toml; e.g. one with effects switched "
                         "off, to measure what they contribute)")
    args = ap.parse_args()

    from bcfe_cli._common import run_guarded
    from bcfe_cli.main import app
    from bcfe_tools.identify.excitation import Excitation, run_excitation
    from bcfe_tools.identify.log import Log
    from bcfe_tools.identify.trajectory import identify_trajectory
    from bcfe_tools.plant import load_profile
    from bcfe_tools.robot import load_robot

    robot = load_robot("indy7")
    profile = load_profile(args.plant)
    names = list(robot.joint_names) if args.joints is None else args.joints.split(",")
    sweep_dir = args.sweep_dir
    if sweep_dir is None or not (sweep_dir / "identification.json").is_file():
        sweep_dir = sweep_dir or Path("runs") / "bench_trajectory" / "sweep"
        t0 = time.perf_counter()
        cmd = ["identify", "--seed", str(args.seed), "--joints", ",".join(names), "--plant", args.plant,
               "--out", str(sweep_dir)]
        code = run_guarded(app, cmd + ["--overwrite"] if _has_overwrite() else cmd)
        if code != 0:
            raise SystemExit(f"sweep identification failed ({code})")
        print(f"sweeps: {time.perf_counter() - t0:.0f} s")
    ref = json.loads((sweep_dir / "identification.json").read_text())["joints"]
    t0 = time.perf_counter()
    log = run_excitation(robot, profile, Excitation(duration=args.duration, seed=args.seed), seed=args.seed)
    log = Log(t=log.t, joints={n: log.joints[n] for n in names})
    print(f"excitation: {args.duration:g} s simulated in {time.perf_counter() - t0:.0f} s")
    perturbed = perturbed_model(robot, 0.2, args.seed)
    variants = [(False, "without a load term (the default)")]
    if not args.no_load_variant:
        variants.append((True, "with the load-dependent Coulomb term (load_coulomb=True: static model at zero load)"))
    verdicts = []
    for load, title in variants:
        rows = {}
        reports = {}
        for label, model in (("true", None), ("perturbed", perturbed)):
            t0 = time.perf_counter()
            joints, rep = identify_trajectory(log, robot, model=model, load_coulomb=load)
            reports[label] = (rep, time.perf_counter() - t0)
            for n in names:
                lo, hi = excited_range(joints[n])
                hi_cut = float(np.percentile(np.abs(log.joints[n].dq), 99))
                pt, lt = joints[n].static.params, joints[n].lugre_steady.params
                rows.setdefault(n, {"range": (lo, hi), "cut": (REVERSAL_SPEED, hi_cut)})[label] = {
                    "used": errors(pt, lt, ref[n], lo, hi, n), "cut": errors(pt, lt, ref[n], REVERSAL_SPEED, hi_cut, n),
                    "params": pt, "lugre": lt}
                for key, (a, b) in (("used", (lo, hi)), ("cut", (REVERSAL_SPEED, hi_cut))):
                    rows[n].setdefault("floor_" + key, static_floor(ref[n]["lugre_steady"], a, b))
                    rows[n].setdefault("a_vs_c_" + key, plateau_error(ref[n]["static"], ref[n], a, b))
        verdicts.append((title, print_table(title, names, rows, ref, reports)))
    print()
    for title, met in verdicts:
        for rng, m in met.items():
            for key in "ABCL":
                print(f"{title}, {RANGES[rng]}: targets against {key}:",
                      "met on every joint" if m[key] else "NOT met on every joint")


RANGES = {"used": "excited range (used samples' |q̇| 1st–99th percentile)",
          "cut": f"range {REVERSAL_SPEED:g} rad/s – 99th percentile of |q̇|"}


def errors(pt: dict, lt: dict, ref: dict, lo: float, hi: float, name: str) -> dict[str, float]:
    """Trajectory mode's static model (pt) and LuGre steady state (lt) against references A, B,
    C and L of the sweep (``ref``: its identification.json joint) over [lo, hi] [rad/s]."""
    return {"A": curve_error(pt, ref["static"], lo, hi), "B": curve_error(pt, refit_in_range(ref, lo, hi, name), lo, hi),
            "C": plateau_error(pt, ref, lo, hi), "L": lugre_error(lt, ref["lugre_steady"], lo, hi)}


def print_table(title: str, names: list[str], rows: dict, ref: dict, reports: dict) -> dict[str, dict[str, bool]]:
    """Print one variant's tables, parameters and fit reports; return range → reference → targets met."""
    print(f"\n=== trajectory mode {title}")
    print("trajectory mode vs the plateau sweeps of the same plant, max relative difference [%] over a speed range "
          "(targets: 5 % true model, 10 % ±20 % model)")
    print("  A: static model vs the sweep's static curve (fitted to all its plateaus, 0.005 rad/s up)")
    print("  B: static model vs the sweep's static model refitted to its plateaus inside the range")
    print("  C: static model vs the sweep's plateau means inside the range (model-free; mean over repeats and centres)")
    print("  L: LuGre steady-state curve vs the sweep's LuGre steady-state curve (Stribeck + viscous, the same model)")
    print("  A vs C: the sweep's own static curve against its own plateau means over the range")
    print("  floor D: the smallest difference any static-model curve has to the sweep's LuGre curve over the range")
    met = {}
    for rng in ("used", "cut"):
        print(f"\nover the {RANGES[rng]}")
        print(f"{'joint':8} {'|q̇| range [rad/s]':>20} {'A true':>7} {'A ±20%':>7} {'B true':>7} {'B ±20%':>7} "
              f"{'C true':>7} {'C ±20%':>7} {'L true':>7} {'L ±20%':>7} {'A vs C':>7} {'floor D':>8}")
        m = met[rng] = {"A": True, "B": True, "C": True, "L": True}
        for n in names:
            r = rows[n]
            t, p = r["true"][rng], r["perturbed"][rng]
            for key in m:
                m[key] &= t[key] <= 0.05 and p[key] <= 0.10
            lo, hi = r["range" if rng == "used" else "cut"]
            print(f"{n:8} {lo:9.3g} – {hi:<8.3g} " + " ".join(f"{100 * t[k]:7.1f} {100 * p[k]:7.1f}" for k in "ABCL")
                  + f" {100 * r['a_vs_c_' + rng]:7.1f} {100 * r['floor_' + rng]:8.1f}")
    print("\nFc, Fv1, Fv2 [N m, N m, rad/s]: sweep | trajectory (true) | trajectory (perturbed)")
    for n in names:
        f = lambda p: f"{p['Fc']:.3g}, {p['Fv1']:.3g}, {p['Fv2']:.3g}"  # noqa: E731
        print(f"{n:8} {f(ref[n]['static'])} | {f(rows[n]['true']['params'])} | {f(rows[n]['perturbed']['params'])}")
    print("\nLuGre steady state Fc, Fs [N m], vs [rad/s], σ2 [N m s/rad]: sweep | trajectory (true) "
          "(Fs = Fc: hump not resolved, the no-hump fallback)")
    for n in names:
        g = lambda p: f"{p['Fc']:.3g}, {p['Fs']:.3g}, {p['vs']:.3g}, {p['sigma2']:.3g}"  # noqa: E731
        print(f"{n:8} {g(ref[n]['lugre_steady'])} | {g(rows[n]['true']['lugre'])}")
    for label, (rep, secs) in reports.items():
        corr = ", ".join(f"{k} {v:.3g}" for k, v in rep.correction_rms.items())
        prior = ", ".join(f"{k} {v:.3g}" for k, v in rep.prior_rms.items())
        print(f"\n{label} model: {rep.n_base} base parameters of {rep.n_standard}, condition number "
              f"{rep.condition:.3g}, relative base-parameter correction {rep.relative_correction:.3g}, fit {secs:.1f} s")
        print(f"  inertial correction RMS [N m]: {corr}")
        print(f"  prior model's torque error RMS [N m]: {prior}")
        print(f"  physically consistent: {not rep.problems} {'; '.join(rep.problems)} (enforced: {rep.enforced}, "
              f"IPOPT {rep.consistency_status or '-'})")
        if rep.enforced:
            print(f"  unconstrained base parameters' completion: {'; '.join(rep.unconstrained_problems) or 'consistent'}")
            print("  weighted fit RMS [N m], unconstrained → consistent: " + ", ".join(
                f"{k} {rep.fit_rms_unconstrained[k]:.4g} → {rep.fit_rms[k]:.4g} "
                f"({100 * (rep.fit_rms[k] / rep.fit_rms_unconstrained[k] - 1):+.1f} %)" for k in rep.fit_rms))
        if rep.load_coulomb:
            print("  load-dependent Coulomb k [-] (± standard error): " + (", ".join(
                f"{k} {v:.4f} ± {rep.load_coeff_stderr[k]:.4f}" for k, v in rep.load_coeff.items()) or "none fitted")
                  + f"; not fitted (|τ_L| spans < {LOAD_SPAN:g} N m): "
                  + (", ".join(k for k in rep.fit_rms if k not in rep.load_coeff) or "none"))
    return met


def _has_overwrite() -> bool:
    from bcfe_cli.identify import identify

    import inspect

    return "overwrite" in inspect.signature(identify).parameters


if __name__ == "__main__":
    main()
