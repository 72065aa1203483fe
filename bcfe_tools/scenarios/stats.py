"""Statistics over plant seeds: each metric of a run as its median over the seeds and a
distribution-free confidence interval of that median, and expected-outcome checks that must
hold across the intervals.

The interval is the order-statistic interval of the median (no bootstrap, nothing random):
for n seeds sorted x₍₁₎ ≤ … ≤ x₍ₙ₎ it is [x₍ₖ₎, x₍ₙ₊₁₋ₖ₎] with the largest k whose exact
binomial coverage 1 − 2·P(B ≤ k − 1), B ~ Binomial(n, ½), is still ≥ 95 %. Below n = 6 no
interval reaches 95 %: the interval is then [min, max] and its coverage is 1 − 2^(1−n)
(93.75 % at n = 5), stated in ``metrics.json`` as ``ci_coverage``.
"""
from __future__ import annotations

import itertools
import math

import numpy as np

LEVEL = 0.95


def interval_rank(n: int, level: float = LEVEL) -> tuple[int, float]:
    """(k, coverage): the 1-based rank k of the lower end of the median's order-statistic
    interval for n samples, and its exact coverage (≥ ``level`` when n allows it)."""
    if n < 1:
        raise ValueError("need at least one sample")

    def coverage(k: int) -> float:
        tail = sum(math.comb(n, i) for i in range(k)) / 2.0 ** n
        return 1.0 - 2.0 * tail

    k = 1
    while k + 1 <= (n + 1) // 2 and coverage(k + 1) >= level:
        k += 1
    return k, coverage(k)


def median_ci(values, level: float = LEVEL) -> tuple[float, float, float]:
    """(median, low, high) of ``values`` (finite numbers) with the order-statistic interval."""
    x = np.sort(np.asarray(values, dtype=float))
    k, _ = interval_rank(len(x), level)
    return float(np.median(x)), float(x[k - 1]), float(x[len(x) - k])


#: Entry keys that identify a run or describe its cost, never aggregated as metrics.
_ID_KEYS = ("scenario", "run", "mode", "alpha", "bound")
_COST_KEYS = ("wall_time_s", "real_time_factor", "duration_s")


def aggregate(per_seed: list[list[dict]], seeds: list[int], level: float = LEVEL) -> list[dict]:
    """One entry per run from ``per_seed[i]`` = the entries of seed ``seeds[i]`` (same runs,
    same order): every numeric metric → its median under its own key and ``<key>_ci`` =
    [low, high]; ``fault_ticks`` → the largest over the seeds (a fault in any seed shows);
    a metric that is None in some seed (e.g. a return that never happened) → None, so that
    an outcome needing it fails, with ``<key>_n`` = the number of seeds where it was defined. Adds ``n_seeds``, ``seeds`` and
    ``ci_coverage``; wall time is summed over the seeds."""
    n = len(per_seed)
    _, cov = interval_rank(n, level)
    out = []
    for j, first in enumerate(per_seed[0]):
        rows = [per_seed[i][j] for i in range(n)]
        assert all(r["run"] == first["run"] and r["scenario"] == first["scenario"] for r in rows)
        e = {k: first[k] for k in _ID_KEYS if k in first}
        for key, v0 in first.items():
            if key in _ID_KEYS or key in _COST_KEYS:
                continue
            vals = [r.get(key) for r in rows]
            if key == "fault_ticks":
                e[key] = int(max(vals))
                continue
            if all(isinstance(v, bool) for v in vals):
                e[key] = any(vals)
                continue
            nums = [v for v in vals if isinstance(v, int | float) and not isinstance(v, bool)
                    and v is not None and math.isfinite(v)]
            if len(nums) < n:   # undefined in some seed (e.g. never returned): undefined here
                e[key] = None
                e[f"{key}_ci"] = None
                e[f"{key}_n"] = len(nums)
                continue
            med, lo, hi = median_ci(nums, level)
            e[key] = med
            e[f"{key}_ci"] = [lo, hi]
        e["n_seeds"] = n
        e["seeds"] = list(seeds)
        e["ci_coverage"] = cov
        e["duration_s"] = first.get("duration_s")
        e["wall_time_s"] = float(sum(r.get("wall_time_s") or 0.0 for r in rows))
        out.append(e)
    return out


def corner_entries(entries: list[dict]):
    """Every way of putting each run's metrics at the low or the high end of their intervals
    (all metrics of one run at the same end): 2^runs lists of entries. A metric without an
    interval keeps its median."""
    def at(e: dict, end: int) -> dict:
        c = dict(e)
        for key, v in e.items():
            ci = e.get(f"{key}_ci")
            if isinstance(ci, list) and len(ci) == 2:
                c[key] = ci[end]
        return c

    for ends in itertools.product((0, 1), repeat=len(entries)):
        yield [at(e, end) for e, end in zip(entries, ends)]


def checks_across_intervals(entries: list[dict], evaluate) -> list:
    """Expected-outcome checks that hold only if they hold across the intervals.

    ``evaluate(entries) -> list[Check]`` is the scenarios' check function. It is evaluated on
    the medians (the measured text) and on every corner of :func:`corner_entries`, per
    scenario; a check holds if it holds at every corner. The measured text says how many
    corners broke it.
    """
    from bcfe_tools.scenarios.report import by_scenario

    out = []
    for _, group in by_scenario(entries).items():
        base = evaluate(group)
        broken = {c.name: 0 for c in base}
        total = 0
        for corner in corner_entries(group):
            total += 1
            for c in evaluate(corner):
                if c.name in broken and not c.holds:
                    broken[c.name] += 1
        for c in base:
            n_bad = broken[c.name]
            how = "across the intervals" if n_bad == 0 else f"fails at {n_bad} of {total} interval corners"
            out.append(c._replace(measured=f"{c.measured} (medians; {how})", holds=c.holds and n_bad == 0))
    return out
