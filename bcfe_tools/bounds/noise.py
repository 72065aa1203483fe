"""The torque reading's white noise, taken out of the residual before it is bounded.

A friction sample is τ_read − τ_rigid(q, q̇, q̈): the *reading* of the joint torque (motor
current × torque constant on a real arm) carries the current sensor's noise, uncorrelated
from one sample to the next. The bounded NRIC never reads that signal — its τ_a comes from
positions and velocities (eq. (3)) — so that noise is part of the identification's
measurement, not friction the compensation has to supply. On the simulated Indy7's steady
plateau samples (4 kHz) the residual about its plateau mean has a lag-1 autocorrelation of
−0.01 to 0.02 and a standard deviation equal to its first-difference estimate
σ_w = √(½ E[(r_k − r_{k−1})²]) (1.44 / 1.69 / 0.66 / 0.26 N m on joints 0–3): white, the
reading's noise (docs/bounds.md, "What is bounded").

What fit-bound bounds is therefore the demand's **local mean** over a short centred window
(:data:`NOISE_WINDOW_S`, ``bcfe fit-bound --noise-window``): short against every friction
effect of steady motion (reducer ripple at 4 cycles per revolution and 2 rad/s has a period
of 0.8 s; load and temperature change over tenths of seconds and minutes), long enough to
divide white noise by √(window × rate) (6.3 at 4 kHz, 3.2 at 1 kHz). The mean is taken within
runs contiguous in time on one plateau only, the window cut to the run at its ends.
"""
from __future__ import annotations

import numpy as np

#: Width of the centred window the bounded demand is averaged over [s] (0: no averaging).
NOISE_WINDOW_S = 0.0025


def contiguous_runs(t: np.ndarray, plateau: np.ndarray, dt: float | None = None) -> list[tuple[int, int]]:
    """[start, stop) index pairs, in order, of the runs contiguous in time (no step longer than
    1.5 × ``dt`` [s], default the median sample interval of ``t``) on one plateau, for samples
    ``t`` [s] (n,) with ids ``plateau`` (n,)."""
    t = np.asarray(t, float)
    n = len(t)
    if n < 2:
        return [(0, n)] if n else []
    if dt is None:
        dt = float(np.median(np.diff(t)))
    brk = np.flatnonzero((np.diff(np.asarray(plateau)) != 0) | (np.diff(t) > 1.5 * dt)) + 1
    edges = np.concatenate([[0], brk, [n]])
    return [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:])]


def local_mean(x: np.ndarray, t: np.ndarray, plateau: np.ndarray, window_s: float = NOISE_WINDOW_S) -> np.ndarray:
    """The centred moving average of ``x`` (n,) over ``window_s`` [s], within each contiguous
    run (:func:`contiguous_runs`); at a run's ends the window is cut to the run (at least
    half of it remains). ``x``
    itself for ``window_s`` = 0 or fewer than 2 samples a window."""
    x = np.asarray(x, float)
    t = np.asarray(t, float)
    if window_s <= 0 or len(x) < 2:
        return x.copy()
    dt = float(np.median(np.diff(t)))
    half = int(round(0.5 * window_s / dt)) if dt > 0 else 0
    if half < 1:
        return x.copy()
    out = np.empty_like(x)
    for a, b in contiguous_runs(t, plateau):
        seg = x[a:b]
        c = np.concatenate([[0.0], np.cumsum(seg)])
        k = np.arange(len(seg))
        lo, hi = np.maximum(k - half, 0), np.minimum(k + half, len(seg) - 1) + 1  # cut at the ends
        out[a:b] = (c[hi] - c[lo]) / (hi - lo)
    return out


def white_rms(x: np.ndarray, t: np.ndarray, plateau: np.ndarray) -> float:
    """σ_w = √(½ mean (x_k − x_{k−1})²) over neighbours within contiguous runs [units of x]:
    the standard deviation of the sample-to-sample (white) part of ``x``; NaN with no pairs."""
    d = [np.diff(np.asarray(x, float)[a:b]) for a, b in contiguous_runs(t, plateau) if b - a > 1]
    d = np.concatenate(d) if d else np.empty(0)
    return float(np.sqrt(0.5 * np.mean(d ** 2))) if len(d) else float("nan")
