"""Statistics over plant seeds (bcfe_tools/scenarios/stats.py): the median's order-statistic
interval and its exact coverage, aggregation of metric entries, checks across intervals."""
from __future__ import annotations

import math

import numpy as np
import pytest

from bcfe_tools.scenarios.base import Check
from bcfe_tools.scenarios.stats import aggregate, checks_across_intervals, interval_rank, median_ci


@pytest.mark.parametrize("n,k,cov", [(5, 1, 1 - 2 / 32), (6, 1, 1 - 2 / 64), (9, 2, 1 - 2 * 10 / 512),
                                     (20, 6, None)])
def test_interval_rank_and_exact_coverage(n, k, cov):
    got_k, got_cov = interval_rank(n)
    assert got_k == k
    if cov is not None:
        assert got_cov == pytest.approx(cov)
    if n >= 6:
        assert got_cov >= 0.95
        # one rank further in would drop below 95 %
        tail = sum(math.comb(n, i) for i in range(k + 1)) / 2 ** n
        assert 1 - 2 * tail < 0.95


def test_interval_covers_the_true_median_at_its_stated_rate():
    """Simulated coverage of the true median (0 for a standard normal) matches the exact
    binomial coverage within 1.5 % for n = 5 and n = 9."""
    rng = np.random.default_rng(0)
    for n in (5, 9):
        _, cov = interval_rank(n)
        hits = 0
        for _ in range(4000):
            _, lo, hi = median_ci(rng.standard_normal(n))
            hits += lo <= 0.0 <= hi
        assert abs(hits / 4000 - cov) < 0.015


def test_aggregate_medians_intervals_faults_and_missing():
    per_seed = [[{"scenario": "exp1", "run": "a", "mode": "x", "rms": v, "ret": r, "fault_ticks": f,
                  "wall_time_s": 1.0}]
                for v, r, f in ((3.0, 1.0, 0), (1.0, None, 0), (2.0, 2.0, 4), (5.0, 3.0, 0), (4.0, 4.0, 0))]
    (e,) = aggregate(per_seed, [0, 1, 2, 3, 4])
    assert e["rms"] == 3.0 and e["rms_ci"] == [1.0, 5.0]
    assert e["fault_ticks"] == 4                      # a fault in any seed shows
    assert e["ret"] is None and e["ret_ci"] is None and e["ret_n"] == 4   # one seed never returned
    assert e["n_seeds"] == 5 and e["seeds"] == [0, 1, 2, 3, 4] and e["wall_time_s"] == 5.0
    assert e["ci_coverage"] == pytest.approx(0.9375)


def test_check_holds_only_across_the_intervals():
    """A ≤ B by medians but overlapping intervals: does not hold; disjoint intervals: holds."""
    def evaluate(group):
        v = {e["run"]: e["rms"] for e in group}
        return [Check("a_le_b", "a <= b", f"{v['a']:g} vs {v['b']:g}", v["a"] <= v["b"])]

    base = [{"scenario": "s", "run": "a", "rms": 1.0}, {"scenario": "s", "run": "b", "rms": 2.0}]
    apart = [dict(base[0], rms_ci=[0.9, 1.1]), dict(base[1], rms_ci=[1.9, 2.1])]
    overlap = [dict(base[0], rms_ci=[0.5, 2.5]), dict(base[1], rms_ci=[1.5, 2.5])]
    (c1,) = checks_across_intervals(apart, evaluate)
    (c2,) = checks_across_intervals(overlap, evaluate)
    assert c1.holds and "across the intervals" in c1.measured
    assert not c2.holds and "fails at" in c2.measured
