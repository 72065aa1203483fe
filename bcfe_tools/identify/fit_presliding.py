"""σ0 and σ1 of LuGre from presliding segments: a time-series fit of the bristle ODE.

    ż = q̇ − σ0 |q̇| z / g(q̇),   τ_f = σ0 z + σ1 ż + σ2 q̇     (Canudas de Wit et al. 1995)

with Fc, Fs, vs, σ2 fixed from the steady-state fit. The measured position is smoothed
(quantised encoders make single-count velocity spikes) and differenced, so the velocity is
piecewise constant over each sample; over such a step the ODE has an exact solution
(:func:`bcfe_tools.friction.lugre_z_step`), so the simulation is exact at the log's own
sample time and needs no sub-steps, at any stiffness. The simulation is written as casadi
symbols (single shooting; one free initial bristle force σ0 z0 per segment) and the
simulation error against the measured friction τ − RNEA is minimised with IPOPT.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from bcfe_tools.errors import FitError
from bcfe_tools.friction import bristle_step, lugre_z_step, stribeck_g
from bcfe_tools.identify.nlp import FitResult, covariance, propagated_stderr, solve_least_squares
from bcfe_tools.identify.segments import moving_average

Q_SMOOTH_S = 0.01  # [s] moving average on q before differencing
STEP_S = 0.004  # [s] simulation step: samples are decimated to it (the step is exact at any length)
SIGMA0_RANGE = (1e1, 1e8)  # [N m/rad]
SIGMA1_SCALE = 1e2  # [N m s/rad]


def _segment_inputs(t, q, f, dt, every: int):
    """(velocities [rad/s] over each step, measured friction [N m] at each step's end), with
    q smoothed, then both decimated to every ``every``-th sample (friction averaged)."""
    qs = moving_average(np.asarray(q, float), max(int(round(Q_SMOOTH_S / dt)), 1))[::every]
    fa = moving_average(np.asarray(f, float), every)[::every]
    v = np.diff(qs) / (dt * every)  # piecewise constant over each step
    return v, fa[1:]


def simulate(v: np.ndarray, dt: float, w0: float, sigma0: float, sigma1: float, steady: dict) -> np.ndarray:
    """Friction [N m] predicted at the end of each step for velocities ``v`` [rad/s] (numpy),
    starting from bristle force σ0 z0 = ``w0`` [N m]."""
    z = w0 / sigma0
    out = np.empty(v.shape[0])
    for k in range(v.shape[0]):
        z, zd = lugre_z_step(z, v[k], dt, steady["Fc"], steady["Fs"], steady["vs"], sigma0)
        out[k] = sigma0 * z + sigma1 * zd + steady["sigma2"] * v[k]
    return out


def _step_function() -> ca.Function:
    """One exact LuGre step (:func:`~bcfe_tools.friction.bristle_step`, the same law as the
    numpy simulation) on casadi symbols: (z, v, c, σ0, σ1, σ2) -> (z⁺, τ̂) with a h = σ0 c."""
    z, v, c, s0, s1, s2 = (ca.SX.sym(n) for n in ("z", "v", "c", "s0", "s1", "s2"))
    zn, zd = bristle_step(z, v, DT_SYM, s0 * c)
    tau = s0 * zn + s1 * zd + s2 * v
    return ca.Function("lugre_step", [z, v, c, s0, s1, s2, DT_SYM], [zn, tau])


DT_SYM = ca.SX.sym("h")
_STEP = _step_function()


def _symbolic(v: np.ndarray, dt: float, w0, s0, s1, steady: dict):
    """The same simulation on casadi symbols (σ0, σ1, w0 symbolic; velocities numeric)."""
    g = stribeck_g(v, steady["Fc"], steady["Fs"], steady["vs"])
    c = np.abs(v) / g * dt  # a h = σ0 c
    n = v.shape[0]
    sim = _STEP.mapaccum("sim", n, [0], [0])
    W0, S0, S1 = ca.MX.sym("w0"), ca.MX.sym("s0"), ca.MX.sym("s1")
    _, tau = sim(W0 / S0, ca.DM(v).T, ca.DM(c).T, S0, S1, steady["sigma2"], dt)
    f = ca.Function("seg", [W0, S0, S1], [tau.T]).expand()
    return f(w0, s0, s1)


def fit_presliding(segments: list[tuple[np.ndarray, np.ndarray, np.ndarray]], steady: dict,
                   joint: str = "?") -> FitResult:
    """Fit σ0 [N m/rad] and σ1 [N m s/rad] to presliding segments.

    Args:
        segments: list of (t [s], q [rad], friction [N m]) arrays of one joint.
        steady: Fc, Fs, vs, sigma2 from :func:`~bcfe_tools.identify.fit_steady.fit_lugre_steady`.
    """
    if not segments:
        raise FitError(f"joint '{joint}', model lugre: no presliding segment found (a slow torque ramp "
                       f"below breakaway with the joint still is needed for σ0 and σ1)")
    dt0 = float(np.median(np.diff(segments[0][0])))
    every = max(int(round(STEP_S / dt0)), 1)
    dt = dt0 * every
    data = [_segment_inputs(t, q, f, dt0, every) for t, q, f in segments]
    fs = max(float(steady["Fs"]), 1e-9)
    # start: σ0 from the slope of friction against displacement near the middle of the range
    slopes = []
    for (t, q, f) in segments:
        dq_span = np.ptp(q)
        if dq_span > 0:
            slopes.append(np.ptp(np.asarray(f)) / dq_span)
    s0_start = float(np.clip(np.median(slopes) if slopes else 1e4, *SIGMA0_RANGE))
    m = len(data)
    u = ca.SX.sym("u", 2 + m)  # log10 σ0, σ1/SIGMA1_SCALE, (σ0 z0)_i / Fs
    s0, s1 = 10 ** u[0], u[1] * SIGMA1_SCALE
    res = ca.vertcat(*[_symbolic(v, dt, u[2 + i] * fs, s0, s1, steady) - f for i, (v, f) in enumerate(data)])
    lb = [np.log10(SIGMA0_RANGE[0]), 0.0] + [-1.0] * m
    ub = [np.log10(SIGMA0_RANGE[1]), 1e3] + [1.0] * m
    w0 = [float(np.clip(f[0] / fs, -1, 1)) for _, f in data]
    last: FitError | None = None
    # Gauss–Newton Hessian from two starts, then the exact Hessian (slower, more robust)
    for s0_try, s1_try, gn in ((s0_start, 1.0, True), (3 * s0_start, 10.0, True), (s0_start, 1.0, False)):
        u0 = [np.log10(np.clip(s0_try, *SIGMA0_RANGE)), s1_try] + w0
        try:
            x, status, it = solve_least_squares(u, res, u0, lb, ub, joint=joint, model="lugre (presliding)",
                                               gauss_newton=gn)
            break
        except FitError as exc:
            last = exc
    else:
        raise last
    fun = ca.Function("r", [u], [res, ca.jacobian(res, u)])
    r, J = fun(x)
    r, J = np.asarray(r).ravel(), np.asarray(J)
    sigma0, sigma1 = 10 ** x[0], max(x[1], 0.0) * SIGMA1_SCALE
    T = np.zeros((2, J.shape[1]))  # σ0 = 10^u0, σ1 = u1 · SIGMA1_SCALE; the initial states are nuisance
    T[0, 0], T[1, 1] = np.log(10) * sigma0, SIGMA1_SCALE
    se_p = propagated_stderr(covariance(J, r), T)
    se = {"sigma0": float(se_p[0]), "sigma1": float(se_p[1])}
    return FitResult("lugre", {"sigma0": float(sigma0), "sigma1": float(sigma1)}, se,
                     float(np.sqrt(np.mean(r ** 2))), int(r.shape[0]), status, it, part="presliding", segments=m)
