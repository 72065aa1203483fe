"""Fits of steady-state friction–velocity curves to plateau points (casadi + IPOPT).

- the paper's static model (Section IV):  τ_f = sign(q̇)[Fc + Fv1(1 − exp(−|q̇|/Fv2))]
- LuGre's steady state:  τ_f = sign(q̇) g(q̇) + σ2 q̇,  g = Fc + (Fs − Fc) exp(−(q̇/vs)²)

Both are linear in all parameters but one velocity scale (Fv2, vs). A start is found by
solving the non-negative linear least squares on a log grid of that scale (so IPOPT never
starts in a wrong valley), then IPOPT refines all parameters together in scaled form.
Every plateau point has equal weight: plateau errors are dominated by systematic effects
(ripple, load, temperature), not by the sample noise their standard errors measure.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
from scipy.optimize import nnls

from bcfe_tools.errors import FitError
from bcfe_tools.friction import lugre_steady_state, static_friction
from bcfe_tools.identify.nlp import FitResult, casadi_jacobian, jacobian_stderr, solve_least_squares

MIN_POINTS = 6


def _check(v: np.ndarray, f: np.ndarray, joint: str, model: str) -> None:
    if v.shape[0] < MIN_POINTS:
        raise FitError(f"joint '{joint}', model {model}: only {v.shape[0]} plateaus found, "
                       f"at least {MIN_POINTS} are needed (constant-velocity sweeps at several speeds)")
    if not (np.any(v > 0) and np.any(v < 0)):
        raise FitError(f"joint '{joint}', model {model}: plateaus in one direction only; "
                       f"both directions are needed")


def _grid_start(v: np.ndarray, f: np.ndarray, scales: np.ndarray, basis) -> tuple[float, np.ndarray]:
    """Best (scale, linear coefficients ≥ 0) over a grid by non-negative least squares."""
    best = (np.inf, scales[0], None)
    for s in scales:
        A = basis(v, s)
        coef, rnorm = nnls(A, f)
        if rnorm < best[0]:
            best = (rnorm, s, coef)
    return best[1], best[2]


def fit_static(v: np.ndarray, f: np.ndarray, joint: str = "?") -> FitResult:
    """Fit Fc [N m], Fv1 [N m], Fv2 [rad/s] of the paper's static model to plateau points.

    Args: v: plateau velocities [rad/s] (m,); f: plateau mean friction [N m] (m,).
    """
    v, f = np.asarray(v, float), np.asarray(f, float)
    _check(v, f, joint, "static")
    av = np.abs(v)
    fmax = max(float(np.max(np.abs(f))), 1e-9)
    s_lo, s_hi = 0.2 * av.min(), 20.0 * av.max()

    def basis(vv, s):
        sg = np.sign(vv)
        return np.column_stack([sg, sg * -np.expm1(-np.abs(vv) / s)])

    s0, (c0, c1) = _grid_start(v, f, np.geomspace(s_lo, s_hi, 60), basis)
    scale = np.array([fmax, fmax])
    u = ca.SX.sym("u", 3)  # Fc/fmax, Fv1/fmax, log10(Fv2)
    Fc, Fv1, Fv2 = u[0] * fmax, u[1] * fmax, 10 ** u[2]
    r = static_friction(ca.DM(v), Fc, Fv1, Fv2, sign=ca.DM(np.sign(v))) - ca.DM(f)
    u0 = [c0 / fmax, c1 / fmax, np.log10(s0)]
    lb = [0.0, 0.0, np.log10(s_lo)]
    ub = [10.0, 50.0, np.log10(s_hi)]
    x, status, it = solve_least_squares(u, r, u0, lb, ub, joint=joint, model="static")
    p = np.array([x[0] * scale[0], x[1] * scale[1], 10 ** x[2]])
    J, res = casadi_jacobian(u, r, x)
    se_u = jacobian_stderr(J, res)
    se = np.array([se_u[0] * scale[0], se_u[1] * scale[1], se_u[2] * np.log(10) * p[2]])
    rms = float(np.sqrt(np.mean(res ** 2)))
    names = ("Fc", "Fv1", "Fv2")
    return FitResult("static", dict(zip(names, map(float, p))), dict(zip(names, map(float, se))),
                     rms, int(v.shape[0]), status, it)


def fit_lugre_steady(v: np.ndarray, f: np.ndarray, joint: str = "?") -> FitResult:
    """Fit Fc, Fs [N m], vs [rad/s], σ2 [N m s/rad] of LuGre's steady state to plateau points."""
    v, f = np.asarray(v, float), np.asarray(f, float)
    _check(v, f, joint, "lugre")
    av = np.abs(v)
    fmax = max(float(np.max(np.abs(f))), 1e-9)
    s2_scale = fmax / av.max()
    vs_lo, vs_hi = 0.3 * av.min(), 0.5 * av.max()

    def basis(vv, s):
        sg = np.sign(vv)
        return np.column_stack([sg, sg * np.exp(-((vv / s) ** 2)), vv])

    vs0, (c0, d0, k0) = _grid_start(v, f, np.geomspace(vs_lo, vs_hi, 60), basis)
    u = ca.SX.sym("u", 4)  # Fc/fmax, (Fs-Fc)/fmax, log10(vs), sigma2/s2_scale
    Fc, dF, vs, s2 = u[0] * fmax, u[1] * fmax, 10 ** u[2], u[3] * s2_scale
    r = lugre_steady_state(ca.DM(v), Fc, Fc + dF, vs, s2, sign=ca.DM(np.sign(v))) - ca.DM(f)
    u0 = [c0 / fmax, d0 / fmax, np.log10(vs0), k0 / s2_scale]
    lb = [0.0, 0.0, np.log10(vs_lo), 0.0]
    ub = [10.0, 10.0, np.log10(vs_hi), 10.0]
    x, status, it = solve_least_squares(u, r, u0, lb, ub, joint=joint, model="lugre")
    J, res = casadi_jacobian(u, r, x)
    n, p_ = J.shape
    s2r = float(res @ res) / max(n - p_, 1)
    cov_u = np.linalg.pinv(J.T @ J, rcond=1e-12) * s2r
    # p = T(u): Fc, Fs = Fc + dF, vs, sigma2 — propagate the covariance through T's Jacobian
    vs_v = 10 ** x[2]
    T = np.array([[fmax, 0, 0, 0], [fmax, fmax, 0, 0], [0, 0, np.log(10) * vs_v, 0], [0, 0, 0, s2_scale]])
    se = np.sqrt(np.clip(np.diag(T @ cov_u @ T.T), 0, None))
    vals = np.array([x[0] * fmax, (x[0] + x[1]) * fmax, vs_v, x[3] * s2_scale])
    rms = float(np.sqrt(np.mean(res ** 2)))
    names = ("Fc", "Fs", "vs", "sigma2")
    return FitResult("lugre_steady", dict(zip(names, map(float, vals))), dict(zip(names, map(float, se))),
                     rms, int(v.shape[0]), status, it)


def static_curve(params: dict, v: np.ndarray) -> np.ndarray:
    """Static model [N m] at velocities ``v`` [rad/s]."""
    return static_friction(np.asarray(v, float), params["Fc"], params["Fv1"], params["Fv2"])


def lugre_curve(params: dict, v: np.ndarray) -> np.ndarray:
    """LuGre steady state [N m] at velocities ``v`` [rad/s]."""
    return lugre_steady_state(np.asarray(v, float), params["Fc"], params["Fs"], params["vs"], params["sigma2"])
