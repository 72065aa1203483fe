"""The study's objectives, per run and as statistics over seeds.

Per run (SI units):

- ``tracking_rms_m`` — RMS TCP position error to the ideal motion (the paper's tracking experiment).
- ``peak_plate_force_n`` (the contact experiment) — peak normal force on the plate; ``free_rms_m`` — RMS error
  to the ideal motion away from the plate and the push; ``push_force_10mm_n`` — the push
  force [N] at which the TCP has moved 10 mm (relative to the ideal motion, from where it
  was at push onset) on the push's rising ramp; when it never moves 10 mm, the peak force
  with ``push_force_10mm_censored`` True (the true value is larger); ``return_time_s`` — the
  time [s] from the push's release until the TCP is back within 2 mm of the ideal motion for
  good (None: never), a requirement rather than an objective (:func:`worst_return`). All are
  `bcfe run`'s metrics of the same run (:func:`bcfe_tools.scenarios.metrics.push_yield` for the push).

Over the runs of a candidate (seeds × variations): the median, and the range [min, max] as
its interval. Over seeds alone that range is a distribution-free confidence interval for the
median with confidence 1 − 2·0.5^n for n seeds (50 % for 2, 75 % for 3, 94 % for 5); over
variations it is the spread of the objective over the conditions (the worst case is its top).
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from bcfe_tools.scenarios.metrics import RETURN_WITHIN_S

#: Default return requirement [s]: a candidate is choosable (and on the front) only when, in every
#: run, the TCP is back within 2 mm of the ideal motion this long after the push's release.
MAX_RETURN_S = RETURN_WITHIN_S

#: Objective key -> (label, display scale, display unit). Which scenario measures an
#: objective is the scenario's own declaration (``Scenario.study_objectives``,
#: :func:`bcfe_tools.studies.adapter.objective_sources`).
OBJECTIVES = {
    "tracking_rms_m": ("tracking RMS error", 1e3, "mm"),
    "peak_plate_force_n": ("peak plate force", 1.0, "N"),
    "push_force_10mm_n": ("push force for 10 mm", 1.0, "N"),
    "free_rms_m": ("free-motion RMS error", 1e3, "mm"),
}
#: What each per-run value is (:mod:`.cache` checks a cached result by it): the objectives are
#: numbers (None: undefined), ``push_force_10mm_censored`` a flag, ``return_time_s`` a number
#: (None: the arm never came back).
KINDS = {**{key: "number" for key in OBJECTIVES}, "push_force_10mm_censored": "flag", "return_time_s": "number"}


def run_objectives(setup, trace, ideal, metrics: dict, probe: bool = False) -> dict:
    """The objectives of one run (``setup``: its scenario's Setup) from its ``run_metrics``
    entry (`bcfe run`'s metrics of the same run), as the scenario names them
    (``Scenario.study_objectives``: objective -> metric key;
    the tracking scenario's ``rms_position_error_m``, the contact scenario's
    ``peak_plate_force_n``, ``rms_position_error_free_m``, ``push_force_10mm_n`` and its
    censored flag; with ``probe``, the scenario's ``study_probe_objectives``: Exp2's
    ``return_time_s``), and the run's fault ticks."""
    from bcfe_tools.scenarios.registry import get_scenario

    out = {key: bool(metrics[m]) if KINDS[key] == "flag" else metrics[m]
           for key, m in get_scenario(setup.name).study_measures(probe).items()}
    out["fault_ticks"] = metrics["fault_ticks"]
    return out


class SeedStat(NamedTuple):
    """Median over runs (seeds, and variations if any) and its interval [lo, hi] (their range); n runs."""

    median: float
    lo: float
    hi: float
    n: int


def over_seeds(values) -> SeedStat:
    """Median and range of one objective's values over seeds (and variations)."""
    v = np.asarray([float(x) for x in values], dtype=float)
    return SeedStat(float(np.median(v)), float(v.min()), float(v.max()), int(v.size))


def interval_confidence(n: int) -> float:
    """Confidence that [min, max] of n seeds holds the median of the seed distribution."""
    return 1.0 - 2.0 * 0.5 ** n if n >= 1 else 0.0


def worst_return(values) -> float:
    """The latest return after the push [s] over runs (their ``return_time_s``); inf when some
    run never came back within the tolerance."""
    v = [math.inf if x is None else float(x) for x in values]
    return max(v) if v else math.inf
