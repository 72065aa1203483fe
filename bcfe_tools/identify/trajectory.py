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

from dataclasses import dataclass, field, replace

import numpy as np

from bcfe_tools.errors import FitError
from bcfe_tools.identify import regressor as reg
from bcfe_tools.friction import MODELS
from bcfe_tools.friction import static as static_law
from bcfe_tools.identify.fit_steady import fit_lugre_steady, fit_other_models, fit_static
from bcfe_tools.identify.identifiability import (assess_lugre, assess_model, assess_static, one_direction_flags,
                                                 stribeck_resolved)
from bcfe_tools.identify.log import Log
from bcfe_tools.identify.results import JointIdentification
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
class TrajectorySignals:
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


def prepare(log: Log, robot, pose: np.ndarray | None = None, fit=None) -> TrajectorySignals:
    """Stage 1 of the module docstring: every logged joint's state; ``fit``: the joints
    whose torque rows are fitted (``TrajectorySignals.logged``; default every logged joint).

    The log is cut at time gaps and resets (:func:`log_pieces`); each piece is resampled
    and filtered on its own, and samples within ``EDGE_S`` of a piece's ends (where the
    filters' start-up transients are) are marked in ``TrajectorySignals.inner`` = False."""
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
    return TrajectorySignals(*cat[:6], logged, inner=cat[6], pieces=len(parts))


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
    return np.column_stack([static_law.jacobian(v, p), np.ones_like(v)])


def _offset(fit: FitResult) -> float:
    """The torque offset b [N m] fitted with ``fit`` (0 when none was)."""
    return 0.0 if fit.offset is None else float(fit.offset)


def _static_torque(v: np.ndarray, p: dict, b: float) -> np.ndarray:
    """The static model plus the offset b [N m] at velocities v [rad/s]."""
    return MODELS["static"].steady_state(v, p) + b


def _load_start(v: np.ndarray, r: np.ndarray, lc: np.ndarray, w: np.ndarray) -> float:
    """k ≥ 0 of the weighted linear least squares r ≈ Fc sign(v) + Fv1 sign(v)(1 − e^{−|v|/Fv2}) + b + k lc
    over a log grid of Fv2 (the best kept): the start of the load coefficient."""
    sw = np.sqrt(w)
    av = np.abs(v)
    best = (np.inf, 0.0)
    for fv2 in np.geomspace(0.2 * av.min(), 20 * av.max(), 60):
        A = np.column_stack([static_law.linear_basis(v, fv2), np.ones_like(v), lc]) * sw[:, None]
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
            then the friction at zero load, k in the report and in ``static.load_coeff``.

    Returns (joints: name → JointIdentification, report: :class:`InertialReport`).
    """
    model = robot.pinocchio_model() if model is None else model
    rows = _stack_rows(log, robot, pose, model, list(log.joint_names) if joints is None else list(joints))
    load_cols = _load_columns(rows, robot.n) if load_coulomb else {}
    beta, w, cond = _linear_stage(rows, load_cols)
    for _ in range(ITERATIONS):  # stage 4: the static fits on τ − Y_B β, then β with that friction removed
        ff = _fit_friction(rows, w, beta, load_cols)
        beta = _wls(rows.YB, rows.y - ff.torque, w)
    n = robot.n
    G = rows.base.full_map(rows.phi0.size)
    pscale = reg.parameter_scale(rows.phi0, n)
    phi_free = reg.consistent_completion(rows.phi0, G, beta, pscale)
    cons, rms_free = None, None
    if consistent:  # stage 5: the nearest physically consistent parameters, friction refitted with them
        ff = _fit_friction(rows, w, beta, load_cols)
        rms_free = _weighted_rms(rows, w, beta, ff.torque)
        H = (rows.YB * w[:, None]).T @ rows.YB
        cons = reg.consistent_parameters(rows.phi0, G, beta, H, float(np.sum(w)), n, pscale,
                                         start=phi_free if warm_start else None)
        beta = cons.beta
        ff = _fit_friction(rows, w, beta, load_cols)
    se, first, res = _standard_errors(rows, w, beta, ff, load_cols)
    results, fit_rms = {}, {}
    for i, nm in enumerate(rows.names):
        static = _static_result(rows, i, ff, se, first[nm], res, w, load_cols)
        fit_rms[nm] = static.rms
        load = _load_torque(rows, ff, load_cols, nm) if nm in load_cols else None
        results[nm] = _joint_result(rows, i, beta, static, w, load)
        if asymmetric:
            from bcfe_tools.identify.asymmetric import fit_asymmetric_samples

            sel = rows.moving[i::rows.m]
            f_i = (rows.y - rows.YB @ beta)[i::rows.m] - _load_torque(rows, ff, load_cols, nm)
            results[nm] = fit_asymmetric_samples(results[nm], rows.v_rows[i::rows.m][sel], f_i[sel],
                                                 w[i::rows.m][sel])
    report = _inertial_report(rows, n, beta, ff, cons, phi_free, cond, fit_rms, rms_free, se, first, load_cols,
                              load_coulomb)
    return results, report


@dataclass(frozen=True)
class _Rows:
    """The stacked torque rows of the fitted joints (stages 1–2): row k m + i is joint i's at
    sample k. ``Y`` (T m, 11 n) the regressor, ``YB`` its base columns (``base``), ``y`` the
    measured torques [N m], ``v_rows`` the filtered velocities [rad/s], ``Mjj`` the prior
    model's inertias [kg m²], ``moving`` the rows that may carry weight, ``spread`` the q̈
    uncertainty [rad/s²]; ``direction``: joint → 0 (both ways) or the sign of its only direction;
    ``trimmed``: samples within EDGE_S of a log piece's ends."""

    names: list[str]
    P: TrajectorySignals
    T: int
    m: int
    Y: np.ndarray
    y: np.ndarray
    v_rows: np.ndarray
    base: object
    YB: np.ndarray
    phi0: np.ndarray
    beta0: np.ndarray
    Mjj: np.ndarray
    moving: np.ndarray
    direction: dict[str, int]
    spread: np.ndarray
    trimmed: int


def _stack_rows(log: Log, robot, pose, model, names: list[str]) -> _Rows:
    """Stages 1–2 up to the weights: the filtered signals, the regressor and its base columns,
    the used rows (reversals, edges, a one-way joint's other direction left out). FitError
    for a joint with fewer than ``MIN_SAMPLES`` used samples."""
    import pinocchio as pin

    P = prepare(log, robot, pose, names)
    m = len(names)
    T = P.t.shape[0]
    Y = reg.regressor_rows(model, P.q, P.dq, P.ddq, P.logged)  # (T m, 11 n)
    v_rows = P.dq[:, P.logged].reshape(T * m)
    base = reg.base_parameters(Y)
    phi0 = reg.standard_parameters(model)
    data = model.createData()
    Mjj = np.array([pin.crba(model, data, P.q[k]).diagonal()[P.logged] for k in range(T)]).reshape(T * m)
    moving = used_mask(P.q[:, P.logged], P.dq[:, P.logged])
    moving = (moving & P.inner[:, None]).reshape(T * m)
    direction = {}
    for i, nm in enumerate(names):
        direction[nm] = one_way(v_rows[i::m][moving[i::m]])
        if direction[nm]:  # the few samples of the other direction carry no weight: no offset column
            moving[i::m] &= np.sign(v_rows[i::m]) == direction[nm]
    for i, nm in enumerate(names):
        if int(moving[i::m].sum()) < MIN_SAMPLES:
            raise FitError(f"joint '{nm}', trajectory mode: only {int(moving[i::m].sum())} samples faster than "
                           f"{REVERSAL_SPEED:g} rad/s and {1e3 * REVERSAL_TRAVEL:g} mrad past a reversal at "
                           f"{RATE_HZ:g} Hz (at least {MIN_SAMPLES}); move the joint more")
    return _Rows(names, P, T, m, Y, P.tau[:, P.logged].reshape(T * m), v_rows, base, Y[:, base.base], phi0,
                 base.reduce(phi0), Mjj, moving, direction, P.ddq_spread[:, P.logged].reshape(T * m),
                 int(np.sum(~P.inner)))


def _load_columns(rows: _Rows, n: int) -> dict[str, np.ndarray]:
    """Stage 8: joint → sign(q̇)|τ_L| over its rows (T,), τ_L the prior model's link-side
    torque (no armatures), for the joints whose |τ_L| spans at least ``LOAD_SPAN``."""
    m = rows.m
    tau_link = rows.Y[:, : 10 * n] @ rows.phi0[: 10 * n]
    out = {}
    for i, nm in enumerate(rows.names):
        a = np.abs(tau_link[i::m])[rows.moving[i::m]]
        if float(np.percentile(a, 95) - np.percentile(a, 5)) >= LOAD_SPAN:
            out[nm] = np.sign(rows.v_rows[i::m]) * np.abs(tau_link[i::m])
    return out


def _linear_stage(rows: _Rows, load_cols: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray, float]:
    """Stages 2–3: the weighted linear least squares on [Y_B, friction columns], twice (the
    second with σ_τ from the first's residual); returns (β, the weights (T m,), the condition
    number of the column-scaled weighted problem)."""
    T, m, names = rows.T, rows.m, rows.names
    F = _friction_columns(rows.P.dq, rows.P.logged, [not rows.direction[nm] for nm in names])
    if load_cols:
        extra_cols = np.zeros((T * m, len(load_cols)))
        for c, nm in enumerate(load_cols):
            extra_cols[names.index(nm)::m, c] = load_cols[nm]
        F = np.hstack([F, extra_cols])
    sigma = np.full(m, 1.0)
    moving = rows.moving
    w = moving.astype(float)
    A = np.hstack([rows.YB, F])
    x = np.zeros(A.shape[1])
    for _ in range(2):
        x = _wls(A, rows.y, w)
        r = rows.y - A @ x
        for i in range(m):
            ri = r[i::m][moving[i::m]]
            sigma[i] = 1.4826 * np.median(np.abs(ri - np.median(ri))) + 1e-9
        w = moving / (1.0 + (rows.Mjj * rows.spread / np.tile(sigma, T)) ** 2)
    scale = np.linalg.norm(A * np.sqrt(w)[:, None], axis=0)
    cond = float(np.linalg.cond(A * np.sqrt(w)[:, None] / np.where(scale > 0, scale, 1.0)))
    return x[: rows.YB.shape[1]], w, cond


@dataclass(frozen=True)
class _FrictionFit:
    """Stage 4's friction for one β: joint → static fit, joint → load coefficient k (stage 8),
    and the friction torque of every row (T m,) [N m], offsets and load terms included."""

    fits: dict[str, FitResult]
    load_coeff: dict[str, float]
    torque: np.ndarray


def _fit_friction(rows: _Rows, w: np.ndarray, beta: np.ndarray, load_cols: dict[str, np.ndarray]) -> _FrictionFit:
    """The static model (with the offset where both directions are used, and the load term
    alternated with it, stage 8) of every joint fitted to its samples of τ − Y_B β."""
    T, m = rows.T, rows.m
    resid = rows.y - rows.YB @ beta  # friction + offset samples of every joint
    fits, loadk = {}, {}
    torque = np.zeros(T * m)
    for i, nm in enumerate(rows.names):
        sel = rows.moving[i::m]
        vi, ri, wi = rows.v_rows[i::m][sel], resid[i::m][sel], w[i::m][sel]
        both = not rows.direction[nm]
        if nm in load_cols:
            lc = load_cols[nm][sel]
            k = _load_start(vi, ri, lc, wi)
            for _ in range(LOAD_ALTERNATIONS):
                fit = fit_static(vi, ri - k * lc, nm, offset=both, weights=wi)
                rest = ri - _static_torque(vi, fit.params, _offset(fit))
                k = max(float(np.sum(wi * lc * rest) / max(np.sum(wi * lc * lc), 1e-300)), 0.0)
            loadk[nm] = k
            ri = ri - k * lc
        fits[nm] = fit_static(vi, ri, nm, offset=both, weights=wi)
    ff = _FrictionFit(fits, loadk, torque)
    for i, nm in enumerate(rows.names):
        torque[i::m] = (_static_torque(rows.v_rows[i::m], fits[nm].params, _offset(fits[nm]))
                        + _load_torque(rows, ff, load_cols, nm))
    return ff


def _load_torque(rows: _Rows, ff: _FrictionFit, load_cols: dict[str, np.ndarray], nm: str) -> np.ndarray:
    """k sign(q̇)|τ_L| [N m] of joint ``nm`` over the log (T,) (zero without the term)."""
    return ff.load_coeff[nm] * load_cols[nm] if nm in load_cols else np.zeros(rows.T)


def _weighted_rms(rows: _Rows, w: np.ndarray, beta: np.ndarray, friction: np.ndarray) -> dict[str, float]:
    """joint → the weighted RMS [N m] of τ − Y_B β − τ_f over its rows."""
    m = rows.m
    r = rows.y - rows.YB @ beta - friction
    return {nm: float(np.sqrt(np.sum(w[i::m] * r[i::m] ** 2) / max(np.sum(w[i::m]), 1e-300)))
            for i, nm in enumerate(rows.names)}


def _standard_errors(rows: _Rows, w: np.ndarray, beta: np.ndarray, ff: _FrictionFit,
                     load_cols: dict[str, np.ndarray]) -> tuple[np.ndarray, dict[str, int], np.ndarray]:
    """Stage 6: standard errors of β and every joint's (Fc, Fv1, Fv2, b[, k]) from the joint
    Jacobian [Y_B, ∂τ_f/∂θ]; returns (standard errors, joint → its first column, the
    weighted residual (T m,))."""
    T, m = rows.T, rows.m
    cols = [rows.YB]
    first = {}
    at = rows.YB.shape[1]
    for i, nm in enumerate(rows.names):
        D = np.zeros((T * m, 5 if nm in load_cols else 4))
        D[i::m, :4] = _static_columns(rows.v_rows[i::m], ff.fits[nm].params)
        if rows.direction[nm]:
            D[i::m, 3] = 0.0  # no offset: one direction (its column is Fc's)
        if nm in load_cols:
            D[i::m, 4] = load_cols[nm]
        cols.append(D)
        first[nm] = at
        at += D.shape[1]
    J = np.hstack(cols) * np.sqrt(w)[:, None]
    res = (rows.y - rows.YB @ beta - ff.torque) * np.sqrt(w)
    return propagated_stderr(covariance(J, res, dof=int(np.sum(w > 0)) - J.shape[1])), first, res


def _static_result(rows: _Rows, i: int, ff: _FrictionFit, se: np.ndarray, first: int, res: np.ndarray,
                   w: np.ndarray, load_cols: dict[str, np.ndarray]) -> FitResult:
    """Joint i's static fit with the joint Jacobian's standard errors (stage 6), its weighted
    RMS residual, used samples, and its load coefficient where fitted."""
    m, nm = rows.m, rows.names[i]
    static_se = se[first: first + 4]
    f0 = ff.fits[nm]
    return replace(f0, stderr={"Fc": float(static_se[0]), "Fv1": float(static_se[1]), "Fv2": float(static_se[2])},
                   rms=float(np.sqrt(np.sum(res[i::m] ** 2) / max(np.sum(w[i::m]), 1e-300))),
                   n=int(rows.moving[i::m].sum()),
                   offset_stderr=f0.offset_stderr if rows.direction[nm] else float(static_se[3]),
                   **({"load_coeff": ff.load_coeff[nm], "load_coeff_stderr": float(se[first + 4])}
                      if nm in load_cols else {}))


def _inertial_report(rows: _Rows, n: int, beta: np.ndarray, ff: _FrictionFit, cons, phi_free: np.ndarray,
                     cond: float, fit_rms: dict[str, float], rms_free: dict[str, float] | None, se: np.ndarray,
                     first: dict[str, int], load_cols: dict[str, np.ndarray], load_coulomb: bool) -> InertialReport:
    """The :class:`InertialReport` of the final β (``cons``: the consistent solve, or None)."""
    m = rows.m
    corr = rows.YB @ (beta - rows.beta0)
    prior_res = rows.y - rows.YB @ rows.beta0 - ff.torque
    corr_rms, prior_rms = {}, {}
    for i, nm in enumerate(rows.names):
        sel = rows.moving[i::m]
        corr_rms[nm] = float(np.sqrt(np.mean(corr[i::m][sel] ** 2)))
        prior_rms[nm] = float(np.sqrt(np.mean(prior_res[i::m][sel] ** 2)))
    phi = cons.phi if cons is not None else phi_free
    beta0 = rows.beta0
    return InertialReport(n_standard=int(rows.phi0.size), n_base=int(rows.YB.shape[1]), condition=cond,
                          correction_rms=corr_rms, prior_rms=prior_rms, fit_rms=fit_rms,
                          relative_correction=float(np.linalg.norm(beta - beta0) / max(np.linalg.norm(beta0), 1e-300)),
                          problems=reg.physical_consistency(phi, n), enforced=cons is not None,
                          unconstrained_problems=reg.physical_consistency(phi_free, n),
                          fit_rms_unconstrained=rms_free if cons is not None else dict(fit_rms),
                          consistency_status="" if cons is None else cons.status, load_coulomb=load_coulomb,
                          load_coeff={nm: ff.load_coeff[nm] for nm in load_cols},
                          load_coeff_stderr={nm: float(se[first[nm] + 4]) for nm in load_cols},
                          used_samples={nm: int(rows.moving[i::m].sum()) for i, nm in enumerate(rows.names)},
                          samples=int(rows.T), pieces=rows.P.pieces, edge_samples=rows.trimmed)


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


def _joint_result(rows: _Rows, i: int, beta: np.ndarray, static: FitResult, w: np.ndarray,
                  load: np.ndarray | None = None) -> JointIdentification:
    """Joint i's identification from its friction samples τ − Y_B β (less the load term
    ``load`` [N m] (T,) where fitted): the static fit ``static``, LuGre's steady state and every
    other registered model fitted to the weighted samples, verdicts on binned points."""
    P, m, nm = rows.P, rows.m, rows.names[i]
    k = P.logged[i]
    v = P.dq[:, k]
    f = rows.y[i::m] - (rows.YB @ beta)[i::m]  # friction + offset samples with the identified inertia
    if load is not None:
        f = f - load  # the load-dependent Coulomb part (stage 8): samples at zero load
    wi = w[i::m]
    b = _offset(static)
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
    if static.load_coeff is not None:
        warnings.append(f"load-dependent Coulomb k = {static.load_coeff:.3g} ± "
                        f"{static.load_coeff_stderr:.2g} per N m of link-side load fitted: the static "
                        "model is the friction at zero load (a feed-forward from it adds no load term)")
    # LuGre's steady state on the weighted samples themselves (bins would hide how few are slow)
    used = wi > 0
    vu, fu, wu = v[used], f[used] - b, wi[used]
    steady = fit_lugre_steady(vu, fu, nm, weights=wu)
    ok, why = stribeck_resolved(steady, vu, MIN_HUMP_SAMPLES, "used samples", HUMP_SAMPLE_SPEEDS)
    if not ok:
        steady = fit_lugre_steady(vu, fu, nm, no_hump=True, weights=wu)
    lugre = assess_lugre(steady, None, pv, pf - b, "" if ok else why, "the slowest used sample's speed")
    others = fit_other_models(vu, fu, nm, weights=wu)
    params = {"static": assess_static(static, pv, pf), "lugre": lugre,
              **{name: assess_model(fit, pv, pf - b) for name, fit in others.items()}}
    if one_direction:
        params = one_direction_flags(params, "positive" if pv[0] > 0 else "negative")
    fits = {"static": static, "lugre": steady, **others}
    return JointIdentification(nm, samples, segs, points, fits, None, [], scan=None, offset=b,
                               parameters=params, warnings=tuple(warnings), method="trajectory")
