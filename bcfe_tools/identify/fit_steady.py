"""Fits of steady-state friction–velocity curves to plateau points (casadi + IPOPT).

- the paper's static model (Section IV):  τ_f = sign(q̇)[Fc + Fv1(1 − exp(−|q̇|/Fv2))]
- LuGre's steady state:  τ_f = sign(q̇) g(q̇) + σ2 q̇,  g = Fc + (Fs − Fc) exp(−(q̇/vs)²)

Both are linear in all parameters but one velocity scale (Fv2, vs). A start is found by
solving the non-negative linear least squares on a log grid of that scale (so IPOPT never
starts in a wrong valley), then IPOPT refines all parameters together in scaled form.
Every plateau point has equal weight: plateau errors are dominated by systematic effects
(ripple, load, temperature), not by the sample noise their standard errors measure.

Where plateaus exist in both directions the static fit carries a torque offset b [N m]
(a sensor bias: τ_f,measured = τ_f + b), reported with its standard error; with one
direction only the symmetric model is fitted without it (the offset and the Coulomb level
cannot be told apart). IPOPT may return a value a hair outside a bound (its bound
relaxation, e.g. Fc = −3e-8): every solution is clipped into its bounds before use.
"""
from __future__ import annotations

from collections.abc import Callable

import casadi as ca
import numpy as np
from scipy.optimize import nnls

from bcfe_tools.errors import FitError
from bcfe_tools.friction import MODELS
from bcfe_tools.friction._ops import _NUMPY
from bcfe_tools.identify.nlp import FitResult, casadi_jacobian, covariance, propagated_stderr, solve_least_squares

MIN_POINTS = 6


def _check(v: np.ndarray, f: np.ndarray, joint: str, model: str) -> bool:
    """Enough points; returns True when both directions are present."""
    if v.shape[0] < MIN_POINTS:
        raise FitError(f"joint '{joint}', model {model}: only {v.shape[0]} plateaus found, "
                       f"at least {MIN_POINTS} are needed (constant-velocity sweeps at several speeds)")
    return bool(np.any(v > 0) and np.any(v < 0))


def both_directions(v: np.ndarray) -> bool:
    """True when the plateau velocities [rad/s] include both signs."""
    v = np.asarray(v, float)
    return bool(np.any(v > 0) and np.any(v < 0))


LARGE_N = 2000  # data points beyond which the fits use vector expressions and a reduced grid start


def _sym(n_points: int):
    """casadi's symbol type for a fit to ``n_points`` data: SX (scalar graph: fastest to
    evaluate for plateau points) up to ``LARGE_N``, else MX (vector operations: building the
    NLP and its derivatives does not grow with the number of samples, trajectory mode)."""
    return ca.SX if n_points <= LARGE_N else ca.MX


def _nnls_reduced(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, float]:
    """nnls(A, b) through A = Q R (tall A): the same minimiser from the (p, p) problem
    nnls(R, Qᵀb), and the full residual norm √(‖R x − Qᵀb‖² + ‖b‖² − ‖Qᵀb‖²). R from the
    Cholesky factor of AᵀA (Qᵀb = R⁻ᵀ Aᵀb), or a QR where AᵀA is not positive definite."""
    try:  # einsum, not BLAS: BLAS threads' start-up dominates a (N, 2–3) product on a busy machine
        R = np.linalg.cholesky(np.einsum("ni,nj->ij", A, A)).T
        qb = np.linalg.solve(R.T, np.einsum("ni,n->i", A, b))
    except np.linalg.LinAlgError:
        Q, R = np.linalg.qr(A)
        qb = Q.T @ b
    coef, rn = nnls(np.ascontiguousarray(R), qb)
    bb = float(np.einsum("n,n->", b, b))
    return coef, float(np.sqrt(max(rn ** 2 + bb - float(np.sum(qb * qb)), 0.0)))


def _grid_start(v: np.ndarray, f: np.ndarray, scales: np.ndarray, basis, sw=None) -> tuple[float, np.ndarray]:
    """Best (scale, linear coefficients ≥ 0) over a grid by non-negative least squares
    (rows scaled by ``sw`` = √weights when given; beyond ``LARGE_N`` rows through the
    QR-reduced problem, :func:`_nnls_reduced`)."""
    best = (np.inf, scales[0], None)
    solve = nnls if v.shape[0] <= LARGE_N else _nnls_reduced
    for s in scales:
        A = basis(v, s)
        coef, rnorm = solve(A, f) if sw is None else solve(A * sw[:, None], f * sw)
        if rnorm < best[0]:
            best = (rnorm, s, coef)
    return best[1], best[2]


def _unit_basis(model):
    """A model's columns in its non-speed steady parameters (fit start) from its law alone:
    the law at each such parameter 1 and the others 0, less the law at all 0 (exact for a law
    linear in them; only a start for IPOPT otherwise). For a model without ``linear_basis``."""
    steady = model.steady_parameters
    linear = [p for p in steady if p.fit_scale != "speed"]
    speeds = [p.name for p in steady if p.fit_scale == "speed"]

    def basis(v, *speed):
        def law(on):
            vals = {p.name: 0.0 for p in linear} | dict(zip(speeds, speed))
            if on is not None:
                vals[on.name] = 1.0
                for p in linear:  # a parameter fitted above another moves with it
                    if p.above == on.name:
                        vals[p.name] = 1.0
            args = [vals.get(p.name, p.steady_hold) for p in model.parameters]
            return np.asarray(model.law(v, args, np.sign(v), _NUMPY), float)

        zero = law(None)
        return np.column_stack([law(p) - zero for p in linear])

    return basis


def fit_model(model, v: np.ndarray, f: np.ndarray, joint: str = "?", weights: np.ndarray | None = None,
              offset: bool = False) -> FitResult:
    """Fit the steady-state law of friction model ``model`` (a :class:`~bcfe_tools.friction.FrictionModel`)
    to points (``v`` [rad/s], ``f`` [N m]), in the scaling and search ranges its parameters
    declare (:attr:`~bcfe_tools.friction.Parameter.fit_scale`, ``search_range``, ``above``):

        f = τ_f(v; θ) [+ b],   θ the model's steady parameters, its others at ``steady_hold``

    Torques are searched as multiples of f_max = max |f|, dampings of f_max / max |v|, velocity
    scales in log10 from ``search[0]`` × min |v| to ``search[1]`` × max |v|; a parameter
    ``above`` another is fitted as that one plus a difference ≥ 0. With one velocity scale
    the start is the best non-negative linear least squares on a log grid of it (60 points;
    the columns: the model's ``linear_basis``, else :func:`_unit_basis`), then IPOPT refines
    every parameter. ``offset``: also a torque offset b in [−f_max, f_max] (only with both
    directions); with one direction the symmetric model is fitted to |f| sign(v).
    ``weights``: per-point weights ≥ 0 (trajectory mode's samples), default equal.
    """
    v, f = np.asarray(v, float), np.asarray(f, float)
    both = _check(v, f, joint, model.name)
    with_b = bool(offset and both)
    steady = model.steady_parameters
    odd = [p.name for p in steady if not p.fit_scale]
    if odd:
        raise FitError(f"joint '{joint}', model {model.name}: parameter(s) {', '.join(odd)} have no fit scale "
                       "(unit N m, rad/s or N m s/rad, or a steady_hold)")
    av = np.abs(v)
    fmax = max(float(np.max(np.abs(f))), 1e-9)
    sg = np.sign(v)
    if not both:  # one direction: the symmetric model on |f|
        f = np.abs(f) * sg
    scale = {"torque": fmax, "damping": fmax / av.max()}
    ranges = {p.name: (p.search_range[0] * av.min(), p.search_range[1] * av.max()) for p in steady
              if p.fit_scale == "speed"}
    speeds = [p for p in steady if p.fit_scale == "speed"]
    linear = [p for p in steady if p.fit_scale != "speed"]
    sw = None if weights is None else np.sqrt(np.asarray(weights, float))
    basis = model.linear_basis or _unit_basis(model)
    if len(speeds) == 1:
        s0, coef = _grid_start(v, f, np.geomspace(*ranges[speeds[0].name], 60), basis, sw)
        start_speed = {speeds[0].name: s0}
    else:  # several velocity scales: each at the geometric middle of its range
        start_speed = {k: float(np.sqrt(lo * hi)) for k, (lo, hi) in ranges.items()}
        A = basis(v, *start_speed.values())
        coef, _ = nnls(A, f) if sw is None else nnls(A * sw[:, None], f * sw)
    coef = dict(zip((p.name for p in linear), coef))
    u = _sym(v.shape[0]).sym("u", len(steady) + with_b)
    sym, u0, lb, ub = {}, [], [], []
    for k, p in enumerate(steady):
        if p.fit_scale == "speed":
            lo, hi = ranges[p.name]
            sym[p.name] = 10 ** u[k]
            u0.append(np.log10(start_speed[p.name]))
            lb.append(np.log10(lo))
            ub.append(np.log10(hi))
            continue
        c = scale[p.fit_scale]
        sym[p.name] = sym[p.above] + u[k] * c if p.above else u[k] * c
        u0.append(coef[p.name] / c)
        lo, hi = p.search_range
        lb.append(max(float(lo), p.lower / c if not p.above else 0.0))
        ub.append(min(float(hi), p.upper / c))
    args = tuple(sym[p.name] if p.name in sym else p.steady_hold for p in model.parameters)
    r = model.steady_state(ca.DM(v), args, sign=ca.DM(sg)) - ca.DM(f)
    if with_b:
        r = r + u[len(steady)] * fmax
        u0, lb, ub = u0 + [0.0 / fmax], lb + [-1.0], ub + [1.0]
    if sw is not None:
        r = r * ca.DM(sw)
    x, status, it = solve_least_squares(u, r, u0, lb, ub, joint=joint, model=model.name)
    x = np.clip(x, lb, ub)  # IPOPT's bound relaxation (e.g. Fc = -3e-8)
    J, res = casadi_jacobian(u, r, x)
    cov = covariance(J, res)
    T = np.zeros((len(steady) + with_b,) * 2)  # T = ∂p/∂u at the optimum
    index = {p.name: k for k, p in enumerate(steady)}
    values, at_bound, above_se = [], [], {}
    for k, p in enumerate(steady):
        if p.fit_scale == "speed":
            values.append(10 ** x[k])
            T[k, k] = np.log(10) * values[k]
            if x[k] <= lb[k] + 1e-6 or x[k] >= ub[k] - 1e-6:
                at_bound.append(p.name)
        elif p.above:
            j = index[p.above]
            c = scale[p.fit_scale]
            values.append((x[j] + x[k]) * c)
            T[k, j], T[k, k] = c, c
            above_se[p.name] = float(np.sqrt(max(cov[k, k], 0.0)) * c)
        else:
            c = scale[p.fit_scale]
            values.append(x[k] * c)
            T[k, k] = c
    if with_b:
        T[-1, -1] = fmax
    se = propagated_stderr(cov, T)
    names = [p.name for p in steady]
    return FitResult(model.name, dict(zip(names, map(float, values))), dict(zip(names, map(float, se[:len(steady)]))),
                     _rms(res, sw), int(v.shape[0]), status, it, at_bound=tuple(at_bound), above_stderr=above_se,
                     offset=float(x[-1] * fmax) if with_b else None,
                     offset_stderr=float(se[-1]) if with_b else float("nan"), both_directions=both)


def fit_static(v: np.ndarray, f: np.ndarray, joint: str = "?", offset: bool | None = None,
               weights: np.ndarray | None = None) -> FitResult:
    """Fit Fc [N m], Fv1 [N m], Fv2 [rad/s] of the paper's static model to plateau points,
    plus a torque offset b [N m] (``offset``; default: when both directions are present):

        f = sign(v)[Fc + Fv1(1 − exp(−|v|/Fv2))] + b

    Args: v: plateau velocities [rad/s] (m,); f: plateau mean friction [N m] (m,);
    weights: per-point weights ≥ 0 (m,) (trajectory mode's samples), default equal.
    The offset and its standard error are ``offset``, ``offset_stderr`` of the result;
    ``at_bound`` holds "Fv2" when Fv2 ended on a bound of its search range (:func:`fit_model`).
    """
    return fit_model(MODELS["static"], v, f, joint, weights, offset=both_directions(v) if offset is None else offset)


def fit_lugre_steady(v: np.ndarray, f: np.ndarray, joint: str = "?", no_hump: bool = False,
                     weights: np.ndarray | None = None) -> FitResult:
    """Fit Fc, Fs [N m], vs [rad/s], σ2 [N m s/rad] of LuGre's steady state to plateau points
    (``f`` with any torque offset already removed; one direction: the symmetric model),
    :func:`fit_model` (the hump Fs − Fc's standard error in ``above_stderr["Fs"]``).

    ``no_hump=True`` fits Fc and σ2 only, with Fs = Fc (no Stribeck effect) and vs fixed at
    the slowest point's speed (a plateau's, or trajectory mode's slowest used sample's): the
    fallback when the data have nothing slow enough to see a hump (:mod:`.identifiability`).
    ``weights``: per-point weights ≥ 0 (trajectory mode's samples), default equal."""
    if not no_hump:
        return fit_model(MODELS["lugre"], v, f, joint, weights)
    v, f = np.asarray(v, float), np.asarray(f, float)
    both = _check(v, f, joint, "lugre")
    if not both:
        f = np.abs(f) * np.sign(v)
    av = np.abs(v)
    fmax = max(float(np.max(np.abs(f))), 1e-9)
    sw = None if weights is None else np.sqrt(np.asarray(weights, float))
    return _fit_lugre_flat(v, f, joint, fmax, fmax / av.max(), float(av.min()), sw)


def _rms(res: np.ndarray, sw: np.ndarray | None) -> float:
    """RMS of the (weighted) residual: the weighted RMS when ``sw`` = √weights is given."""
    return float(np.sqrt(np.mean(res ** 2) if sw is None else np.sum(res ** 2) / max(np.sum(sw ** 2), 1e-300)))


def _fit_lugre_flat(v, f, joint, fmax, s2_scale, vs_fixed, sw=None) -> FitResult:
    """LuGre's steady state with Fs = Fc: f = sign(v) Fc + σ2 v, bounded linear least squares
    (rows scaled by ``sw`` = √weights when given)."""
    u = _sym(v.shape[0]).sym("u", 2)
    r = ca.DM(np.sign(v)) * u[0] * fmax + ca.DM(v) * u[1] * s2_scale - ca.DM(f)
    A = np.column_stack([np.sign(v), v])
    if sw is not None:
        r = r * ca.DM(sw)
        A, f = A * sw[:, None], f * sw
    c0, _ = nnls(A, f)
    lb, ub = [0.0, 0.0], [10.0, 10.0]
    x, status, it = solve_least_squares(u, r, [c0[0] / fmax, c0[1] / s2_scale], lb, ub, joint=joint, model="lugre")
    x = np.clip(x, lb, ub)
    J, res = casadi_jacobian(u, r, x)
    se_p = propagated_stderr(covariance(J, res), np.diag([fmax, s2_scale]))
    Fc, s2 = float(x[0] * fmax), float(x[1] * s2_scale)
    params = {"Fc": Fc, "Fs": Fc, "vs": vs_fixed, "sigma2": s2}
    stderr = {"Fc": float(se_p[0]), "Fs": float("nan"), "vs": float("nan"), "sigma2": float(se_p[1])}
    return FitResult("lugre", params, stderr, _rms(res, sw), int(v.shape[0]), status, it, no_hump=True,
                     both_directions=both_directions(v))


#: The models identify fits in steps of their own: the paper's static model first (with the
#: torque offset the others are fitted without), LuGre (no-hump fallback, presliding fit of
#: σ0, σ1), the per-direction static model (with --asymmetric). Every other registered model
#: is fitted by :func:`fit_model`, or by the function a model's module puts in ``STEADY_FITS``.
OWN_STEPS = ("static", "lugre", "asymmetric")
#: model name → fit(model, v, f, joint, weights) -> FitResult, replacing :func:`fit_model` for it
STEADY_FITS: dict[str, Callable] = {}


def other_models() -> tuple[str, ...]:
    """The registered models without steps of their own (:data:`OWN_STEPS`), in registry order."""
    return tuple(m for m in MODELS if m not in OWN_STEPS)


def fit_other_models(v: np.ndarray, f: np.ndarray, joint: str = "?",
                     weights: np.ndarray | None = None) -> dict[str, FitResult]:
    """model → the steady-state fit of every model of :func:`other_models` to the points
    (``v`` [rad/s], ``f`` [N m], torque offset removed; ``weights`` as :func:`fit_model`)."""
    return {m: STEADY_FITS.get(m, fit_model)(MODELS[m], v, f, joint, weights) for m in other_models()}


def static_curve(params: dict, v: np.ndarray) -> np.ndarray:
    """Static model [N m] at velocities ``v`` [rad/s]."""
    return MODELS["static"].steady_state(np.asarray(v, float), params)


def lugre_curve(params: dict, v: np.ndarray) -> np.ndarray:
    """LuGre steady state [N m] at velocities ``v`` [rad/s]."""
    return MODELS["lugre"].steady_state(np.asarray(v, float), {"sigma0": 1.0, "sigma1": 0.0, **params})
