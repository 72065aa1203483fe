"""Bound construction: order-statistic confidence bounds, effective sample size, the fitted
velocity-dependent bound (held-out coverage, ratio to the equal-coverage constant, shape)."""
from __future__ import annotations

import numpy as np
import pytest
from scipy import stats
from scipy.signal import lfilter

from bcfe_tools.bounds.fit import (
    _envelope_table,
    achieved_coverage,
    compare_to_constant,
    fit_velocity_bound,
    paper_constant_bounds,
)
from bcfe_tools.bounds.quantile import integrated_autocorr_time, lcb_rank, min_samples, quantile_bounds, ucb_rank
from bcfe_tools.bounds.residuals import JointResiduals
from bcfe_tools.bounds.synthetic import synthetic_residuals
from bcfe_tools.errors import FitError

P, C = 0.99, 0.95


@pytest.mark.parametrize("n", [299, 300, 1000, 4000])
def test_ranks_match_binomial_definition(n):
    """ucb_rank / lcb_rank are the smallest / largest ranks the binomial definition allows."""
    ku, kl = ucb_rank(n, P, C), lcb_rank(n, P, C)
    assert stats.binom.cdf(ku - 1, n, P) >= C and (ku == 1 or stats.binom.cdf(ku - 2, n, P) < C)
    assert stats.binom.sf(kl - 1, n, P) >= C and (kl == n or stats.binom.sf(kl, n, P) < C)


def test_no_upper_bound_below_minimum_sample_size():
    """With fewer than ln(1-c)/ln(p) samples (299 for 99 % at 95 %) no order statistic is an upper bound."""
    assert min_samples(P, C) == 299
    assert ucb_rank(298, P, C) is None and ucb_rank(299, P, C) == 299


def test_upper_bound_covers_true_quantile_iid():
    """On independent samples the upper bound exceeds the true 99 % quantile in at least ~95 % of seeded trials."""
    q_true = -np.log(1 - P)  # standard exponential
    hits = [quantile_bounds(x, [x], P, C).upper >= q_true
            for x in (np.random.default_rng(s).standard_exponential(1000) for s in range(300))]
    assert np.mean(hits) >= 0.92  # 0.95 minus binomial slack of 300 trials


def test_effective_sample_size_restores_coverage_under_autocorrelation():
    """On AR(1) samples the n_eff-corrected bound keeps ~95 % confidence where the naive one does not."""
    phi = 0.95
    q_true = stats.norm.ppf((1 + P) / 2) / np.sqrt(1 - phi ** 2)
    hit, naive = [], []
    for s in range(150):
        x = np.abs(lfilter([1.0], [1.0, -phi], np.random.default_rng(s).normal(size=20500))[500:])
        hit.append(quantile_bounds(x, np.split(x, 10), P, C).upper >= q_true)
        naive.append(quantile_bounds(x, [x[:2]], P, C).upper >= q_true)  # a 2-sample run: tau = 1
    assert np.mean(hit) >= 0.92 and np.mean(naive) < 0.85


def test_integrated_autocorr_time_of_ar1():
    """τ_int of an AR(1) series is (1 + φ)/(1 − φ) within 20 %."""
    phi = 0.9
    x = lfilter([1.0], [1.0, -phi], np.random.default_rng(3).normal(size=200_000))
    assert integrated_autocorr_time([x]) == pytest.approx((1 + phi) / (1 - phi), rel=0.2)


@pytest.mark.parametrize("margin", [1.0, 1.2])
def test_held_out_coverage_at_least_requested_minus_1pp(margin):
    """Fitted on one seeded sweep, the bound covers ≥ requested − 1 pp of a second sweep with another seed."""
    for joint, scale, rise in (("joint0", 1.0, 0.0), ("joint1", 0.1, 0.0), ("joint2", 5.0, 6.0)):
        fit = synthetic_residuals(11, joint, scale=scale, rise=rise)
        held = synthetic_residuals(12, joint, scale=scale, rise=rise)
        vb = fit_velocity_bound(fit, coverage=P, margin=margin)
        assert vb.certified
        assert achieved_coverage(vb.table, np.abs(held.dq), np.abs(held.r)) >= P - 0.01


def test_mean_bound_below_equal_coverage_constant():
    """Over the data's velocity range the mean fitted bound is below the constant bound of equal coverage."""
    res = synthetic_residuals(5)
    vb = fit_velocity_bound(res)
    cmp = compare_to_constant(vb, np.abs(res.dq), np.abs(res.r))
    assert cmp.coverage >= P
    assert cmp.ratio_lin < 1.0 and cmp.ratio_log < 1.0 and cmp.ratio_samples < 1.0


def test_bound_non_increasing_when_residual_falls_with_velocity():
    """Residuals that shrink with |q̇| give a bound that never rises with |q̇| and is flat beyond the data."""
    vb = fit_velocity_bound(synthetic_residuals(7))
    assert len(vb.bins) >= 2 and np.all(np.diff(vb.table.value) <= 0)
    assert vb.table.evaluate(10.0) == vb.table.value[-1] and vb.table.evaluate(0.0) == vb.table.value[0]


def test_bound_rises_where_data_demand():
    """A misfit that grows strongly at high |q̇| makes the bound rise there instead of raising it everywhere."""
    res = synthetic_residuals(8, rise=20.0, samples=8000)  # long plateaus: enough n_eff for fine bins
    vb = fit_velocity_bound(res, margin=1.0)
    v = vb.table
    assert v.evaluate(1.0) > v.evaluate(0.003)  # higher at high speed than at low speed
    assert v.value.min() < 0.5 * v.evaluate(1.0)  # and not lifted to the high-speed level everywhere


def test_envelope_table_dominates_every_bin():
    """The table is ≥ g_b everywhere on bin b, for random seeded envelopes."""
    rng = np.random.default_rng(0)
    for _ in range(50):
        nb = int(rng.integers(1, 7))
        edges = np.cumprod(np.r_[1e-3, rng.uniform(1.5, 6.0, nb)])
        g = rng.uniform(0.5, 10.0, nb)
        tab = _envelope_table(edges, g)
        for b in range(nb):
            lo = 0.0 if b == 0 else edges[b]
            hi = edges[b + 1] * (3.0 if b == nb - 1 else 1.0)
            grid = np.linspace(lo, hi, 400, endpoint=(b == nb - 1))
            assert np.all(tab.evaluate(grid) >= g[b] - 1e-12)


def test_thin_data_is_flagged_not_certified():
    """Samples in blocks of 20 identical values (≈ 100 effective of 2000) are too few: the fit says so and uses the max."""
    rng = np.random.default_rng(9)
    n = 2000
    r = np.repeat(rng.exponential(size=n // 20), 20)
    res = JointResiduals("joint2", np.arange(n) * 1e-3, np.geomspace(0.01, 1.0, n), r, np.zeros(n, int))
    vb = fit_velocity_bound(res)
    assert not vb.certified and len(vb.bins) == 1 and vb.bins[0].stats.n_eff < 299
    assert vb.table.value[0] == pytest.approx(1.2 * r.max())


def test_too_few_samples_is_a_fit_error():
    """Fewer samples than the order-statistic bound needs is a FitError naming the joint."""
    res = JointResiduals("joint4", np.arange(100) * 1e-3, np.full(100, 0.1), np.ones(100), np.zeros(100, int))
    with pytest.raises(FitError, match="joint 'joint4'.*needs at least 299"):
        fit_velocity_bound(res)


def test_paper_constant_bound():
    """--constant α gives f_i = α w_i; a weights list of the wrong length is a FitError."""
    names = tuple(f"joint{i}" for i in range(6))
    tabs = paper_constant_bounds(15.0, (1, 1, 1, 0.5, 0.5, 0.5), names)
    assert [float(tabs[j].evaluate(0.3)) for j in names] == [15, 15, 15, 7.5, 7.5, 7.5]
    with pytest.raises(FitError, match="expected 6"):
        paper_constant_bounds(15.0, (1, 1), names)
