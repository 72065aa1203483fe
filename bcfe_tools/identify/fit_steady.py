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

import casadi as ca
import numpy as np
from scipy.optimize import nnls

from bcfe_tools.errors import FitError
from bcfe_tools.friction import MODELS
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


def fit_static(v: np.ndarray, f: np.ndarray, joint: str = "?", offset: bool | None = None,
               weights: np.ndarray | None = None) -> FitResult:
    """Fit Fc [N m], Fv1 [N m], Fv2 [rad/s] of the paper's static model to plateau points,
    plus a torque offset b [N m] (``offset``; default: when both directions are present):

        f = sign(v)[Fc + Fv1(1 − exp(−|v|/Fv2))] + b

    Args: v: plateau velocities [rad/s] (m,); f: plateau mean friction [N m] (m,);
    weights: per-point weights ≥ 0 (m,) (trajectory mode's samples), default equal.
    The offset and its standard error are in ``extra["offset"]``, ``extra["offset_stderr"]``;
    ``extra["Fv2_at_bound"]`` is 1 when Fv2 ended on a bound of its search range.
    """
    v, f = np.asarray(v, float), np.asarray(f, float)
    both = _check(v, f, joint, "static")
    with_b = both if offset is None else bool(offset and both)
    av = np.abs(v)
    fmax = max(float(np.max(np.abs(f))), 1e-9)
    s_lo, s_hi = 0.2 * av.min(), 20.0 * av.max()
    sg = np.sign(v)
    f_fit = f if both else np.abs(f) * sg  # one direction: the symmetric model on |f|

    def basis(vv, s):
        cols = [np.sign(vv), np.sign(vv) * -np.expm1(-np.abs(vv) / s)]
        return np.column_stack(cols)

    b0 = 0.0  # start of the offset; IPOPT refines it with the rest
    sw = None if weights is None else np.sqrt(np.asarray(weights, float))
    s0, (c0, c1) = _grid_start(v, f_fit, np.geomspace(s_lo, s_hi, 60), basis, sw)
    n_u = 4 if with_b else 3
    u = _sym(v.shape[0]).sym("u", n_u)  # Fc/fmax, Fv1/fmax, log10(Fv2)[, b/fmax]
    Fc, Fv1, Fv2 = u[0] * fmax, u[1] * fmax, 10 ** u[2]
    r = MODELS["static"].steady_state(ca.DM(v), (Fc, Fv1, Fv2), sign=ca.DM(sg)) - ca.DM(f_fit)
    u0 = [c0 / fmax, c1 / fmax, np.log10(s0)]
    lb = [0.0, 0.0, np.log10(s_lo)]
    ub = [10.0, 50.0, np.log10(s_hi)]
    if with_b:
        r = r + u[3] * fmax
        u0, lb, ub = u0 + [b0 / fmax], lb + [-1.0], ub + [1.0]
    if sw is not None:
        r = r * ca.DM(sw)
    x, status, it = solve_least_squares(u, r, u0, lb, ub, joint=joint, model="static")
    x = np.clip(x, lb, ub)  # IPOPT's bound relaxation (e.g. Fc = -3e-8)
    p = np.array([x[0] * fmax, x[1] * fmax, 10 ** x[2]])
    J, res = casadi_jacobian(u, r, x)
    # p = (Fc, Fv1, Fv2[, b]) = (u0 fmax, u1 fmax, 10^u2[, u3 fmax]): diagonal ∂p/∂u
    se_all = propagated_stderr(covariance(J, res), np.diag([fmax, fmax, np.log(10) * p[2]] + [fmax] * with_b))
    se = se_all[:3]
    rms = _rms(res, sw)
    names = ("Fc", "Fv1", "Fv2")
    at_bound = float(x[2] <= lb[2] + 1e-6 or x[2] >= ub[2] - 1e-6)
    extra = {"Fv2_at_bound": at_bound, "both_directions": float(both)}
    if with_b:
        extra.update(offset=float(x[3] * fmax), offset_stderr=float(se_all[3]))
    return FitResult("static", dict(zip(names, map(float, p))), dict(zip(names, map(float, se))),
                     rms, int(v.shape[0]), status, it, extra=extra)


def fit_lugre_steady(v: np.ndarray, f: np.ndarray, joint: str = "?", no_hump: bool = False,
                     weights: np.ndarray | None = None) -> FitResult:
    """Fit Fc, Fs [N m], vs [rad/s], σ2 [N m s/rad] of LuGre's steady state to plateau points
    (``f`` with any torque offset already removed; one direction: the symmetric model).

    ``no_hump=True`` fits Fc and σ2 only, with Fs = Fc (no Stribeck effect) and vs fixed at
    the slowest point's speed (a plateau's, or trajectory mode's slowest used sample's): the
    fallback when the data have nothing slow enough to see a hump (:mod:`.identifiability`).
    ``weights``: per-point weights ≥ 0 (trajectory mode's samples), default equal."""
    v, f = np.asarray(v, float), np.asarray(f, float)
    both = _check(v, f, joint, "lugre")
    if not both:
        f = np.abs(f) * np.sign(v)
    av = np.abs(v)
    fmax = max(float(np.max(np.abs(f))), 1e-9)
    s2_scale = fmax / av.max()
    vs_lo, vs_hi = 0.3 * av.min(), 0.5 * av.max()
    sw = None if weights is None else np.sqrt(np.asarray(weights, float))
    if no_hump:
        return _fit_lugre_flat(v, f, joint, fmax, s2_scale, float(av.min()), sw)

    def basis(vv, s):
        sg = np.sign(vv)
        return np.column_stack([sg, sg * np.exp(-((vv / s) ** 2)), vv])

    vs0, (c0, d0, k0) = _grid_start(v, f, np.geomspace(vs_lo, vs_hi, 60), basis, sw)
    u = _sym(v.shape[0]).sym("u", 4)  # Fc/fmax, (Fs-Fc)/fmax, log10(vs), sigma2/s2_scale
    Fc, dF, vs, s2 = u[0] * fmax, u[1] * fmax, 10 ** u[2], u[3] * s2_scale
    # σ0, σ1 do not enter the steady state (placeholders 1, 0)
    r = MODELS["lugre"].steady_state(ca.DM(v), (Fc, Fc + dF, vs, 1.0, 0.0, s2), sign=ca.DM(np.sign(v))) - ca.DM(f)
    if sw is not None:
        r = r * ca.DM(sw)
    u0 = [c0 / fmax, d0 / fmax, np.log10(vs0), k0 / s2_scale]
    lb = [0.0, 0.0, np.log10(vs_lo), 0.0]
    ub = [10.0, 10.0, np.log10(vs_hi), 10.0]
    x, status, it = solve_least_squares(u, r, u0, lb, ub, joint=joint, model="lugre")
    x = np.clip(x, lb, ub)  # IPOPT's bound relaxation
    J, res = casadi_jacobian(u, r, x)
    cov_u = covariance(J, res)
    # p = T(u): Fc, Fs = Fc + dF, vs, sigma2 — propagate the covariance through T's Jacobian
    vs_v = 10 ** x[2]
    T = np.array([[fmax, 0, 0, 0], [fmax, fmax, 0, 0], [0, 0, np.log(10) * vs_v, 0], [0, 0, 0, s2_scale]])
    se = propagated_stderr(cov_u, T)
    vals = np.array([x[0] * fmax, (x[0] + x[1]) * fmax, vs_v, x[3] * s2_scale])
    rms = _rms(res, sw)
    names = ("Fc", "Fs", "vs", "sigma2")
    extra = {"hump_se": float(np.sqrt(max(cov_u[1, 1], 0.0)) * fmax),
             "vs_at_bound": float(x[2] <= lb[2] + 1e-6 or x[2] >= ub[2] - 1e-6)}
    return FitResult("lugre_steady", dict(zip(names, map(float, vals))), dict(zip(names, map(float, se))),
                     rms, int(v.shape[0]), status, it, extra=extra)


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
    return FitResult("lugre_steady", params, stderr, _rms(res, sw), int(v.shape[0]),
                     status, it, extra={"no_hump": 1.0})


def static_curve(params: dict, v: np.ndarray) -> np.ndarray:
    """Static model [N m] at velocities ``v`` [rad/s]."""
    return MODELS["static"].steady_state(np.asarray(v, float), params)


def lugre_curve(params: dict, v: np.ndarray) -> np.ndarray:
    """LuGre steady state [N m] at velocities ``v`` [rad/s]."""
    return MODELS["lugre"].steady_state(np.asarray(v, float), {"sigma0": 1.0, "sigma1": 0.0, **params})
