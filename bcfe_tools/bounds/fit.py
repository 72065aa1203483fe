"""Velocity-dependent compensation bound f_i(|q̇|) from one joint's residuals (docs/bounds.md).

Construction (derived in docs/bounds.md):

1. Bin the samples by |q̇| on log-spaced edges between the 1st percentile and the maximum
   of |q̇| (the lowest bin reaches down to 0).
2. Per bin, a 95 %-confidence upper bound u_b on the ``coverage``-quantile of |r| by order
   statistics with the effective sample size n_eff = n/τ_int (:mod:`.quantile`). Bins whose
   n_eff is too small for a bound at rank level ≤ coverage + slack·(1 − coverage) are merged
   with their thinner neighbour (a bound that merely exists is often the bin's maximum).
3. Envelope g_b, from high to low velocity: g_b = max(u_b, g_{b+1}) (non-increasing in |q̇|)
   unless the data show with confidence that the quantile rises, i.e. the lower bound
   l_{b+1} > u_b; then g_b = u_b.
4. Table: f = margin · g_b inside bin b, with a short linear ramp (a quarter of the
   lower-valued bin in log |q̇|) at each edge where g changes, placed so that f ≥ margin·g_b
   on all of bin b; continuous, piecewise-linear, flat beyond the data.

The λ law after eq. (10) then sends at most f_i(|q̇_i|) of τ_a to the real plant.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from bcfe_tools.bounds.quantile import QuantileBound, min_samples, quantile_bounds, samples_for_level
from bcfe_tools.bounds.residuals import JointResiduals
from bcfe_tools.config import BoundTable
from bcfe_tools.errors import FitError
from bcfe_tools.bounds.noise import contiguous_runs
from bcfe_tools.masks import true_runs


class BinStat(NamedTuple):
    """One |q̇| bin of the fit: edges [rad/s], the quantile bounds of |r| [N m] and the envelope g_b [N m]."""

    lo: float
    hi: float
    stats: QuantileBound
    envelope: float


class VelocityBound(NamedTuple):
    """A fitted bound of one joint.

    Attributes:
        joint: joint name; table: the bound f_i(|q̇|) [N m];
        bins: per-bin statistics (after merging), ascending in |q̇|;
        coverage, confidence, margin: the requested guarantee;
        certified: every bin had enough effective samples for the order-statistic bound
            (False: the sample maximum was used and the confidence is not attained);
        v_range: (lowest, highest) |q̇| of the data's bins [rad/s].
    """

    joint: str
    table: BoundTable
    bins: tuple[BinStat, ...]
    coverage: float
    confidence: float
    margin: float
    certified: bool
    v_range: tuple[float, float]


def _runs(mask: np.ndarray, res: JointResiduals, x: np.ndarray) -> list[np.ndarray]:
    """Split the masked samples into runs contiguous in time within one plateau."""
    dt = np.median(np.diff(res.t)) if len(res.t) > 1 else 1.0
    out: list[np.ndarray] = []
    for a, b in true_runs(mask):  # contiguous in index, then split at plateau changes and time gaps
        out += [x[a + c:a + d] for c, d in contiguous_runs(res.t[a:b], res.plateau[a:b], dt)]
    return out


def _bin_stats(res, a, x, edges, lo_i, hi_i, p, conf) -> QuantileBound:
    lo = 0.0 if lo_i == 0 else edges[lo_i]
    hi = math.inf if hi_i == len(edges) - 1 else edges[hi_i]
    mask = (a >= lo) & (a < hi)
    return quantile_bounds(x[mask], _runs(mask, res, x), p, conf)


def fit_velocity_bound(res: JointResiduals, coverage: float = 0.99, confidence: float = 0.95,
                       margin: float = 1.2, n_bins: int = 6, slack: float = 0.7) -> VelocityBound:
    """Fit f_i(|q̇|) ≥ |r_i| with ``coverage`` per bin at ``confidence``, times ``margin``.

    Args:
        res: the joint's residual samples (time order).
        coverage: requested fraction of samples with |r| ≤ f, in (0, 1).
        confidence: confidence of the per-bin upper bound, in (0, 1).
        margin: safety factor (> 0, normally ≥ 1) applied to the envelope.
        n_bins: initial number of log-spaced bins (merged where data are thin).
        slack: bins are merged until their order-statistic rank sits at a level of at most
            coverage + slack·(1 − coverage) (0.7: 99.7 % for a 99 % bound; 1: merely exists,
            often the bin maximum). Larger bins, tighter per-bin bounds; fewer bins, less shape.
    """
    if not (0 < coverage < 1 and 0 < confidence < 1 and margin > 0 and n_bins >= 1 and 0 < slack <= 1):
        raise FitError(f"joint '{res.joint}': need 0 < coverage < 1, 0 < confidence < 1, margin > 0, bins ≥ 1, "
                       f"0 < slack ≤ 1 (got {coverage}, {confidence}, {margin}, {n_bins}, {slack})")
    a, x = np.abs(res.dq), np.abs(res.r)
    if len(x) < min_samples(coverage, confidence):
        raise FitError(f"joint '{res.joint}': {len(x)} residual samples; a {coverage:.1%} bound at "
                       f"{confidence:.0%} confidence needs at least {min_samples(coverage, confidence)}")
    pos = a[a > 0]
    v_lo = float(np.quantile(pos, 0.01)) if pos.size else 1e-6
    v_hi = float(a.max())
    if not v_hi > v_lo:
        v_hi = v_lo * 10.0
    edges = np.geomspace(v_lo, v_hi, n_bins + 1)
    groups = [(i, i + 1) for i in range(n_bins)]
    cache: dict[tuple[int, int], QuantileBound] = {}

    def st(g):
        if g not in cache:
            cache[g] = _bin_stats(res, a, x, edges, g[0], g[1], coverage, confidence)
        return cache[g]

    need = samples_for_level(coverage, confidence, coverage + slack * (1.0 - coverage))
    while len(groups) > 1:  # merge thin bins into their thinner neighbour
        thin = [i for i, g in enumerate(groups) if not st(g).certified or st(g).n_eff < need]
        if not thin:
            break
        i = min(thin, key=lambda k: st(groups[k]).n_eff)
        nbrs = [k for k in (i - 1, i + 1) if 0 <= k < len(groups)]
        j = min(nbrs, key=lambda k: st(groups[k]).n_eff)
        lo, hi = min(i, j), max(i, j)
        groups[lo:hi + 1] = [(groups[lo][0], groups[hi][1])]
    stats = [st(g) for g in groups]
    certified = all(s.certified for s in stats)
    u = np.array([s.upper if s.certified else s.fallback for s in stats])
    lower = np.array([s.lower for s in stats])
    g = u.copy()
    for b in range(len(g) - 2, -1, -1):  # step 3: non-increasing unless a rise is significant
        rises = np.isfinite(lower[b + 1]) and lower[b + 1] > u[b]
        g[b] = u[b] if rises else max(u[b], g[b + 1])
    bin_edges = [edges[gr[0]] for gr in groups] + [edges[groups[-1][1]]]
    table = _envelope_table(np.array(bin_edges), margin * g)
    bins = tuple(BinStat(0.0 if k == 0 else bin_edges[k], math.inf if k == len(groups) - 1 else bin_edges[k + 1],
                         stats[k], float(g[k])) for k in range(len(groups)))
    return VelocityBound(res.joint, table, bins, coverage, confidence, margin, certified, (v_lo, v_hi))


def _envelope_table(edges: np.ndarray, g: np.ndarray, share: float = 0.25) -> BoundTable:
    """Continuous piecewise-linear table ≥ g_b on each bin [edges_b, edges_{b+1}).

    Flat at g_b inside a bin; where g changes, a ramp spanning ``share`` of the lower-valued
    bin (in log |q̇|) next to the edge, so the higher side keeps its value up to the edge.
    """
    if len(g) == 1:
        return BoundTable.constant(float(g[0]))
    knots = [(edges[0], g[0])]
    for k in range(len(g) - 1):
        e = edges[k + 1]
        if g[k] > g[k + 1]:  # decrease: ramp down at the start of bin k + 1
            knots += [(e, g[k]), (e * (edges[k + 2] / e) ** share, g[k + 1])]
        elif g[k] < g[k + 1]:  # rise: ramp up at the end of bin k
            knots += [(e / (e / edges[k]) ** share, g[k]), (e, g[k + 1])]
    knots.append((edges[-1], g[-1]))
    v = np.array([k[0] for k in knots])
    f = np.array([k[1] for k in knots])
    keep = np.concatenate([[True], np.diff(v) > 0])
    return BoundTable(v[keep], f[keep])


def achieved_coverage(table: BoundTable, abs_dq: np.ndarray, abs_r: np.ndarray) -> float:
    """Fraction of samples with |r| ≤ f(|q̇|)."""
    return float(np.mean(abs_r <= table.evaluate(abs_dq))) if len(abs_r) else math.nan


def equal_coverage_constant(table: BoundTable, abs_dq: np.ndarray, abs_r: np.ndarray) -> float:
    """The smallest constant c whose in-sample coverage of |r| reaches that of ``table`` [N m]."""
    cov = achieved_coverage(table, abs_dq, abs_r)
    return float(np.quantile(abs_r, cov, method="inverted_cdf"))


class BoundComparison(NamedTuple):
    """Velocity-dependent bound vs constant bounds on the same samples.

    Attributes:
        coverage: in-sample coverage of the table.
        constant: smallest constant with the same in-sample coverage over all samples [N m]
            ("equal overall coverage"; it may leave low-velocity bins under-covered).
        constant_bins: margin × the largest per-bin empirical ``coverage``-quantile: the
            constant that covers the requested fraction in *every* bin, with the same margin
            but without the confidence inflation of the fit [N m] ("equal per-bin coverage").
        mean_lin, mean_log, mean_samples: mean of f over the data's |q̇| range
            [v_lo, v_hi] uniform in |q̇|, uniform in log |q̇|, and over the samples [N m].
        ratio_lin, ratio_log, ratio_samples: those means over ``constant``;
        ratio_bins_lin, ratio_bins_log, ratio_bins_samples: those means over ``constant_bins``.
    """

    coverage: float
    constant: float
    constant_bins: float
    mean_lin: float
    mean_log: float
    mean_samples: float
    ratio_lin: float
    ratio_log: float
    ratio_samples: float
    ratio_bins_lin: float
    ratio_bins_log: float
    ratio_bins_samples: float


def per_bin_constant(vb: VelocityBound, abs_dq: np.ndarray, abs_r: np.ndarray) -> float:
    """margin × max over ``vb``'s bins of the empirical ``vb.coverage``-quantile of |r| [N m]."""
    qs = []
    for b in vb.bins:
        m = (abs_dq >= b.lo) & (abs_dq < b.hi)
        if m.any():
            qs.append(float(np.quantile(abs_r[m], vb.coverage, method="inverted_cdf")))
    return vb.margin * max(qs)


def compare_to_constant(vb: VelocityBound, abs_dq: np.ndarray, abs_r: np.ndarray) -> BoundComparison:
    """Mean of the fitted bound over the data's velocity range against the constant bounds."""
    c = equal_coverage_constant(vb.table, abs_dq, abs_r)
    cb = per_bin_constant(vb, abs_dq, abs_r)
    lo, hi = vb.v_range
    means = (float(np.mean(vb.table.evaluate(np.linspace(lo, hi, 2000)))),
             float(np.mean(vb.table.evaluate(np.geomspace(lo, hi, 2000)))),
             float(np.mean(vb.table.evaluate(abs_dq))))

    def ratio(a: float, b: float) -> float:
        return a / b if b > 0 else math.inf

    return BoundComparison(achieved_coverage(vb.table, abs_dq, abs_r), c, cb, *means,
                           *(ratio(m, c) for m in means), *(ratio(m, cb) for m in means))


def paper_constant_bounds(alpha: float, weights: tuple[float, ...], joint_names: tuple[str, ...]) -> dict[str, BoundTable]:
    """The paper's constant bound f_i = α w_i [N m] (Sec. V: w = 1, 1, 1, 0.5, 0.5, 0.5)."""
    if len(weights) != len(joint_names):
        raise FitError(f"--weights has {len(weights)} values; expected {len(joint_names)} "
                       f"(one per joint: {', '.join(joint_names)})")
    if alpha < 0 or any(w < 0 for w in weights):
        raise FitError(f"--constant and --weights must be ≥ 0 (got α = {alpha}, w = {weights})")
    return {j: BoundTable.constant(alpha * w) for j, w in zip(joint_names, weights)}
