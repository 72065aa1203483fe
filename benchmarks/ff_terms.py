"""Which extra feed-forward terms the sweeps support: held-out residual and bound per term (docs/bounds.md).

The paper: "more accurate friction knowledge … sets the compensation bound more tightly". The
static or LuGre feed-forward fitted by `bcfe identify` leaves a residual r = τ_f − τ̂_f(q̇)
on the steady plateau samples. This script asks, per joint, whether three terms a controller
could add to τ̂_f with what it has at each tick lower that residual on a sweep the term was
*not* fitted on, and by how much they would tighten the bound fit-bound derives:

    load       c_L · sign(q̇) · |τ_L|                       τ_L = g(q) + C(q, q̇) q̇ from the rigid-body
                                                          model at the logged state [N m] (Coulomb
                                                          friction growing with the link-side load)
    ripple     sign(q̇) · Σ_k (a_k sin k q + b_k cos k q)   k = 1 … 4 cycles per output revolution
                                                          (reducer ripple, periodic in the joint angle)
    temperature c_T · sign(q̇) · (T − T_ref)                 the logged motor temperature [°C]

Each term's coefficients are fitted by linear least squares on the steady samples of the fit
sweep (`--fit-seed`), against the residual of the identified model with the exact sign, and
applied unchanged to the held-out sweep (`--held-seed`, its residual taken against the *fit*
sweep's model). A term is **kept** for a joint when it lowers the held-out residual RMS by at
least `--keep` (default 5 %); the RMS is that of the residual's local mean over fit-bound's
noise window (bcfe_tools/bounds/noise.py), so the torque reading's white noise, which no
term can explain, does not hide what a term removes. For each term and for the kept set the script refits the bound
exactly as `bcfe fit-bound` does (`fit_velocity_bound` on the steady samples; with
`--deficit compensate` then `controller_bound`: sign deficit and breakaway floor) on the fit
sweep's residual less the term, and prints per joint the mean bound over Exp1's speed range (|q̇| from 0.005 to
0.15 rad/s, uniform in log |q̇|) with the held-out coverage of the demand less the term.

    python -W ignore benchmarks/ff_terms.py                       # seeds 3 (fit) and 4 (held out), static model
    python -W ignore benchmarks/ff_terms.py --model lugre --out /tmp/rb

The identify folders are those of benchmarks/report_bounds.py (reused under --out when there).
Nothing here reads the plant profile: the terms are fitted from what the log holds and what
the controller's rigid-body model computes. Prints markdown; nothing is asserted.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import NamedTuple

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from report_bounds import identify  # noqa: E402  (the same identify folders)

EXP1_RANGE = (0.005, 0.15)  # Exp1's joint speeds [rad/s] (docs/bounds.md, "A tighter model")
HARMONICS = (1, 2, 3, 4)     # ripple harmonics [cycles per output revolution]
TERMS = ("load", "ripple", "temperature")


class JointSamples(NamedTuple):
    """One joint's steady samples of one sweep, with what a term needs.

    Attributes: res: the steady JointResiduals (r against the fit sweep's model, exact sign);
    demand: d = τ_f − τ̂_f as the tick computes it [N m]; q: the joint's angle [rad];
    load: |τ_L| [N m]; temp: motor temperature [°C] (None: not logged).
    """

    res: object
    demand: np.ndarray
    q: np.ndarray
    load: np.ndarray
    temp: np.ndarray | None


def joint_samples(folder: Path, model: str, params_of: dict) -> dict[str, JointSamples]:
    """The steady samples of every joint in ``folder``, residual and demand against
    ``params_of[joint]`` (the fit sweep's model), joined to the logged state by time."""
    import pandas as pd

    from bcfe_tools.bounds.demand import tick_feedforward
    from bcfe_tools.bounds.residuals import read_identification, read_residuals
    from bcfe_tools.dynamics import RigidBody
    from bcfe_tools.robot import load_robot

    ident = read_identification(folder)
    robot = load_robot(ident.robot)
    body = RigidBody(robot)
    log = pd.read_parquet(folder / "log.parquet")
    t_log = log["t"].to_numpy()
    names = robot.joint_names
    Q = np.column_stack([log[f"q_{n}"].to_numpy() for n in names])
    DQ = np.column_stack([log[f"dq_{n}"].to_numpy() for n in names])
    out = {}
    for j, res in read_residuals(folder, model).items():
        s = res.steady()
        rows = np.searchsorted(t_log, s.t)
        rows = np.clip(rows, 0, len(t_log) - 1)
        if np.max(np.abs(t_log[rows] - s.t)) > 1e-9:
            sys.exit(f"{folder}: the residual samples of {j} do not match log.parquet's time stamps")
        p = params_of[j]
        i = names.index(j)
        # residual against the fit sweep's model, exact sign; demand against its tick feed-forward
        r = s.friction - np.asarray(p.steady_state(s.dq), float)
        d = s.friction - tick_feedforward(p, s.dq)
        load = np.abs([body.bias(Q[k], DQ[k])[i] for k in rows])
        temp = log[f"temp_{j}"].to_numpy()[rows] if f"temp_{j}" in log.columns else None
        out[j] = JointSamples(s._replace(r=r), d, Q[rows, i], load, temp)
    return out


def features(term: str, js: JointSamples, t_ref: float) -> np.ndarray | None:
    """The term's regressor columns (n, k), each × sign(q̇) (None: the data lack it)."""
    sgn = np.sign(js.res.dq)[:, None]
    if term == "load":
        return sgn * js.load[:, None]
    if term == "ripple":
        cols = [f(k * js.q) for k in HARMONICS for f in (np.sin, np.cos)]
        return sgn * np.column_stack(cols)
    if term == "temperature":
        return None if js.temp is None else sgn * (js.temp - t_ref)[:, None]
    raise ValueError(term)


class TermFit(NamedTuple):
    """Coefficients, and the RMS [N m] of the residual's local mean (the reading noise averaged
    out as fit-bound does, :mod:`bcfe_tools.bounds.noise`) on the fit sweep less the term and on
    the held-out sweep without and with it."""

    coef: np.ndarray
    rms_fit: float
    rms_held_before: float
    rms_held_after: float


def smoothed(x: np.ndarray, js: JointSamples) -> np.ndarray:
    """``x``'s local mean over fit-bound's noise window, within ``js``' contiguous runs."""
    from bcfe_tools.bounds.noise import local_mean

    return local_mean(x, js.res.t, js.res.plateau)


def fit_term(terms: tuple[str, ...], fit: JointSamples, held: JointSamples, t_ref: float) -> TermFit | None:
    """Least squares of the fit sweep's residual on the terms' columns; held-out RMS without and with."""
    A = [features(t, fit, t_ref) for t in terms]
    B = [features(t, held, t_ref) for t in terms]
    if any(a is None for a in A + B):
        return None
    A, B = np.hstack(A), np.hstack(B)
    if np.linalg.matrix_rank(A) < A.shape[1]:
        return None  # e.g. a temperature that did not change along the sweep
    coef, *_ = np.linalg.lstsq(A, fit.res.r, rcond=None)
    rms = lambda x, js: float(np.sqrt(np.mean(smoothed(x, js) ** 2)))  # noqa: E731
    return TermFit(coef, rms(fit.res.r - A @ coef, fit), rms(held.res.r, held), rms(held.res.r - B @ coef, held))


def prediction(terms: tuple[str, ...], js: JointSamples, coef: np.ndarray, t_ref: float) -> np.ndarray:
    return np.hstack([features(t, js, t_ref) for t in terms]) @ coef


def bound_figures(fit: JointSamples, held: JointSamples, params, breakaway, margin: float,
                  fit_less: np.ndarray, held_less: np.ndarray, deficit: str = "nominal") -> tuple[float, float]:
    """(mean f over Exp1's speed range [N m], held-out coverage) of the bound fit-bound would fit
    to the fit sweep's residual less ``fit_less``, checked on the held demand less ``held_less``."""
    from bcfe_tools.bounds.demand import controller_bound
    from bcfe_tools.bounds.fit import achieved_coverage, fit_velocity_bound

    vb = fit_velocity_bound(fit.res._replace(r=smoothed(fit.res.r - fit_less, fit)), margin=margin)
    v = np.geomspace(*EXP1_RANGE, 400)
    if deficit == "nominal":  # fit-bound's default: the table is the fit, it bounds the residual r
        table, held_x = vb.table, held.res.r
    else:
        table, held_x = controller_bound(vb.table, params, breakaway, margin), held.demand
    cov = achieved_coverage(table, np.abs(held.res.dq), np.abs(smoothed(held_x - held_less, held)))
    return float(np.mean(table.evaluate(v))), cov


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fit-seed", type=int, default=3)
    ap.add_argument("--held-seed", type=int, default=4)
    ap.add_argument("--model", default="static", help="the feed-forward model (static | lugre | ...)")
    ap.add_argument("--margin", type=float, default=1.2)
    ap.add_argument("--keep", type=float, default=0.05, help="least relative held-out RMS drop to keep a term")
    ap.add_argument("--deficit", default="nominal", choices=("nominal", "compensate"),
                    help="fit-bound's near-rest mode for the bound figures")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path("benchmarks/out/bounds"))
    args = ap.parse_args()

    from bcfe_tools.bounds.residuals import read_identification

    args.out.mkdir(parents=True, exist_ok=True)
    fit_dir, _ = identify(args.out, args.fit_seed, None, args.workers)
    held_dir, _ = identify(args.out, args.held_seed, None, args.workers)
    ident = read_identification(fit_dir)
    params_of = {j: m[args.model] for j, m in ident.params.items() if m.get(args.model) is not None}
    fit_s = joint_samples(fit_dir, args.model, params_of)
    held_s = joint_samples(held_dir, args.model, params_of)

    print(f"# Extra feed-forward terms on the {args.model} model (fit seed {args.fit_seed}, held-out seed "
          f"{args.held_seed}, margin {args.margin:g})\n")
    print(f"command: `python -W ignore benchmarks/ff_terms.py --model {args.model} --fit-seed {args.fit_seed} "
          f"--held-seed {args.held_seed}`\n")
    print("held-out residual RMS [N m] of the model alone and less each term (fitted on the fit sweep), of the "
          "residual's local mean over fit-bound's noise window (the torque reading's white noise averaged out); "
          f"a term is kept where it lowers it by ≥ {args.keep:.0%}\n")
    print("| joint | model | " + " | ".join(f"less {t}" for t in TERMS) + " | kept | less the kept | coefficients of the kept |")
    print("|---|---|" + "---|" * len(TERMS) + "---|---|---|")
    kept_of, coef_of, tref_of = {}, {}, {}
    for j in fit_s:
        f, h = fit_s[j], held_s[j]
        t_ref = float(np.median(f.temp)) if f.temp is not None else 0.0
        tref_of[j] = t_ref
        cells, kept = [], []
        base = None
        for t in TERMS:
            tf = fit_term((t,), f, h, t_ref)
            if tf is None:
                cells.append("n/a")
                continue
            base = tf.rms_held_before
            drop = 1 - tf.rms_held_after / tf.rms_held_before
            cells.append(f"{tf.rms_held_after:.3f} ({-drop:+.0%})")
            if drop >= args.keep:
                kept.append(t)
        kept = tuple(kept)
        kept_of[j] = kept
        both = fit_term(kept, f, h, t_ref) if kept else None
        coef_of[j] = None if both is None else both.coef
        coef_txt = "—" if both is None else ", ".join(f"{c:.3g}" for c in both.coef[:3]) + (" …" if len(both.coef) > 3 else "")
        print(f"| {j} | {base:.3f} | " + " | ".join(cells) + f" | {', '.join(kept) or '—'} | "
              f"{'—' if both is None else f'{both.rms_held_after:.3f}'} | {coef_txt} |")

    print(f"\nmean bound f over |q̇| ∈ [{EXP1_RANGE[0]}, {EXP1_RANGE[1]}] rad/s (log-uniform) [N m], "
          "held-out coverage (of r for --deficit nominal, of the demand d for compensate) in brackets; each "
          "term subtracted from the fit and held-out "
          "samples as the feed-forward would supply it\n")
    print("| joint | model | " + " | ".join(f"+ {t}" for t in TERMS) + " | + the kept |")
    print("|---|---|" + "---|" * len(TERMS) + "---|")
    for j in fit_s:
        f, h = fit_s[j], held_s[j]
        p, fs = params_of[j], ident.breakaway.get(j, (None, ""))[0]
        zero_f, zero_h = np.zeros(len(f.res.r)), np.zeros(len(h.res.r))
        m, c = bound_figures(f, h, p, fs, args.margin, zero_f, zero_h, args.deficit)
        cells = [f"{m:.3g} ({c:.2%})"]
        for terms in [(t,) for t in TERMS] + [kept_of[j]]:
            tf = fit_term(terms, f, h, tref_of[j]) if terms else None
            if tf is None:
                cells.append("—")
                continue
            m, c = bound_figures(f, h, p, fs, args.margin, prediction(terms, f, tf.coef, tref_of[j]),
                                 prediction(terms, h, tf.coef, tref_of[j]), args.deficit)
            cells.append(f"{m:.3g} ({c:.2%})")
        print(f"| {j} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
