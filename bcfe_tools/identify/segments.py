"""Find constant-velocity plateaus and presliding segments in logged signals alone.

No labels from the experiment are used. Every window is a duration in seconds applied with
each sample's own time (irregular sampling is fine), and a time gap (an interval longer
than ``GAP_FACTOR`` × the median interval and ``GAP_MIN_S``) ends every segment.

A plateau (docs/your-robot-log.md states the rule and its false-accept rate):

1. candidates: runs of one velocity sign where the velocity, smoothed over a window long
   enough for the log's own noise (median/MAD of q̇ about its running mean), stays within
   a band of ±``REL_TOL`` of itself over ±``SLOPE_S``; start transients and overshoot fall
   outside that band and are trimmed;
2. a candidate is split in halves until each part lies in one band around its median
   (a part failing a test below first loses 10 % at its worse end, up to three times);
3. each part is accepted only if a quadratic fit to its raw q̇ over time shows neither a
   slope (ramp) beyond ``REL_TOL`` nor a curvature (velocity peak) beyond ``CURV_TOL`` of
   its speed, each plus twice the fit's standard error, is at least ``MIN_STEADY_S`` long
   and faster than creep.

Every candidate is reported (:class:`Candidate`), accepted or rejected with the reason.
A presliding segment is a stretch where the joint is (nearly) still while its friction
torque swings over a large part of the breakaway level.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bcfe_tools.masks import true_runs

SMOOTH_S = 0.02  # [s] moving-average window on dq
SLOPE_S = 0.05  # [s] half-window of the steadiness test
REL_TOL = 0.04  # relative velocity band of a plateau
MIN_STEADY_S = 0.15  # [s] shortest steady part accepted as a plateau
STILL_SPEED = 2e-3  # [rad/s] a joint slower than this (smoothed) is "still"
MIN_STILL_S = 0.5  # [s] shortest presliding segment
MIN_PLATEAU_SPEED = 2.5e-3  # [rad/s] slower steady motion is creep, not a plateau
MAX_SMOOTH_S = 0.25  # [s] longest smoothing window for noisy slow plateaus
GAP_FACTOR, GAP_MIN_S = 10.0, 0.02  # a sample interval beyond both ends every segment
CURV_TOL = 0.01  # relative curvature (centre to ends) a plateau may show: a peak's is larger
MAX_TRIMS = 3  # 10 % trims of a failing part's worse end before it is split in halves
SIGNIFICANCE = 2.0  # standard errors a slope/curvature may exceed the tolerance by (noise)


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
class Candidate:
    """A candidate plateau and the verdict on it; sample indices [start, stop).

    Attributes: start, stop; t0, t1: its times [s]; velocity: mean q̇ [rad/s]; accepted;
    reason: why it was rejected ("" when accepted).
    """

    start: int
    stop: int
    t0: float
    t1: float
    velocity: float
    accepted: bool
    reason: str = ""


@dataclass(frozen=True)
class PlateauScan:
    """The result of :func:`scan_plateaus`: accepted plateaus, every candidate, the noise.

    Attributes: plateaus; candidates (time order); noise: q̇ noise std [rad/s] (MAD);
    moving_s: time the joint moved faster than creep [s]; gaps: number of time gaps.
    """

    plateaus: list[Plateau]
    candidates: list[Candidate]
    noise: float
    moving_s: float
    gaps: int

    @property
    def coverage(self) -> float:
        """Fraction of the moving time spent in accepted plateaus' steady parts [-]."""
        steady = sum(c.t1 - c.t0 for c in self.candidates if c.accepted)
        return steady / self.moving_s if self.moving_s > 0 else 0.0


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


def time_average(t: np.ndarray, x: np.ndarray, width: float) -> np.ndarray:
    """Centred running mean of ``x`` over ``width`` [s] of time, with each sample's own
    interval (trapezoidal integral; the window shrinks at the ends). Shape of ``x``."""
    x = np.asarray(x, dtype=float)
    if width <= 0 or x.shape[0] < 2:
        return x.copy()
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (x[1:] + x[:-1]) * np.diff(t))])
    lo = np.maximum(t - width / 2, t[0])
    hi = np.minimum(t + width / 2, t[-1])
    span = hi - lo
    out = (np.interp(hi, t, integral) - np.interp(lo, t, integral)) / np.where(span > 0, span, 1.0)
    return np.where(span > 0, out, x)


def local_slope(t: np.ndarray, x: np.ndarray, half: float) -> np.ndarray:
    """Least-squares slope of ``x`` against ``t`` over ±``half`` [s] around each sample
    (per-sample times, irregular sampling fine); [x]/s, shape of ``x``."""
    t = np.asarray(t, float)
    x = np.asarray(x, float)
    tc = t - t[0]
    lo = np.searchsorted(t, t - half, side="left")
    hi = np.searchsorted(t, t + half, side="right")
    hi = np.maximum(hi, np.minimum(lo + 3, t.shape[0]))
    lo = np.minimum(lo, np.maximum(hi - 3, 0))

    def csum(a):
        return np.concatenate([[0.0], np.cumsum(a)])

    n = hi - lo
    st, sx, stt, stx = (c[hi] - c[lo] for c in (csum(tc), csum(x), csum(tc * tc), csum(tc * x)))
    den = n * stt - st * st
    return np.where(den > 0, (n * stx - st * sx) / np.where(den > 0, den, 1.0), 0.0)


def gap_pieces(t: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) of the parts of the log between time gaps (intervals longer than
    ``GAP_FACTOR`` × the median interval and longer than ``GAP_MIN_S``)."""
    dt = np.diff(t)
    limit = max(GAP_FACTOR * float(np.median(dt)), GAP_MIN_S)
    cuts = np.flatnonzero(dt > limit) + 1
    edges = np.concatenate([[0], cuts, [t.shape[0]]])
    return [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:]) if b > a]


def velocity_noise(dq: np.ndarray) -> float:
    """Robust estimate of the sample-to-sample velocity noise [rad/s]: the median absolute
    deviation of q̇ from its 11-sample moving average (quantised q̇ included)."""
    dev = np.abs(dq - moving_average(dq, 11))
    mad = float(np.median(dev))
    return 1.4826 * (mad if mad > 0 else float(np.mean(dev))) + 1e-12


_runs = true_runs  # [start, stop) pairs of the True runs of a boolean array


def find_plateaus(t: np.ndarray, q: np.ndarray, dq: np.ndarray) -> list[Plateau]:
    """Accepted constant-velocity plateaus of one joint, in time order (see :func:`scan_plateaus`).

    Args:
        t: times [s] (T,); q: positions [rad] (T,); dq: measured velocities [rad/s] (T,).
    """
    return scan_plateaus(t, q, dq).plateaus


def steadiness(t: np.ndarray, dq: np.ndarray, speed: float, noise: float) -> str:
    """"" when the raw velocity ``dq`` [rad/s] over times ``t`` [s] is constant within
    ``REL_TOL`` × ``speed`` (linear change) and ``CURV_TOL`` × ``speed`` (curvature) plus
    ``SIGNIFICANCE`` standard errors (``noise`` [rad/s] per sample), else the reason: a
    slope (ramp) or a curvature (peak, overshoot).

    A quadratic in Legendre form over the window, q̇ ≈ c0 + c1 x + c2 (3x² − 1)/2 with
    x ∈ [−1, 1]: the velocity changes by 2|c1| across the window (linear part) and by
    1.5|c2| between its centre and its ends (curvature)."""
    n = t.shape[0]
    x = 2 * (t - t[0]) / (t[-1] - t[0]) - 1
    A = np.column_stack([np.ones(n), x, 0.5 * (3 * x * x - 1)])
    c, *_ = np.linalg.lstsq(A, dq, rcond=None)
    cov = np.linalg.pinv(A.T @ A) * noise ** 2
    se1, se2 = np.sqrt(cov[1, 1]), np.sqrt(cov[2, 2])
    tol = REL_TOL * abs(speed)
    if 2 * abs(c[1]) > tol + SIGNIFICANCE * 2 * se1:
        return f"ramp: velocity changes by {200 * abs(c[1]) / abs(speed):.0f} % across it"
    if 1.5 * abs(c[2]) > CURV_TOL * abs(speed) + SIGNIFICANCE * 1.5 * se2:
        return f"peak/curvature: velocity bends by {150 * abs(c[2]) / abs(speed):.0f} % within it"
    return ""


TRANSITION_S = 0.5  # [s] faster than the top speed in this time: a transition between plateaus (a ramp)
SHARE_SMOOTH_S = 0.05  # [s] q̇ averaging for the steady share's q̈


def steady_share(t: np.ndarray, dq: np.ndarray, scan: PlateauScan) -> float:
    """The share of a joint's continuous motion spent in accepted plateaus [-]: steady time
    over steady time plus the time the joint moves (faster than 5 % of its top speed, 99th
    percentile of |q̇| averaged over ``SHARE_SMOOTH_S``, and 0.02 rad/s) outside every plateau
    and not in a transition (|q̈| below top speed / ``TRANSITION_S``). A plateau experiment is
    plateaus joined by ramps or rests (share near 1); continuous motion whose velocity peaks
    pass the flatness test one by one keeps moving between them (share well below 1)."""
    steady = sum(c.t1 - c.t0 for c in scan.candidates if c.accepted)
    if steady <= 0:
        return 0.0
    t = np.asarray(t, float)
    v = time_average(t, np.asarray(dq, float), SHARE_SMOOTH_S)
    top = float(np.percentile(np.abs(v), 99))
    a = np.gradient(v, t)
    inside = np.zeros(t.shape[0], bool)
    for p in scan.plateaus:
        inside[p.start:p.stop] = True
    between = (np.abs(v) > max(0.02, 0.05 * top)) & ~inside & (np.abs(a) <= top / TRANSITION_S)
    dts = np.diff(t, append=t[-1])
    pieces = np.zeros(t.shape[0], bool)  # intervals across a time gap do not count
    for lo, hi in gap_pieces(t):
        pieces[lo:hi - 1] = True
    return steady / (steady + float(np.sum(dts[between & pieces])))


def scan_plateaus(t: np.ndarray, q: np.ndarray, dq: np.ndarray) -> PlateauScan:
    """Candidate plateaus of one joint and the verdict on each (module docstring).

    Args:
        t: times [s] (T,); q: positions [rad] (T,); dq: measured velocities [rad/s] (T,).
    """
    t, q, dq = (np.asarray(a, dtype=float) for a in (t, q, dq))
    noise = velocity_noise(dq)
    pieces = gap_pieces(t)
    plateaus: list[Plateau] = []
    cands: list[Candidate] = []
    moving_s = 0.0
    for a, b in pieces:
        if b - a < 10:
            continue
        p, c, m = _scan_piece(t[a:b], q[a:b], dq[a:b], noise)
        plateaus += [Plateau(x.start + a, x.steady + a, x.stop + a, x.velocity) for x in p]
        cands += [Candidate(x.start + a, x.stop + a, x.t0, x.t1, x.velocity, x.accepted, x.reason) for x in c]
        moving_s += m
    return PlateauScan(plateaus, cands, noise, moving_s, len(pieces) - 1)


def _scan_piece(t, q, dq, noise):
    dt = float(np.median(np.diff(t)))
    rate_n = lambda seconds: max(int(round(seconds / dt)), 1)  # noqa: E731  samples in a duration
    v0 = time_average(t, dq, SMOOTH_S)
    floor0 = 4.0 * noise / np.sqrt(rate_n(SMOOTH_S)) + 1e-6
    # slow runs get a longer window: long enough that the smoothed noise is ≤ REL_TOL/4 of the
    # speed, within [SMOOTH_S, MAX_SMOOTH_S]; the speed is judged on the longest window
    v_long = time_average(t, dq, MAX_SMOOTH_S)
    need = (4.0 * noise / (REL_TOL * np.maximum(np.abs(v_long), 1e-9))) ** 2 * dt
    width = np.clip(need, SMOOTH_S, MAX_SMOOTH_S)
    v_slow = time_average(t, dq, MAX_SMOOTH_S / 2)
    v = np.where(width > SMOOTH_S * 1.5, np.where(width > MAX_SMOOTH_S * 0.75, v_long, v_slow), v0)
    n_w = np.maximum(np.round(width / dt), 1)
    floor = 4.0 * noise / np.sqrt(n_w) + 1e-6
    v_min = max(5.0 * 4.0 * noise / np.sqrt(rate_n(MAX_SMOOTH_S)), MIN_PLATEAU_SPEED, 5.0 * floor0 * 0)
    h = rate_n(SLOPE_S)
    tol = np.maximum(REL_TOL * np.abs(v), floor)
    ahead = np.concatenate([v[h:], np.full(h, np.nan)])
    behind = np.concatenate([np.full(h, np.nan), v[:-h]])
    moving = np.abs(v_long) >= v_min
    moving_s = float(np.sum(np.diff(t)[moving[1:]]))
    with np.errstate(invalid="ignore"):
        steady = (np.abs(ahead - v) <= tol) & (np.abs(v - behind) <= tol) & (np.abs(v) >= v_min)
    n_min = max(rate_n(MIN_STEADY_S), 10)
    found: list[tuple[int, int]] = []
    cands = []
    for a, b in _runs(steady):
        # the slope test lets a slow drift through; split until each part sits in one band
        stack = [(a, b, 0)]
        accepted_here = []
        first_reason = ""
        while stack:
            a0, b0, trims = stack.pop()
            if b0 - a0 < n_min or t[b0 - 1] - t[a0] < MIN_STEADY_S:
                first_reason = first_reason or f"too short (< {MIN_STEADY_S:g} s steady)"
                continue
            if np.any(np.sign(v[a0:b0]) != np.sign(v[a0])):
                first_reason = first_reason or "velocity changes sign"
                continue
            med = np.median(v[a0:b0])
            fl = float(np.median(floor[a0:b0]))
            inside = np.abs(v[a0:b0] - med) <= max(2 * REL_TOL * abs(med), 2 * fl)
            reason = "" if inside.mean() >= 0.98 else "velocity leaves the band"
            # on the short window too, within the band or the white noise's 3 sigma: an
            # oscillation (stick-slip) that the long window averages away is not a plateau
            inside0 = np.abs(v0[a0:b0] - med) <= max(2 * REL_TOL * abs(med), 0.75 * floor0)
            if not reason and inside0.mean() < 0.95:
                reason = "velocity oscillates beyond its noise (stick-slip?)"
            if not reason:
                reason = steadiness(t[a0:b0], dq[a0:b0], med, noise)
            if not reason:
                accepted_here.append((a0, b0))
                continue
            first_reason = first_reason or reason
            if trims < MAX_TRIMS:
                # a transition at one end (start transient, onset of the next ramp): trim 10 %
                # from the end that deviates more from the median, before splitting
                k = max((b0 - a0) // 10, 1)
                head = abs(np.mean(v[a0:a0 + k]) - med)
                tail = abs(np.mean(v[b0 - k:b0]) - med)
                stack.append((a0 + k, b0, trims + 1) if head > tail else (a0, b0 - k, trims + 1))
            else:
                mid = (a0 + b0) // 2
                stack.extend([(mid, b0, 0), (a0, mid, 0)])
        found += accepted_here
        if not accepted_here:
            vel = float((q[b - 1] - q[a]) / (t[b - 1] - t[a])) if b - a > 1 else float(v[a])
            cands.append(Candidate(int(a), int(b), float(t[a]), float(t[b - 1]), vel, False, first_reason))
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
        cands.append(Candidate(int(a), int(b), float(t[a]), float(t[b - 1]), vel, True))
        prev_stop = b
    cands.sort(key=lambda c: c.start)
    return plateaus, _merge_rejected(cands, t, SLOPE_S), moving_s


def _merge_rejected(cands: list[Candidate], t: np.ndarray, gap_s: float) -> list[Candidate]:
    """Join runs of rejected candidates less than ``gap_s`` [s] apart (the fragments of one
    transient) into one, keeping the reason of the longest fragment."""
    out: list[Candidate] = []
    longest = 0.0
    for c in cands:
        prev = out[-1] if out else None
        if prev is not None and not c.accepted and not prev.accepted and c.t0 - prev.t1 < gap_s:
            n_prev, n_c = prev.stop - prev.start, c.stop - c.start
            reason = c.reason if (c.t1 - c.t0) > longest else prev.reason
            longest = max(longest, c.t1 - c.t0)
            vel = (prev.velocity * n_prev + c.velocity * n_c) / max(n_prev + n_c, 1)
            out[-1] = Candidate(prev.start, c.stop, prev.t0, c.t1, float(vel), False, reason)
        else:
            out.append(c)
            longest = c.t1 - c.t0
    return out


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
    v = time_average(t, dq, SMOOTH_S)
    floor = 4.0 * velocity_noise(dq) / np.sqrt(w)
    still = np.abs(v) < max(STILL_SPEED, 2 * floor)
    for p in exclude:
        still[p.start:p.stop] = False
    # "changing": the 0.1 s-smoothed friction moves by > 5 % of breakaway within ±0.25 s
    fs = time_average(t, friction, 0.1)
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
