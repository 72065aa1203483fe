"""Scenario metrics: tracking against the ideal motion, plate force, push compliance.

All functions are pure: arrays in, numbers out, SI units. The ideal motion is the same
nominal controller on the friction-free plant with perfect sensors (``Plant(..., ideal=True)``),
sampled on the same time grid as the run.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from bcfe_tools.masks import true_runs

#: A sample counts as in contact with the plate above this normal force [N].
CONTACT_THRESHOLD_N = 1.0
#: Return tolerance after a push is released [m] (docs/scenarios.md).
RETURN_TOLERANCE_M = 2e-3
#: Time [s] after a push's release within which a bounded controller is expected to be back
#: within RETURN_TOLERANCE_M (Exp2's fitted-bound expectation, `bcfe tune`'s default requirement).
RETURN_WITHIN_S = 0.3


def position_error(p: np.ndarray, p_ideal: np.ndarray) -> np.ndarray:
    """Euclidean TCP position error [m] per sample; p, p_ideal (T, 3) [m] → (T,)."""
    return np.linalg.norm(np.asarray(p) - np.asarray(p_ideal), axis=1)


def orientation_error(R: np.ndarray, R_ideal: np.ndarray) -> np.ndarray:
    """Rotation angle [rad] of R_idealᵀ R per sample; (T, 3, 3) each → (T,).

    Uses ‖R − R_ideal‖_F = 2√2 sin(θ/2), accurate for small angles (unlike arccos of the trace).
    """
    d = np.linalg.norm((np.asarray(R) - np.asarray(R_ideal)).reshape(len(R), 9), axis=1)
    return 2.0 * np.arcsin(np.clip(d / (2.0 * math.sqrt(2.0)), 0.0, 1.0))


def rms(x: np.ndarray) -> float:
    """Root mean square of a 1-D array (0 for an empty one)."""
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x))) if x.size else 0.0


def intervals(mask: np.ndarray, t: np.ndarray, merge_gap: float = 0.0) -> list[tuple[float, float]]:
    """Maximal runs of True in ``mask`` as (t_first, t_last) pairs [s]; runs separated by
    less than ``merge_gap`` [s] are merged (a tool sliding on a plate loses contact for a
    millisecond or two at a time)."""
    runs = true_runs(mask)
    if not runs:
        return []
    out = [(float(t[runs[0][0]]), float(t[runs[0][1] - 1]))]
    for a, stop in runs[1:]:
        b = stop - 1
        if t[a] - out[-1][1] < merge_gap:
            out[-1] = (out[-1][0], float(t[b]))
        else:
            out.append((float(t[a]), float(t[b])))
    return out


class TrackingMetrics(NamedTuple):
    """rms/max TCP position error [m] and rms orientation error [rad] against the ideal motion."""

    rms_position_error_m: float
    max_position_error_m: float
    rms_orientation_error_rad: float


def tracking_metrics(p, R, p_ideal, R_ideal, mask: np.ndarray | None = None) -> TrackingMetrics:
    """Tracking errors over the samples selected by ``mask`` (all when None)."""
    e = position_error(p, p_ideal)
    o = orientation_error(R, R_ideal)
    if mask is not None:
        e, o = e[mask], o[mask]
    return TrackingMetrics(rms(e), float(e.max()) if e.size else 0.0, rms(o))


class PlateMetrics(NamedTuple):
    """Peak and mean normal plate force [N] (mean over the contact samples only) and the
    total contact time [s]; both forces are 0 when the TCP never touched the plate."""

    peak_plate_force_n: float
    mean_plate_force_n: float
    contact_time_s: float


def plate_metrics(force: np.ndarray, dt: float, threshold: float = CONTACT_THRESHOLD_N) -> PlateMetrics:
    """Plate-force metrics from the normal-force history [N] sampled every dt [s]."""
    f = np.asarray(force, dtype=float)
    contact = f > threshold
    if not contact.any():
        return PlateMetrics(float(f.max(initial=0.0)), 0.0, 0.0)
    return PlateMetrics(float(f.max()), float(f[contact].mean()), float(contact.sum() * dt))


class PushMetrics(NamedTuple):
    """Push response.

    push_displacement_m: largest TCP distance [m] from its position at push onset while the
    push acts (how far the push moves it). return_time_s: time [s] from release until the
    TCP is within ``tolerance`` of the ideal motion and stays there to the end of the run
    (0 if it never left; None if it never returns). final_offset_m: distance [m] to the
    ideal motion at the end of the run.

    The return is measured against the ideal motion, not the onset position, because the
    TCP need not be at rest on its target when the push begins (after the plate, NRIC's
    integral of eq. (3) unwinds over seconds).
    """

    push_displacement_m: float
    return_time_s: float | None
    final_offset_m: float


def push_metrics(t: np.ndarray, p: np.ndarray, p_ideal: np.ndarray, t_on: float, t_release: float,
                 tolerance: float = RETURN_TOLERANCE_M) -> PushMetrics:
    """Displacement under a push acting on [t_on, t_release] [s] and the return after it;
    t (T,) [s], p and p_ideal (T, 3) [m]."""
    t = np.asarray(t, dtype=float)
    p = np.asarray(p, dtype=float)
    k_on = int(np.searchsorted(t, t_on))
    if k_on >= len(t):
        raise ValueError(f"push onset {t_on} s is after the end of the run ({t[-1]:.3f} s)")
    during = (t >= t_on) & (t <= t_release)
    disp = float(np.linalg.norm(p[during] - p[k_on], axis=1).max())
    e = position_error(p, p_ideal)
    after = t > t_release
    if not after.any():
        return PushMetrics(disp, None, float(e[-1]))
    outside = after & (e > tolerance)
    if not outside.any():
        ret = 0.0
    elif outside[-1]:
        ret = None
    else:
        ret = float(t[np.flatnonzero(outside)[-1] + 1] - t_release)
    return PushMetrics(disp, ret, float(e[-1]))


#: Displacement [m] at which the push-yield force is read (`push_force_10mm_n`).
PUSH_YIELD_M = 0.010


class PushYield(NamedTuple):
    """push_force_10mm_n: the push force [N] at the moment the TCP had moved ``PUSH_YIELD_M``
    (relative to the ideal motion, from where it was at push onset) on the push's rising
    ramp. push_force_10mm_censored: True when that did not happen on the ramp; the force is
    then the push's peak, a lower bound of the force needed (the TCP may still have moved
    10 mm later, at the held peak, as it does under a short ramp)."""

    push_force_10mm_n: float
    push_force_10mm_censored: bool


def push_yield(t: np.ndarray, p: np.ndarray, p_ideal: np.ndarray, t_on: float, ramp: float, peak_n: float,
               displacement: float = PUSH_YIELD_M) -> PushYield:
    """The push-yield force: the push force [N] when |e(t) − e(t_on)| first reaches
    ``displacement`` [m] on the rising ramp [t_on, t_on + ramp] [s] of a push of peak
    magnitude ``peak_n`` [N], e = p − p_ideal; t (T,) [s], p and p_ideal (T, 3) [m].

    Read off a slow ramp (e.g. `bcfe run --push-ramp 2 --push-duration 4`, what `bcfe tune`
    uses) this is the quasi-static force that displaces the TCP by 10 mm; off the default
    0.2 s ramp it is mostly censored at the peak.
    """
    t = np.asarray(t, dtype=float)
    e = np.asarray(p, dtype=float) - np.asarray(p_ideal, dtype=float)
    k_on = int(np.searchsorted(t, t_on))
    rise = (t >= t_on) & (t <= t_on + ramp)
    if k_on >= len(t) or not rise.any():
        return PushYield(float(peak_n), True)
    d = np.linalg.norm(e - e[k_on], axis=1)
    hit = np.flatnonzero(rise & (d >= displacement))
    if hit.size == 0:
        return PushYield(float(peak_n), True)
    frac = (t[hit[0]] - t_on) / ramp if ramp > 0 else 1.0
    return PushYield(float(peak_n) * min(1.0, float(frac)), False)
