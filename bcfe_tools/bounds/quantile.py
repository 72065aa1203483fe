"""Distribution-free confidence bounds on a coverage quantile, for serially correlated samples.

For n independent samples X_1..X_n of a continuous variable with p-quantile q_p, the k-th
order statistic X_(k) satisfies (the binomial argument, e.g. David & Nagaraja, *Order
Statistics*, §7.1)

    P(X_(k) ≥ q_p) = P(Bin(n, p) ≤ k − 1),

so the smallest k with P(Bin(n, p) ≤ k − 1) ≥ c gives an upper confidence bound on q_p at
confidence c, whatever the distribution. It exists only when n ≥ ln(1 − c)/ln(p)
(299 samples for p = 0.99, c = 0.95). Symmetrically, the largest k with
P(Bin(n, p) ≥ k) ≥ c gives a lower confidence bound.

Residual samples logged at 1 kHz are not independent: noise is filtered, reducer ripple
and the velocity filter correlate neighbours, and the largest residuals come in clusters
(a reversal transient exceeds the quantile for tens of samples at once). We use the
effective sample size n_eff = n / τ_int, with τ_int the integrated autocorrelation time
(Sokal's automatic window) of the exceedance indicator 1{x ≥ q̂_p}: the long-run variance of
the empirical CDF at the quantile is p(1 − p) τ_int / n, the quantity the binomial argument
needs (the same idea as the quantile ESS of Vehtari et al., "Rank-normalization, folding,
and localization", Bayesian Analysis 2021). The order statistic is then taken at the same
*level* k_eff / n_eff that the binomial rule picks for n_eff independent samples. That is
exact for independent data (τ_int = 1) and an asymptotic approximation otherwise;
docs/bounds.md says what it does and does not cover.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy import stats


def min_samples(p: float, confidence: float) -> int:
    """Smallest n for which an order-statistic upper bound on q_p at ``confidence`` exists."""
    return int(math.ceil(math.log(1.0 - confidence) / math.log(p)))


def samples_for_level(p: float, confidence: float, level: float) -> int:
    """Smallest n whose upper-bound rank satisfies ucb_rank(n)/n ≤ ``level`` (p < level ≤ 1).

    The rank's level k/n exceeds p by the price of the confidence; it falls towards p as n
    grows (about p + z_c √(p(1−p)/n) for large n).
    """
    lo = min_samples(p, confidence)
    if level >= 1.0:
        return lo
    n = lo
    while ucb_rank(n, p, confidence) / n > level:
        n = int(n * 1.25) + 1
    hi, lo = n, n // 1.25 if n > lo else lo
    lo = int(lo)
    while lo < hi:  # the level decreases with n up to the rank's integer steps; bisect is close enough
        mid = (lo + hi) // 2
        if ucb_rank(mid, p, confidence) / mid <= level:
            hi = mid
        else:
            lo = mid + 1
    return hi


def ucb_rank(n: int, p: float, confidence: float) -> int | None:
    """Smallest k (1-based) with P(Bin(n, p) ≤ k − 1) ≥ confidence; None when k would exceed n."""
    if n < 1:
        return None
    k = int(stats.binom.ppf(confidence, n, p)) + 1
    while k > 1 and stats.binom.cdf(k - 2, n, p) >= confidence:  # guard ppf round-off
        k -= 1
    while stats.binom.cdf(k - 1, n, p) < confidence:
        k += 1
    return k if k <= n else None


def lcb_rank(n: int, p: float, confidence: float) -> int | None:
    """Largest k (1-based) with P(Bin(n, p) ≥ k) ≥ confidence; None when no k ≥ 1 qualifies."""
    if n < 1:
        return None
    k = int(stats.binom.ppf(1.0 - confidence, n, p))
    while k + 1 <= n and stats.binom.sf(k, n, p) >= confidence:  # P(Bin ≥ k + 1)
        k += 1
    while k >= 1 and stats.binom.sf(k - 1, n, p) < confidence:
        k -= 1
    return k if k >= 1 else None


def integrated_autocorr_time(runs: list[np.ndarray], c: float = 5.0, centre: float | None = None) -> float:
    """τ_int = 1 + 2 Σ_{k=1}^{M} ρ(k) of the pooled runs (each contiguous in time) [samples].

    Each run is centred on its own mean, or on ``centre`` when given; ρ is the pooled biased
    autocorrelation (lags never cross a run boundary); M is Sokal's window, the smallest
    M ≥ c τ_int(M). Returns ≥ 1, ≤ the longest run.
    """
    runs = [np.asarray(r, float) for r in runs if len(r) > 1]
    if not runs:
        return 1.0
    longest = max(len(r) for r in runs)
    acov = np.zeros(longest)
    for r in runs:
        x = r - (r.mean() if centre is None else centre)
        m = len(x)
        f = np.fft.rfft(x, 2 * m)
        a = np.fft.irfft(f * np.conj(f))[:m]
        acov[:m] += a
    if acov[0] <= 0:
        return 1.0
    rho = acov / acov[0]
    tau = 1.0
    for m in range(1, longest):
        tau += 2.0 * rho[m]
        if m >= c * tau:
            break
    return float(min(max(tau, 1.0), longest))


class QuantileBound(NamedTuple):
    """Confidence bounds on the p-quantile of one sample.

    Attributes:
        upper: upper confidence bound on q_p (NaN when ``certified`` is False: then the
            sample maximum is in ``fallback``).
        lower: lower confidence bound on q_p (NaN when none exists).
        fallback: the sample maximum.
        n: number of samples; tau: integrated autocorrelation time [samples];
        n_eff: n / tau; certified: whether n_eff sufficed for the upper bound.
    """

    upper: float
    lower: float
    fallback: float
    n: int
    tau: float
    n_eff: float
    certified: bool


def quantile_bounds(x: np.ndarray, runs: list[np.ndarray], p: float, confidence: float) -> QuantileBound:
    """Upper and lower ``confidence`` bounds on the ``p``-quantile of ``x`` (all samples), with
    the effective sample size taken from ``runs`` (the same samples split into contiguous runs):
    τ_int of the exceedance indicator 1{x ≥ q̂_p} (centred on its overall rate), whose
    long-run variance is that of the empirical CDF at the quantile.
    """
    x = np.sort(np.asarray(x, float))
    n = len(x)
    if n == 0:
        return QuantileBound(math.nan, math.nan, math.nan, 0, 1.0, 0.0, False)
    # clustering of exceedances of the empirical quantile (the quantile's own variance)
    q_hat = x[min(n, max(1, int(math.ceil(p * n)))) - 1]
    ind = [(np.asarray(r) >= q_hat).astype(float) for r in runs]  # ≥: ties (quantised or held values) count
    rate = float(np.mean(x >= q_hat))
    tau = integrated_autocorr_time(ind, centre=rate) if 0 < rate < 1 else 1.0
    n_eff = n / tau
    m = max(int(math.floor(n_eff)), 1)

    def at_level(k: int) -> float:
        return float(x[min(n, max(1, int(math.ceil(k / m * n)))) - 1])

    ku, kl = ucb_rank(m, p, confidence), lcb_rank(m, p, confidence)
    upper = at_level(ku) if ku is not None else math.nan
    lower = at_level(kl) if kl is not None else math.nan
    return QuantileBound(upper, lower, float(x[-1]), n, tau, n_eff, ku is not None)
