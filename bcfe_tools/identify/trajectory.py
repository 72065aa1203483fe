"""Trajectory mode: friction from any motion, the base inertial parameters identified with it.

For logs without plateaus (excitation trajectories, continuous motion). Every logged joint's
torque row of eq. (1) with friction, τ = Y(q, q̇, q̈) φ + τ_f(q̇) + b, is stacked over the log:

1. signals: resampled to a uniform grid if irregular; q̇ low-passed with a zero-phase
   Butterworth filter (``FILTER_HZ``, forward-backward: no lag); q̈ the Savitzky–Golay
   derivative of the filtered q̇ (or the log's ``ddq_`` column); τ left unfiltered (a
   filter would smear friction's step at reversals into the samples used; its noise is
   zero-mean and averages out in the least squares); decimated to ``RATE_HZ``;
2. weights: samples slower than ``REVERSAL_SPEED`` get none (reversals: sign(q̇) undefined),
   and so do samples within ``REVERSAL_TRAVEL`` of travel after a reversal (or the log's
   start): there friction is still in its presliding transient from one sliding direction to
   the other (the bristles' deflection reverses over a few presliding displacements Fs/σ0,
   and σ1 ż adds to it), not on the steady curve the models describe; the others 1 / (1 + (M_jj δq̈ / σ_τ)²), δq̈ the disagreement of
   two q̈ estimates (windows 31 and 62 ms), σ_τ the residual scale: samples whose q̈ is
   uncertain count less (as Gaz et al. 2019 and FIGAROH filter them);
3. linear least squares on [Y_B, friction columns]: the base parameters β (:mod:`.regressor`,
   QR with a rank tolerance) jointly with Coulomb, viscous and offset per joint; its
   condition number (columns scaled to unit norm) is reported;
4. the nonlinear static model (Fc, Fv1, Fv2, offset b per joint) refitted with casadi/IPOPT
   on τ − Y_B β, then β re-solved with that friction removed; ``ITERATIONS`` times (both
   steps lower the same weighted cost);
5. physical consistency enforced: the standard parameters φ of a log-Cholesky
   parametrisation (every link's pseudo-inertia U Uᵀ, Wensing et al. 2017, Rucker and
   Wensing 2022: consistent for any value) minimising the growth of the weighted torque
   residual, (G φ − β)ᵀ Y_Bᵀ W Y_B (G φ − β), plus a small pull toward the prior
   (:func:`.regressor.consistent_parameters`); β := G φ and the friction refitted with it
   (``consistent=False``: skipped, only checked);
6. standard errors of every parameter from the joint Jacobian [Y_B, ∂τ_f/∂θ] at the end;
   the inertial correction Y_B(β − β_prior) reported per joint as an RMS torque, and the
   standard parameters nearest the prior with those base parameters checked for physical
   consistency (:func:`.regressor.physical_consistency`);
7. with ``asymmetric``, the per-direction static model fitted to each direction's samples
   τ − Y_B β with the same weights (:func:`.asymmetric.fit_asymmetric_samples`);
8. with ``load_coulomb``, a load-dependent Coulomb term k sign(q̇) |τ_L| per joint in every
   friction fit (Coulomb friction of a reducer grows with the torque it transmits), τ_L the
   link-side rigid-body torque of the prior model along the filtered motion (Y φ_prior
   without the armatures), for joints whose |τ_L| spans at least ``LOAD_SPAN`` over the
   used samples; k ≥ 0 is fitted with the static model (a weighted linear least squares
   on a log grid of Fv2 for its start, then alternated with the static fit), and the
   static model is the friction at zero load (the condition of the upright plateau sweeps).

The plant is never used: q, q̇, τ of the log and the robot model (the prior) only.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from bcfe_tools.errors import FitError
from bcfe_tools.identify import regressor as reg
from bcfe_tools.friction import MODELS
from bcfe_tools.identify.fit_steady import fit_lugre_steady, fit_static
from bcfe_tools.identify.identifiability import assess_lugre, assess_static, one_direction_flags, stribeck_resolved
from bcfe_tools.identify.log import Log
from bcfe_tools.identify.nlp import FitResult, covariance, propagated_stderr
from bcfe_tools.identify.samples import FrictionSamples, PlateauPoint, filtered_ddq
from bcfe_tools.identify.segments import Plateau, _runs

RATE_HZ = 100.0  # [Hz] rate of the regression after filtering
FILTER_HZ = 8.0  # [Hz] zero-phase low-pass on q̇
REVERSAL_SPEED = 0.03  # [rad/s] slower samples carry no weight
REVERSAL_TRAVEL = 2e-3  # [rad] samples closer than this to the last reversal carry no weight
MIN_HUMP_SAMPLES = 20  # weighted samples below HUMP_SAMPLE_SPEEDS vs for a Stribeck hump to count as seen
HUMP_SAMPLE_SPEEDS = 1.0  # [-] (the hump is e^-1 of Fs - Fc at vs: below it the data see Fs, above only its tail)
ITERATIONS = 2
N_BINS = 12  # velocity bins per direction for the curve's points (plots, identifiability verdicts)
MIN_SAMPLES = 200  # weighted samples per joint
LOAD_SPAN = 1.0  # [N m] |τ_L| must span this (5th to 95th percentile) for the load-dependent Coulomb term
LOAD_ALTERNATIONS = 2  # static fit ↔ load coefficient, after the linear start
EDGE_S = 2.0 / FILTER_HZ + 0.031  # [s] the filters' start-up at a log piece's ends (low-pass + q̈ window)
RESET_RAD = 0.05  # [rad] a position jump beyond the velocity's travel by this much is a reset
DIRECTION_SHARE = 0.1  # each direction needs this share of a joint's used samples for a torque offset


@dataclass(frozen=True)
class InertialReport:
    """What trajectory mode found about the rigid-body model.

    Attributes:
        n_standard: standard parameters (10 per link + armatures); n_base: base parameters;
        condition: condition number of the column-scaled weighted regressor [Y_B, friction];
        correction_rms: joint → RMS over the log of Y_B (β − β_prior) [N m] (what the prior
            model's torque was wrong by); prior_rms: joint → RMS of τ − RNEA_prior − τ_f [N m];
        fit_rms: joint → weighted RMS residual of the final fit [N m];
        relative_correction: ‖β − β_prior‖ / ‖β_prior‖; problems: physical-consistency
        problems of the standard parameters used (empty: consistent); enforced: whether
        consistency was enforced (stage 6); unconstrained_problems: those of the
        unconstrained β's completion; fit_rms_unconstrained: joint → the weighted RMS residual
        [N m] with the unconstrained β (compare ``fit_rms``: the cost of consistency);
        consistency_status: IPOPT's status of the consistent fit.
        load_coeff, load_coeff_stderr: joint → the load-dependent Coulomb coefficient k [-]
            and its standard error, for the joints it was fitted for (``load_coulomb``);
            load_coulomb: whether it was asked for.
        used_samples: joint → the samples that carried weight (faster than REVERSAL_SPEED
            and REVERSAL_TRAVEL past a reversal, clear of the log pieces' edges), of
            ``samples`` at ``RATE_HZ``; pieces: parts of the log between time gaps and
            resets; edge_samples: samples within EDGE_S of a piece's ends (no weight).
    """

    n_standard: int
    n_base: int
    condition: float
    correction_rms: dict[str, float]
    prior_rms: dict[str, float]
    fit_rms: dict[str, float]
    relative_correction: float
    problems: list[str] = field(default_factory=list)
    enforced: bool = False
    unconstrained_problems: list[str] = field(default_factory=list)
    fit_rms_unconstrained: dict[str, float] = field(default_factory=dict)
    consistency_status: str = ""
    load_coulomb: bool = False
    load_coeff: dict[str, float] = field(default_factory=dict)
    load_coeff_stderr: dict[str, float] = field(default_factory=dict)
    used_samples: dict[str, int] = field(default_factory=dict)
    samples: int = 0
    pieces: int = 1
    edge_samples: int = 0

    def as_dict(self) -> dict:
        return {"n_standard_parameters": self.n_standard, "n_base_parameters": self.n_base,
                "condition_number": self.condition, "inertial_correction_rms": self.correction_rms,
                "prior_model_rms": self.prior_rms, "fit_rms": self.fit_rms,
                "relative_base_parameter_correction": self.relative_correction,
                "physically_consistent": not self.problems, "consistency_problems": list(self.problems),
                "consistency_enforced": self.enforced, "consistency_solver_status": self.consistency_status,
                "unconstrained_consistency_problems": list(self.unconstrained_problems),
                "fit_rms_unconstrained": self.fit_rms_unconstrained,
                "load_dependent_coulomb": {"requested": self.load_coulomb, "coeff": self.load_coeff,
                                           "stderr": self.load_coeff_stderr,
                                           "law": "Fc + k |tau_L|, tau_L the link-side rigid-body torque; "
                                                  "static parameters at zero load"},
                "samples": {"rate_hz": RATE_HZ, "total": self.samples, "used": self.used_samples,
                            "rule": f"|dq| >= {REVERSAL_SPEED:g} rad/s and >= {REVERSAL_TRAVEL:g} rad past the last "
                                    f"reversal (presliding transient excluded), >= {EDGE_S:g} s from the log's "
                                    "ends, time gaps and resets (filter start-up excluded)",
                            "pieces": self.pieces, "edge_samples": self.edge_samples}}


@dataclass(frozen=True)
class Prepared:
    """Filtered, decimated signals of every model joint, arrays (T, n); ``logged``: indices
    of the fitted joints; ``inner``: samples clear of the pieces' edges."""

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    tau: np.ndarray
    ddq_spread: np.ndarray
    logged: list[int]
    inner: np.ndarray | None = None  # (T,) False within EDGE_S of a log piece's ends
    pieces: int = 1  # parts of the log between time gaps and resets


def _lowpass(x: np.ndarray, dt: float) -> np.ndarray:
    from scipy.signal import butter, sosfiltfilt

    nyq = 0.5 / dt
    if FILTER_HZ >= 0.9 * nyq or x.shape[0] < 30:
        return x.copy()
    sos = butter(4, FILTER_HZ / nyq, output="sos")
    return sosfiltfilt(sos, x, axis=0)


def log_pieces(t: np.ndarray, log: Log) -> list[tuple[int, int]]:
    """[start, stop) of the parts of the log between time gaps (:func:`.segments.gap_pieces`)
    and resets: a position jump of a logged joint that its velocity does not explain
    (|Δq − q̇ Δt| > ``RESET_RAD``, after the 2π unwrapping of reading)."""
    from bcfe_tools.identify.segments import gap_pieces

    cuts = set()
    for a, b in gap_pieces(t):
        cuts.update((a, b))
    dts = np.diff(t)
    for j in log.joints.values():
        pred = 0.5 * (j.dq[1:] + j.dq[:-1]) * dts
        cuts.update((np.flatnonzero(np.abs(np.diff(j.q) - pred) > RESET_RAD) + 1).tolist())
    edges = sorted(cuts | {0, t.shape[0]})
    return [(a, b) for a, b in zip(edges[:-1], edges[1:]) if b > a]


def prepare(log: Log, robot, pose: np.ndarray | None = None, fit=None) -> Prepared:
    """Stage 1 of the module docstring: every logged joint's state; ``fit``: the joints
    whose torque rows are fitted (``Prepared.logged``; default every logged joint).

    The log is cut at time gaps and resets (:func:`log_pieces`); each piece is resampled
    and filtered on its own, and samples within ``EDGE_S`` of a piece's ends (where the
    filters' start-up transients are) are marked in ``Prepared.inner`` = False."""
    n = robot.n
    pose = np.zeros(n) if pose is None else np.asarray(pose, float)
    t_all = np.asarray(log.t, float)
    dt = float(np.median(np.diff(t_all)))
    logged = [robot.joint_index(nm) for nm in (log.joint_names if fit is None else fit)]
    step = max(int(round(1.0 / (RATE_HZ * dt))), 1)
    parts = []
    for a, b in log_pieces(t_all, log):
        if b - a < 3:
            continue
        t = t_all[a:b]
        steps = np.diff(t)
        grid = t if steps.max() - steps.min() <= 1e-3 * dt else np.arange(t[0], t[-1], dt)
        T = grid.shape[0]
        q = np.tile(pose, (T, 1))
        dq, ddq, tau, spread = (np.zeros((T, n)) for _ in range(4))
        for nm, j in log.joints.items():
            k = robot.joint_index(nm)
            q[:, k] = np.interp(grid, t, j.q[a:b])
            v = _lowpass(np.interp(grid, t, j.dq[a:b]), dt)
            dq[:, k] = v
            tau[:, k] = np.interp(grid, t, j.tau[a:b])  # not filtered: a filter smears friction's step at reversals
            a1 = filtered_ddq(grid, v)
            ddq[:, k] = np.interp(grid, t, j.ddq[a:b]) if j.ddq is not None else a1
            # a second estimate over twice the window: their disagreement is the q̈ uncertainty
            a2 = np.gradient(_lowpass(v, dt * 2), grid) if j.ddq is None else a1
            spread[:, k] = np.abs(a1 - a2)
        inner = (grid - grid[0] >= EDGE_S) & (grid[-1] - grid >= EDGE_S)
        sl = slice(0, T, step)
        parts.append((grid[sl], q[sl], dq[sl], ddq[sl], tau[sl], spread[sl], inner[sl]))
    cat = [np.concatenate([p[i] for p in parts]) for i in range(7)]
    return Prepared(*cat[:6], logged, inner=cat[6], pieces=len(parts))


def _friction_columns(dq: np.ndarray, logged: list[int], offsets: list[bool] | None = None) -> np.ndarray:
    """Linear-stage friction columns per logged joint: sign(q̇), q̇, 1 (in that joint's rows;
    the offset column 1 stays zero where ``offsets`` is False: one-direction data)."""
    T = dq.shape[0]
    m = len(logged)
    F = np.zeros((T, m, 3 * m))
    for i, k in enumerate(logged):
        F[:, i, 3 * i] = np.sign(dq[:, k])
        F[:, i, 3 * i + 1] = dq[:, k]
        F[:, i, 3 * i + 2] = 1.0 if offsets is None or offsets[i] else 0.0
    return F.reshape(T * m, 3 * m)


def one_way(v: np.ndarray) -> int:
    """0 when both directions hold at least ``DIRECTION_SHARE`` of the used velocities ``v``
    [rad/s], else the sign (+1/−1) of the direction that dominates."""
    pos = float(np.mean(v > 0)) if v.size else 0.0
    if min(pos, 1.0 - pos) >= DIRECTION_SHARE:
        return 0
    return 1 if pos > 0.5 else -1


def travel_since_reversal(q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """|q − q at the last reversal| [rad] per sample (axis 0) of ``q``, ``dq`` [rad, rad/s;
    (T,) or (T, m)]: a reversal is a sign change of q̇; the log's first sample counts as one."""
    idx = np.arange(q.shape[0]).reshape((-1,) + (1,) * (q.ndim - 1))
    flip = np.ones(q.shape, bool)
    flip[1:] = np.sign(dq[1:]) != np.sign(dq[:-1])
    last = np.maximum.accumulate(np.where(flip, idx, 0), axis=0)
    return np.abs(q - np.take_along_axis(q, last, axis=0))


def used_mask(q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """True where a sample can carry weight [rad, rad/s; (T,) or (T, m)]: at least
    ``REVERSAL_SPEED`` fast and ``REVERSAL_TRAVEL`` past the last reversal (stage 2)."""
    return (np.abs(dq) >= REVERSAL_SPEED) & (travel_since_reversal(q, dq) >= REVERSAL_TRAVEL)


def _wls(A: np.ndarray, y: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Weighted least squares min Σ w (A x − y)² through the normal equations (columns scaled
    to unit weighted norm first; the problem's condition number is reported separately)."""
    sw = np.sqrt(w)
    As = A * sw[:, None]
    sc = np.linalg.norm(As, axis=0)
    sc = np.where(sc > 0, sc, 1.0)
    As = As / sc
    G = As.T @ As
    x = np.linalg.lstsq(G, As.T @ (y * sw), rcond=1e-13)[0]
    return x / sc


def _static_columns(v: np.ndarray, p: dict) -> np.ndarray:
    """∂τ_f/∂(Fc, Fv1, Fv2, b) of the static model with offset at velocities v (T, 4)."""
    sg, av = np.sign(v), np.abs(v)
    e = np.exp(-av / p["Fv2"])
    return np.column_stack([sg, sg * (1 - e), -sg * p["Fv1"] * e * av / p["Fv2"] ** 2, np.ones_like(v)])


def _static_torque(v: np.ndarray, p: dict, b: float) -> np.ndarray:
    """The static model plus the offset b [N m] at velocities v [rad/s]."""
    return MODELS["static"].steady_state(v, p) + b


def _load_start(v: np.ndarray, r: np.ndarray, lc: np.ndarray, w: np.ndarray) -> float:
    """k ≥ 0 of the weighted linear least squares r ≈ Fc sign(v) + Fv1 sign(v)(1 − e^{−|v|/Fv2}) + b + k lc
    over a log grid of Fv2 (the best kept): the start of the load coefficient."""
    sw = np.sqrt(w)
    sg, av = np.sign(v), np.abs(v)
    best = (np.inf, 0.0)
    for fv2 in np.geomspace(0.2 * av.min(), 20 * av.max(), 60):
        A = np.column_stack([sg, sg * -np.expm1(-av / fv2), np.ones_like(v), lc]) * sw[:, None]
        x, *_ = np.linalg.lstsq(A, r * sw, rcond=None)
        rr = float(np.sum((A @ x - r * sw) ** 2))
        if rr < best[0]:
            best = (rr, float(x[3]))
    return max(best[1], 0.0)


def identify_trajectory(log: Log, robot, pose: np.ndarray | None = None, model=None, asymmetric: bool = False,
                        consistent: bool = True, load_coulomb: bool = False, joints=None, warm_start: bool = True):
    """Identify friction of the logged joints and the base inertial parameters from ``log``.

    Args:
        log: any motion of the logged joints (no plateaus needed); every logged joint's
            state goes into the rigid-body model.
        robot: the :class:`~bcfe_tools.robot.Robot`; its pinocchio model is the prior.
        pose: [rad] of model joints the log does not hold.
        joints: the joints whose torque rows and friction are fitted (default: every
            logged joint).
        warm_start: start the consistency solve (stage 5) from the unconstrained least-squares
            solution where it costs less than the prior (False: from the prior).
        model: a pinocchio model to use as the prior instead of the robot's (e.g. a model
            with wrong inertias, to measure what the identification corrects).
        asymmetric: also fit the per-direction static model to each joint's friction
            samples (:func:`.asymmetric.fit_asymmetric_samples`).
        consistent: enforce physical consistency (stage 5 of the module docstring); False:
            the unconstrained base parameters, only checked.
        load_coulomb: fit a load-dependent Coulomb term (stage 8); the static models are
            then the friction at zero load, k in the report and in ``static.extra``.

    Returns (joints: name → JointIdentification, report: :class:`InertialReport`).
    """
    from bcfe_tools.identify.results import JointIdentification

    model = robot.pinocchio_model() if model is None else model
    n = robot.n
    names = list(log.joint_names) if joints is None else list(joints)
    P = prepare(log, robot, pose, names)
    m = len(names)
    T = P.t.shape[0]
    Y = reg.regressor_rows(model, P.q, P.dq, P.ddq, P.logged)  # (T m, 11 n)
    y = P.tau[:, P.logged].reshape(T * m)
    v_rows = P.dq[:, P.logged].reshape(T * m)
    base = reg.base_parameters(Y)
    YB = Y[:, base.base]
    phi0 = reg.standard_parameters(model)
    beta0 = base.reduce(phi0)
    # weights: none at reversals; q̈ uncertainty × the joint's inertia against the residual scale
    data = model.createData()
    import pinocchio as pin

    Mjj = np.array([pin.crba(model, data, P.q[k]).diagonal()[P.logged] for k in range(T)]).reshape(T * m)
    moving = used_mask(P.q[:, P.logged], P.dq[:, P.logged])
    trimmed = int(np.sum(~P.inner))
    moving = (moving & P.inner[:, None]).reshape(T * m)
    direction = {}  # joint → 0 (both ways) or the sign of its only direction
    for i, nm in enumerate(names):
        direction[nm] = one_way(v_rows[i::m][moving[i::m]])
        if direction[nm]:  # the few samples of the other direction carry no weight: no offset column
            moving[i::m] &= np.sign(v_rows[i::m]) == direction[nm]
    for i, nm in enumerate(names):
        if int(moving[i::m].sum()) < MIN_SAMPLES:
            raise FitError(f"joint '{nm}', trajectory mode: only {int(moving[i::m].sum())} samples faster than "
                           f"{REVERSAL_SPEED:g} rad/s and {1e3 * REVERSAL_TRAVEL:g} mrad past a reversal at "
                           f"{RATE_HZ:g} Hz (at least {MIN_SAMPLES}); move the joint more")
    spread = P.ddq_spread[:, P.logged].reshape(T * m)
    # stage 8: sign(q̇)|τ_L| per joint, τ_L the prior model's link-side torque (no armatures)
    load_cols: dict[str, np.ndarray] = {}
    if load_coulomb:
        tau_link = Y[:, : 10 * n] @ phi0[: 10 * n]
        for i, nm in enumerate(names):
            a = np.abs(tau_link[i::m])[moving[i::m]]
            if float(np.percentile(a, 95) - np.percentile(a, 5)) >= LOAD_SPAN:
                load_cols[nm] = np.sign(v_rows[i::m]) * np.abs(tau_link[i::m])
    F = _friction_columns(P.dq, P.logged, [not direction[nm] for nm in names])
    if load_cols:
        extra_cols = np.zeros((T * m, len(load_cols)))
        for c, nm in enumerate(load_cols):
            i = names.index(nm)
            extra_cols[i::m, c] = load_cols[nm]
        F = np.hstack([F, extra_cols])
    sigma = np.full(m, 1.0)
    w = moving.astype(float)
    A = np.hstack([YB, F])
    x = np.zeros(A.shape[1])
    for _ in range(2):  # linear stage, twice: the second with σ_τ from the first's residual
        x = _wls(A, y, w)
        r = y - A @ x
        for i in range(m):
            ri = r[i::m][moving[i::m]]
            sigma[i] = 1.4826 * np.median(np.abs(ri - np.median(ri))) + 1e-9
        w = moving / (1.0 + (Mjj * spread / np.tile(sigma, T)) ** 2)
    scale = np.linalg.norm(A * np.sqrt(w)[:, None], axis=0)
    cond = float(np.linalg.cond(A * np.sqrt(w)[:, None] / np.where(scale > 0, scale, 1.0)))
    beta = x[: YB.shape[1]]
    fits: dict[str, FitResult] = {}
    loadk: dict[str, float] = {}

    def load_part(i: int, nm: str) -> np.ndarray:
        """k sign(q̇)|τ_L| of joint i over the log (zero without the term)."""
        return loadk[nm] * load_cols[nm] if nm in load_cols else np.zeros(T)

    def friction_fits(beta):
        resid = y - YB @ beta  # friction + offset samples of every joint
        fr = np.zeros(T * m)
        for i, nm in enumerate(names):
            sel = moving[i::m]
            vi, ri, wi = v_rows[i::m][sel], resid[i::m][sel], w[i::m][sel]
            if nm in load_cols:
                lc = load_cols[nm][sel]
                k = _load_start(vi, ri, lc, wi)
                for _ in range(LOAD_ALTERNATIONS):
                    fit = fit_static(vi, ri - k * lc, nm, offset=not direction[nm], weights=wi)
                    rest = ri - _static_torque(vi, fit.params, fit.extra.get("offset", 0.0))
                    k = max(float(np.sum(wi * lc * rest) / max(np.sum(wi * lc * lc), 1e-300)), 0.0)
                loadk[nm] = k
                ri = ri - k * lc
            fit = fit_static(vi, ri, nm, offset=not direction[nm], weights=wi)
            fits[nm] = fit
            fr[i::m] = _static_torque(v_rows[i::m], fit.params, fit.extra.get("offset", 0.0)) + load_part(i, nm)
        return fr

    for _ in range(ITERATIONS):
        fr = friction_fits(beta)
        beta = _wls(YB, y - fr, w)
    G = base.full_map(phi0.size)
    pscale = reg.parameter_scale(phi0, n)
    phi_free = reg.consistent_completion(phi0, G, beta, pscale)
    free_problems = reg.physical_consistency(phi_free, n)
    cons = None
    if consistent:  # stage 5: the nearest physically consistent parameters, friction refitted with them
        wrms = lambda b, f: {nm: float(np.sqrt(np.sum(w[i::m] * (y - YB @ b - f)[i::m] ** 2)  # noqa: E731
                                               / max(np.sum(w[i::m]), 1e-300))) for i, nm in enumerate(names)}
        rms_free = wrms(beta, friction_fits(beta))
        H = (YB * w[:, None]).T @ YB
        cons = reg.consistent_parameters(phi0, G, beta, H, float(np.sum(w)), n, pscale,
                                         start=phi_free if warm_start else None)
        beta = cons.beta
        fr = friction_fits(beta)
    # standard errors of everything from the joint Jacobian
    cols = [YB]
    first = {}  # joint → its first column in J
    at = YB.shape[1]
    for i, nm in enumerate(names):
        D = np.zeros((T * m, 5 if nm in load_cols else 4))
        D[i::m, :4] = _static_columns(v_rows[i::m], fits[nm].params)
        if direction[nm]:
            D[i::m, 3] = 0.0  # no offset: one direction (its column is Fc's)
        if nm in load_cols:
            D[i::m, 4] = load_cols[nm]
        cols.append(D)
        first[nm] = at
        at += D.shape[1]
    J = np.hstack(cols) * np.sqrt(w)[:, None]
    fr = np.zeros(T * m)
    for i, nm in enumerate(names):
        fr[i::m] = _static_torque(v_rows[i::m], fits[nm].params, fits[nm].extra.get("offset", 0.0)) + load_part(i, nm)
    res = (y - YB @ beta - fr) * np.sqrt(w)
    se = propagated_stderr(covariance(J, res, dof=int(np.sum(w > 0)) - J.shape[1]))
    nb = YB.shape[1]
    corr = YB @ (beta - beta0)
    prior_res = y - YB @ beta0 - fr
    fit_rms, corr_rms, prior_rms = {}, {}, {}
    joints = {}
    for i, nm in enumerate(names):
        sel = moving[i::m]
        wi = w[i::m]
        ri = res[i::m]
        fit_rms[nm] = float(np.sqrt(np.sum(ri ** 2) / max(np.sum(wi), 1e-300)))
        corr_rms[nm] = float(np.sqrt(np.mean(corr[i::m][sel] ** 2)))
        prior_rms[nm] = float(np.sqrt(np.mean(prior_res[i::m][sel] ** 2)))
        s4 = se[first[nm]: first[nm] + 4]
        f0 = fits[nm]
        extra = dict(f0.extra, Fv2_at_bound=f0.extra.get("Fv2_at_bound", 0.0))
        if not direction[nm]:
            extra["offset_stderr"] = float(s4[3])
        if nm in load_cols:
            extra.update(load_coeff=loadk[nm], load_coeff_stderr=float(se[first[nm] + 4]))
        static = FitResult("static", f0.params, {"Fc": float(s4[0]), "Fv1": float(s4[1]), "Fv2": float(s4[2])},
                           fit_rms[nm], int(sel.sum()), f0.status, f0.iterations, extra=extra)
        joints[nm] = _joint_result(JointIdentification, nm, P, i, m, y, YB, beta, static, w, robot,
                                   load_part(i, nm) if nm in load_cols else None)
        if asymmetric:
            from bcfe_tools.identify.asymmetric import fit_asymmetric_samples

            f_i = (y - YB @ beta)[i::m] - load_part(i, nm)
            joints[nm] = fit_asymmetric_samples(joints[nm], v_rows[i::m][sel], f_i[sel], w[i::m][sel])
    phi = cons.phi if cons is not None else phi_free
    report = InertialReport(n_standard=int(phi0.size), n_base=int(nb), condition=cond, correction_rms=corr_rms,
                            prior_rms=prior_rms, fit_rms=fit_rms,
                            relative_correction=float(np.linalg.norm(beta - beta0) / max(np.linalg.norm(beta0), 1e-300)),
                            problems=reg.physical_consistency(phi, n), enforced=cons is not None,
                            unconstrained_problems=free_problems,
                            fit_rms_unconstrained=rms_free if cons is not None else dict(fit_rms),
                            consistency_status="" if cons is None else cons.status, load_coulomb=load_coulomb,
                            load_coeff={nm: loadk[nm] for nm in load_cols},
                            load_coeff_stderr={nm: float(se[first[nm] + 4]) for nm in load_cols},
                            used_samples={nm: int(moving[i::m].sum()) for i, nm in enumerate(names)}, samples=int(T),
                            pieces=P.pieces, edge_samples=trimmed)
    return joints, report


def _binned_points(v: np.ndarray, f: np.ndarray, w: np.ndarray) -> list[PlateauPoint]:
    """Weighted mean friction in log-spaced |q̇| bins per direction (≥ 10 samples each)."""
    pts = []
    top = float(np.max(np.abs(v)))
    edges = np.geomspace(REVERSAL_SPEED, top * 1.0001, N_BINS + 1)
    for sg in (1, -1):
        for lo, hi in zip(edges[:-1], edges[1:]):
            sel = (np.sign(v) == sg) & (np.abs(v) >= lo) & (np.abs(v) < hi) & (w > 0)
            if sel.sum() < 10:
                continue
            ww = w[sel]
            mean = float(np.sum(ww * f[sel]) / np.sum(ww))
            sd = float(np.sqrt(np.sum(ww * (f[sel] - mean) ** 2) / np.sum(ww)))
            pts.append(PlateauPoint(float(np.sum(ww * v[sel]) / np.sum(ww)), mean, sd / np.sqrt(sel.sum()),
                                    int(sel.sum())))
    return sorted(pts, key=lambda p: p.velocity)


def _joint_result(JointIdentification, nm, P: Prepared, i, m, y, YB, beta, static: FitResult, w, robot,
                  load: np.ndarray | None = None):
    k = P.logged[i]
    v = P.dq[:, k]
    f = y[i::m] - (YB @ beta)[i::m]  # friction + offset samples with the identified inertia
    if load is not None:
        f = f - load  # the load-dependent Coulomb part (stage 8): samples at zero load
    wi = w[i::m]
    b = float(static.extra.get("offset", 0.0))
    samples = FrictionSamples(t=P.t, q=P.q[:, k], dq=v, friction=f, temp=None)
    segs = [Plateau(int(a), int(a), int(c), float(np.mean(v[a:c]))) for a, c in _runs(wi > 0) if c - a >= 2]
    points = _binned_points(v, f, wi)
    pv = np.array([p.velocity for p in points])
    pf = np.array([p.friction for p in points])
    warnings = ["trajectory mode: friction from τ − Y(q, q̇, q̈) β along the motion, inertial parameters "
                f"identified with it; samples slower than {REVERSAL_SPEED:g} rad/s or within "
                f"{1e3 * REVERSAL_TRAVEL:g} mrad of a reversal (presliding transient) are not used, so the "
                "Stribeck hump is seen only where the motion slows down without reversing"]
    one_direction = not (np.any(pv > 0) and np.any(pv < 0))
    if one_direction:
        warnings.append("motion in one direction only (the other direction's few samples carry no weight): the "
                        "symmetric model is assumed and no torque offset is fitted: Fc is Fc plus the offset "
                        "(flagged)")
    if "load_coeff" in static.extra:
        warnings.append(f"load-dependent Coulomb k = {static.extra['load_coeff']:.3g} ± "
                        f"{static.extra['load_coeff_stderr']:.2g} per N m of link-side load fitted: the static "
                        "model is the friction at zero load (a feed-forward from it adds no load term)")
    # LuGre's steady state on the weighted samples themselves (bins would hide how few are slow)
    used = wi > 0
    vu, fu, wu = v[used], f[used] - b, wi[used]
    steady = fit_lugre_steady(vu, fu, nm, weights=wu)
    ok, why = stribeck_resolved(steady, vu, MIN_HUMP_SAMPLES, "used samples", HUMP_SAMPLE_SPEEDS)
    if not ok:
        steady = fit_lugre_steady(vu, fu, nm, no_hump=True, weights=wu)
    lugre = assess_lugre(steady, None, pv, pf - b, "" if ok else why, "the slowest used sample's speed")
    params = {"static": assess_static(static, pv, pf), "lugre": lugre}
    if one_direction:
        params = one_direction_flags(params, "positive" if pv[0] > 0 else "negative")
    return JointIdentification(nm, samples, segs, points, static, steady, None, [], scan=None, offset=b,
                               parameters=params, warnings=tuple(warnings), method="trajectory")
