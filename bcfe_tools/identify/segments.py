"""Find constant-velocity plateaus and presliding segments in logged signals alone.

No labels from the experiment are used: a plateau is a stretch where the smoothed measured
velocity stays within a relative band of its own median; a presliding segment is a stretch
where the joint is (nearly) still while its friction torque swings over a large part of the
breakaway level. Thresholds are scaled by the noise measured in the log itself.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SMOOTH_S = 0.02  # [s] moving-average window on dq
SLOPE_S = 0.05  # [s] half-window of the steadiness test
REL_TOL = 0.04  # relative velocity band of a plateau
MIN_STEADY_S = 0.15  # [s] shortest steady part accepted as a plateau
STILL_SPEED = 2e-3  # [rad/s] a joint slower than this (smoothed) is "still"
MIN_STILL_S = 0.5  # [s] shortest presliding segment
MIN_PLATEAU_SPEED = 2.5e-3  # [rad/s] slower steady motion is creep, not a plateau


@dataclass(frozen=True)
class Plateau:
    """One constant-velocity plateau of one joint; sample indices into the log.

    Attributes:
        start: first sample of the plateau, its settling part included.
        steady: first sample of the steady (averaged) part.
        stop: one past the last sample.
        velocity: mean velocity over the steady part [rad/s] (from the position change).
    """

    start: int
    steady: int
    stop: int
    velocity: float


@dataclass(frozen=True)
class Presliding:
    """One presliding segment: sample indices [start, stop) where the joint stays still."""

    start: int
    stop: int


def moving_average(x: np.ndarray, n: int) -> np.ndarray:
    """Centred moving average of width ``n`` samples, edges shrink (same shape as ``x``)."""
    n = max(int(n), 1)
    if n == 1:
        return np.asarray(x, dtype=float).copy()
    c = np.concatenate([[0.0], np.cumsum(x)])
    k = np.arange(x.shape[0])
    lo = np.clip(k - n // 2, 0, x.shape[0])
    hi = np.clip(k + (n - n // 2), 0, x.shape[0])
    return (c[hi] - c[lo]) / (hi - lo)


def velocity_noise(dq: np.ndarray) -> float:
    """Robust estimate of the sample-to-sample velocity noise [rad/s]: the median absolute
    deviation of q̇ from its 11-sample moving average (quantised q̇ included)."""
    dev = np.abs(dq - moving_average(dq, 11))
    mad = float(np.median(dev))
    return 1.4826 * (mad if mad > 0 else float(np.mean(dev))) + 1e-12


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) index pairs of the True runs of a boolean array."""
    m = np.concatenate([[False], mask, [False]]).astype(np.int8)
    d = np.diff(m)
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)))


def find_plateaus(t: np.ndarray, q: np.ndarray, dq: np.ndarray) -> list[Plateau]:
    """Constant-velocity plateaus of one joint, in time order.

    Args:
        t: times [s] (T,); q: positions [rad] (T,); dq: measured velocities [rad/s] (T,).
    """
    dt = float(np.median(np.diff(t)))
    w = max(int(round(SMOOTH_S / dt)), 1)
    h = max(int(round(SLOPE_S / dt)), 1)
    v = moving_average(dq, w)
    floor = 4.0 * velocity_noise(dq) / np.sqrt(w) + 1e-6
    v_min = max(5.0 * floor, MIN_PLATEAU_SPEED)
    tol = np.maximum(REL_TOL * np.abs(v), floor)
    ahead = np.concatenate([v[h:], np.full(h, np.nan)])
    behind = np.concatenate([np.full(h, np.nan), v[:-h]])
    with np.errstate(invalid="ignore"):
        steady = (np.abs(ahead - v) <= tol) & (np.abs(v - behind) <= tol) & (np.abs(v) >= v_min)
    n_min = max(int(round(MIN_STEADY_S / dt)), 10)
    found: list[tuple[int, int]] = []
    for a, b in _runs(steady):
        # the slope test lets a slow drift through; split until each part sits in one band
        stack = [(a, b)]
        while stack:
            a0, b0 = stack.pop()
            if b0 - a0 < n_min or np.any(np.sign(v[a0:b0]) != np.sign(v[a0])):
                continue
            med = np.median(v[a0:b0])
            inside = np.abs(v[a0:b0] - med) <= max(2 * REL_TOL * abs(med), 2 * floor)
            k = np.arange(b0 - a0)
            drift = abs(np.polyfit(k, v[a0:b0], 1)[0]) * (b0 - a0)  # velocity change across the run
            if inside.mean() >= 0.98 and drift <= max(REL_TOL * abs(med), 2 * floor):
                found.append((a0, b0))
            else:
                mid = (a0 + b0) // 2
                stack.extend([(mid, b0), (a0, mid)])
    found.sort()
    plateaus: list[Plateau] = []
    prev_stop = 0
    for a, b in found:
        sgn = np.sign(v[a])
        s = a
        while s > prev_stop and np.sign(v[s - 1]) == sgn:
            s -= 1
        vel = float((q[b - 1] - q[a]) / (t[b - 1] - t[a]))
        plateaus.append(Plateau(start=int(s), steady=int(a), stop=int(b), velocity=vel))
        prev_stop = b
    return plateaus


def find_presliding(t: np.ndarray, dq: np.ndarray, friction: np.ndarray, breakaway: float,
                    exclude: list[Plateau] = ()) -> list[Presliding]:
    """Presliding segments of one joint: still (|q̇| below ``STILL_SPEED``) while the
    friction torque is changing, for ≥ ``MIN_STILL_S``, with a swing of at least 30 % of
    ``breakaway`` [N m] and at least half the largest swing seen. Stretches where the
    friction stays constant (joint merely held) carry no presliding information and
    separate segments.

    Args:
        t [s], dq [rad/s], friction [N m]: arrays (T,); breakaway: a breakaway level [N m]
        estimated from the plateaus; exclude: plateaus (their samples are never still).
    """
    dt = float(np.median(np.diff(t)))
    w = max(int(round(SMOOTH_S / dt)), 1)
    v = moving_average(dq, w)
    floor = 4.0 * velocity_noise(dq) / np.sqrt(w)
    still = np.abs(v) < max(STILL_SPEED, 2 * floor)
    for p in exclude:
        still[p.start:p.stop] = False
    # "changing": the 0.1 s-smoothed friction moves by > 5 % of breakaway within ±0.25 s
    fs = moving_average(friction, max(int(round(0.1 / dt)), 1))
    h = max(int(round(0.25 / dt)), 1)
    pad = np.pad(fs, h, mode="edge")
    change = np.abs(pad[2 * h:] - pad[:-2 * h])
    active = moving_average((change > 0.05 * breakaway).astype(float), 2 * h) > 0
    n_min = max(int(round(MIN_STILL_S / dt)), 10)
    cands = []
    for a, b in _runs(still & active):
        if b - a < n_min:
            continue
        f = fs[a:b]
        cands.append((a, b, float(np.max(f) - np.min(f))))
    if not cands:
        return []
    best = max(c[2] for c in cands)
    return [Presliding(int(a), int(b)) for a, b, s in cands if s >= 0.3 * breakaway and s >= 0.5 * best]
