"""What the compensation must supply to the real plant: the quantity the bound f_i(|q̇|) bounds.

The bounded NRIC tick (:func:`bcfe_tools.control._kernels.finish`) sends the real robot
τ = τ_c + τ̂_f + clip(τ_a, ±f_i(|q̇_i|)) (eq. (3) and the λ law after eq. (10)). In free
motion τ_a has to make up for the friction the feed-forward τ̂_f misses, so the bound must
exceed

    d_i = τ_f,i − τ̂_f,i(q̇_i),   τ̂_f,i(q̇) = steady_state(q̇, sign = tanh(q̇ / w))

with τ̂_f *exactly as the tick computes it*: the model and parameters written to
``bcfe.toml``, its sign smoothed as tanh(q̇/w) over the controller's width w
(:data:`bcfe_tools.control.feedforward.DEFAULT_SIGN_WIDTH`), evaluated at the measured
velocity, which is also the velocity the λ law reads (in free motion the nominal velocity
the feed-forward uses by default follows the measured one within the tracking error).
This module is that one definition: ``bcfe fit-bound``, its held-out check and ``bcfe
tune``'s fitted candidates call :func:`compensation_demand`;
``tests/test_bounds_demand.py`` checks it against the tick's own feed-forward.

Which samples are friction and which are the identification's own artefacts is
:mod:`.samples`' job; the floor a joint at rest needs to break away is :mod:`.breakaway`'s.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from bcfe_tools.bounds.noise import NOISE_WINDOW_S, local_mean, white_rms
from bcfe_tools.control.feedforward import DEFAULT_SIGN_WIDTH


def tick_feedforward(params, dq, width: float = DEFAULT_SIGN_WIDTH) -> np.ndarray:
    """τ̂_f [N m] at velocities ``dq`` [rad/s] (n,) as the tick computes it for one joint:
    ``params``' steady-state law with sign(q̇) replaced by tanh(q̇/``width``); zeros for None
    (no feed-forward)."""
    dq = np.asarray(dq, dtype=float)
    if params is None:
        return np.zeros_like(dq)
    return np.asarray(params.steady_state(dq, sign=np.tanh(dq / width)), dtype=float)


def compensation_demand(friction, dq, params, width: float = DEFAULT_SIGN_WIDTH) -> np.ndarray:
    """d = τ_f − τ̂_f(q̇) [N m] (n,): the part of the measured friction ``friction`` [N m] (n,)
    at velocities ``dq`` [rad/s] (n,) that the compensation τ_a must supply once the tick's
    feed-forward (:func:`tick_feedforward`) has applied ``params``."""
    return np.asarray(friction, dtype=float) - tick_feedforward(params, dq, width)


def sign_deficit(params, abs_dq, width: float = DEFAULT_SIGN_WIDTH) -> np.ndarray:
    """|steady_state(v) − τ̂_f(v)| [N m] at speeds ``abs_dq`` = |v| [rad/s]: what the tick's
    tanh-smoothed sign leaves out of the identified model, (1 − tanh(|v|/w))·|τ_model(|v|)|
    for the symmetric models (for the asymmetric one, the larger of the two directions).
    Exact, not statistical: 46 % of Fc at |v| = w/2, under 1 % beyond 2.65 w."""
    a = np.abs(np.asarray(abs_dq, dtype=float))
    if params is None:
        return np.zeros_like(a)
    out = np.zeros_like(a)
    for side in (1.0, -1.0):  # sign(v) taken as ±1 at v = 0 too: the limit from that side
        v = side * a
        exact = np.asarray(params.steady_state(v, sign=np.full_like(v, side)), float)
        out = np.maximum(out, np.abs(tick_feedforward(params, v, width) - exact))
    return out



#: Speeds up to this many sign widths count as "at rest" for the breakaway floor: what a joint at
#: rest can show as measured velocity (noise ≈ 5e-4 rad/s) and where the smoothed sign still
#: withholds Coulomb friction (tanh(4) = 0.9993); a joint moving faster is sliding already.
BREAKAWAY_WIDTHS = 4.0


def controller_bound(fitted, params, breakaway: float | None, margin: float,
                     width: float = DEFAULT_SIGN_WIDTH):
    """The table the controller gets: f(v) = max(fitted(v) + deficit(v), margin·(Fs − |τ̂_f(v)|)).

    ``fitted`` (a :class:`~bcfe_tools.config.BoundTable`) bounds |friction − model| with the
    exact sign (:func:`~bcfe_tools.bounds.fit.fit_velocity_bound` on the steady samples);
    ``deficit`` (:func:`sign_deficit`) adds what the tick's smoothed sign leaves out, so
    f ≥ |d| wherever ``fitted`` ≥ |friction − model| (|d| ≤ |r| + deficit). ``breakaway``
    = Fs [N m] (None: no floor): a joint at rest, where the feed-forward gives nothing,
    needs up to Fs from the compensation to start moving again (an arm that was pushed
    returns); at |v| the floor is Fs less the smaller of the two directions' |τ̂_f(±v)|, up to
    :data:`BREAKAWAY_WIDTHS` sign widths (faster, the joint is sliding: no floor);
    ``margin`` as for the fit. Both parts are evaluated on the fitted table's
    breakpoints and on a grid of quarter sign widths up to 4 w [rad/s], and interpolated
    linearly between them; where they are not convex between two breakpoints both ends are
    lifted by the largest shortfall on 32 sub-steps, so the table lies above them."""
    from bcfe_tools.config import BoundTable

    def need(v):
        f = fitted.evaluate(v) + sign_deficit(params, v, width)
        if breakaway is not None and breakaway > 0:
            ff = np.minimum(np.abs(tick_feedforward(params, v, width)), np.abs(tick_feedforward(params, -v, width)))
            at_rest = np.abs(v) <= BREAKAWAY_WIDTHS * width  # a joint moving faster is not breaking away
            f = np.maximum(f, np.where(at_rest, margin * np.maximum(breakaway - ff, 0.0), 0.0))
        return f

    grid = np.union1d(np.asarray(fitted.velocity, float), width * np.linspace(0.0, BREAKAWAY_WIDTHS, 17))
    f = need(grid)
    # where the need is not convex between two breakpoints (the viscous term's curvature near
    # 0), lift both ends by the interval's largest shortfall on 32 sub-steps
    sub = np.linspace(0.0, 1.0, 33)[1:-1]
    for k in range(len(grid) - 1):
        v = grid[k] + sub * (grid[k + 1] - grid[k])
        short = float(np.max(need(v) - (f[k] + sub * (f[k + 1] - f[k]))))
        if short > 0:
            f[k] += short
            f[k + 1] += short
    tol = 1e-12 * (1.0 + np.abs(f))
    flat = np.abs(np.diff(f)) <= tol[1:]
    keep = np.ones(len(f), bool)
    keep[1:-1] = ~(flat[:-1] & flat[1:])  # interior points of a flat run carry nothing
    return BoundTable(grid[keep], f[keep])


class JointDemand(NamedTuple):
    """One joint's residuals read as the controller's demand.

    Attributes:
        steady: the steady samples (settling parts left out), ``r`` = friction − model with
            the exact sign: what :func:`~bcfe_tools.bounds.fit.fit_velocity_bound` bounds;
        demand: d = friction − τ̂_f(q̇) on those samples [N m] (:func:`compensation_demand`);
        settling_dq, settling_demand: the left-out settling samples' |q̇| [rad/s] and d [N m];
        offset: the constant by which the residual table's model column differs from the
            identified model (0 for static and LuGre; the torque offset identify removed, for
            the asymmetric model fitted to the raw friction) [N m];
        noise_rms: σ of the raw steady residual's white part (the torque reading's noise,
            :func:`~bcfe_tools.bounds.noise.white_rms`) [N m]; ``steady.r`` and ``demand``
            are local means over the noise window, with that noise averaged down.
    """

    steady: object
    demand: np.ndarray
    settling_dq: np.ndarray
    settling_demand: np.ndarray
    offset: float
    noise_rms: float = math.nan


def joint_demand(res, params, source: str, removed_offset: float = 0.0,
                 width: float = DEFAULT_SIGN_WIDTH, noise_window: float = NOISE_WINDOW_S) -> JointDemand:
    """Split ``res`` (a :class:`~bcfe_tools.bounds.residuals.JointResiduals`) into steady and
    settling samples and compute the demand against ``params``' tick feed-forward.

    The residual table's model column must be ``params``' curve, or that curve less the
    torque offset identify removed from the friction column (``removed_offset`` [N m]; the
    asymmetric model is fitted to the raw friction): otherwise ``residuals.parquet`` and
    ``identification.json`` (named by ``source``) come from different identifications and
    RunError says so.

    The settling samples are the first part of every plateau, where the sweep's controller
    accelerates the joint onto its speed: their "friction" is τ − M q̈ − C q̇ − g with q̈
    differentiated from the lagging, filtered velocity estimate, so they carry the
    acceleration-estimation error (tens of N m on the base joints), not friction the
    controller will face; they are reported (:func:`parts`), not bounded.

    The steady residual and demand are their local means over ``noise_window`` [s]
    (:func:`~bcfe_tools.bounds.noise.local_mean`: the torque reading's white noise is not
    friction, :mod:`.noise`); ``noise_rms`` is that noise's σ on the raw steady residual.
    """
    from bcfe_tools.errors import RunError

    model_col = res.friction - res.r
    diff = model_col - np.asarray(params.steady_state(res.dq), float)
    tol = 1e-6 * (1.0 + float(np.max(np.abs(model_col)))) if len(model_col) else 0.0
    offset = next((o for o in (0.0, -removed_offset) if not len(diff) or float(np.max(np.abs(diff - o))) <= tol), None)
    if offset is None:
        raise RunError(f"{source}: joint '{res.joint}': the residual table's model column differs from "
                       f"identification.json's fit by up to {float(np.max(np.abs(diff))):.3g} N m: the two files come "
                       "from different identifications (rerun `bcfe identify`, or keep the folder's files together)")
    d_all = res.friction - offset - tick_feedforward(params, res.dq, width)
    settling = np.zeros(len(res.dq), bool) if res.settling is None else res.settling
    s = res.steady()
    noise = white_rms(s.r, s.t, s.plateau)
    steady = s._replace(r=local_mean(s.r, s.t, s.plateau, noise_window))
    demand = local_mean(d_all[~settling], s.t, s.plateau, noise_window)
    return JointDemand(steady, demand, np.abs(res.dq[settling]), d_all[settling], offset, noise)


class DemandParts(NamedTuple):
    """What the demand is made of, per joint, on the steady samples unless said [N m].

    Attributes:
        misfit_rms: RMS over plateaus of the plateau-mean residual (the model missing the
            true curve at that speed: Stribeck dip, load-dependent Coulomb averaged over the
            plateau, temperature at the sweep);
        within_rms: RMS of the residual's local mean about its plateau's mean (reducer
            ripple, load and temperature changing along the plateau);
        noise_rms: σ of the raw residual's white part, the torque reading's noise
            (averaged down by the noise window, not bounded);
        deficit_max: the largest sign-smoothing deficit over the steady samples (exact);
        steady_q99, settling_q99: 99 % quantiles of |d| on the steady samples (local means:
            what is bounded) and on the settling samples (raw: the settling transient, left
            out of the bound);
        load_term, ripple_term: the pose term's parts added to the table (:mod:`.pose`:
            load-dependent Coulomb at the workspace's gravity load, position ripple of a joint
            swept about one position); NaN where no pose term was added.
    """

    misfit_rms: float
    within_rms: float
    noise_rms: float
    deficit_max: float
    steady_q99: float
    settling_q99: float
    load_term: float = math.nan
    ripple_term: float = math.nan


def parts(jd: JointDemand, params, width: float = DEFAULT_SIGN_WIDTH) -> DemandParts:
    """The decomposition of one joint's demand (:class:`DemandParts`)."""
    s = jd.steady
    ids, inv = np.unique(s.plateau, return_inverse=True)
    means = np.bincount(inv, weights=s.r) / np.maximum(np.bincount(inv), 1)

    def q99(x):
        return float(np.quantile(np.abs(x), 0.99)) if len(x) else math.nan

    return DemandParts(float(np.sqrt(np.mean(means ** 2))) if len(ids) else math.nan,
                       float(np.sqrt(np.mean((s.r - means[inv]) ** 2))) if len(s.r) else math.nan,
                       jd.noise_rms,
                       float(np.max(sign_deficit(params, s.dq, width))) if len(s.dq) else math.nan,
                       q99(jd.demand), q99(jd.settling_demand))
