"""The study's objectives, per run and as statistics over seeds.

Per run (SI units):

- exp1 ``tracking_rms_m`` — RMS TCP position error to the ideal motion (the paper's Exp1).
- exp2 ``peak_plate_force_n`` — peak normal force on the plate; ``free_rms_m`` — RMS error
  to the ideal motion away from the plate and the push; ``push_force_10mm_n`` — the push
  force [N] at which the TCP has moved 10 mm (relative to the ideal motion, from where it
  was at push onset) on the push's rising ramp; when it never moves 10 mm, the peak force
  with ``push_force_10mm_censored`` True (the true value is larger).

Over seeds: the median, and the range [min, max] as its interval — a distribution-free
confidence interval for the median with confidence 1 − 2·0.5^n for n seeds (50 % for 2,
75 % for 3, 94 % for 5).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

#: Displacement [m] the push force is measured at.
PUSH_DISPLACEMENT_M = 0.010

#: Objective key -> (scenario it comes from, label, display scale, display unit).
OBJECTIVES = {
    "tracking_rms_m": ("exp1", "Exp1 RMS error", 1e3, "mm"),
    "peak_plate_force_n": ("exp2", "Exp2 peak plate force", 1.0, "N"),
    "push_force_10mm_n": ("exp2", "push force for 10 mm", 1.0, "N"),
    "free_rms_m": ("exp2", "Exp2 free-motion RMS", 1e3, "mm"),
}


class PushYield(NamedTuple):
    """Force [N] at which the TCP had moved ``PUSH_DISPLACEMENT_M``, and whether that never
    happened on the rising ramp (censored: the force is the push's peak, a lower bound)."""

    force_n: float
    censored: bool


def push_yield_force(t: np.ndarray, p: np.ndarray, p_ideal: np.ndarray, push,
                     displacement: float = PUSH_DISPLACEMENT_M) -> PushYield:
    """The push force [N] when |e(t) − e(t_on)| first reaches ``displacement`` [m], e = p − p_ideal,
    on the rising ramp [t_on, t_on + ramp] of ``push`` (a ``PushSpec``); t (T,), p (T, 3) [m]."""
    t = np.asarray(t, dtype=float)
    e = np.asarray(p, dtype=float) - np.asarray(p_ideal, dtype=float)
    peak = float(np.linalg.norm(push.force))
    k_on = int(np.searchsorted(t, push.t_start))
    rise = (t >= push.t_start) & (t <= push.t_start + push.ramp)
    if k_on >= len(t) or not rise.any():
        return PushYield(peak, True)
    d = np.linalg.norm(e - e[k_on], axis=1)
    hit = np.flatnonzero(rise & (d >= displacement))
    if hit.size == 0:
        return PushYield(peak, True)
    frac = (t[hit[0]] - push.t_start) / push.ramp if push.ramp > 0 else 1.0
    return PushYield(peak * min(1.0, frac), False)


def run_objectives(scenario, trace, ideal, metrics: dict) -> dict:
    """The objectives of one run from its scenario, trace, ideal trace and ``run_metrics`` entry."""
    if scenario.name == "exp1":
        return {"tracking_rms_m": metrics["rms_position_error_m"], "fault_ticks": metrics["fault_ticks"]}
    T = min(len(trace.t), len(ideal.t))
    y = push_yield_force(trace.t[:T], trace.p[:T], ideal.p[:T], scenario.push)
    return {"peak_plate_force_n": metrics["peak_plate_force_n"], "free_rms_m": metrics["rms_position_error_free_m"],
            "push_force_10mm_n": y.force_n, "push_force_10mm_censored": y.censored,
            "fault_ticks": metrics["fault_ticks"]}


class SeedStat(NamedTuple):
    """Median over seeds and its interval [lo, hi] (the range over seeds); n seeds."""

    median: float
    lo: float
    hi: float
    n: int


def over_seeds(values) -> SeedStat:
    """Median and range of one objective's values over seeds."""
    v = np.asarray([float(x) for x in values], dtype=float)
    return SeedStat(float(np.median(v)), float(v.min()), float(v.max()), int(v.size))


def interval_confidence(n: int) -> float:
    """Confidence that [min, max] of n seeds holds the median of the seed distribution."""
    return 1.0 - 2.0 * 0.5 ** n if n >= 1 else 0.0
