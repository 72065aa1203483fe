"""Exp2 of the paper (Section IV, Fig. 7): the rectangle against a plate, then a push.

A 10 mm acrylic-like plate under the first part of the lower edge makes the desired path go
``plate_intrusion`` (20 mm) into it (−z); after the rectangle, at the final pose, a
human-like push (57 N sideways and down, 2 s with 0.2 s ramps; ``push_force``,
``push_duration``, ``push_ramp``) acts on the TCP and is released.
Runs: bounded α = 15, bounded with the config's fitted f(q̇), nric. Figures: one Fig-7 per
run. Expectations: α = 15 presses the plate with ≤ 0.3× nric's peak force, yields ≥ 3× as
far to the push and returns within 2 mm; the fitted bound is as compliant as α = 15 and is
back within 2 mm 0.3 s after the release (``metrics.RETURN_WITHIN_S``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from bcfe_tools.dynamics import RigidBody
from bcfe_tools.plant.scene import Push
from bcfe_tools.scenarios import rectangle as rect
from bcfe_tools.errors import RunError
from bcfe_tools.scenarios.base import Check, Scenario, Setup, option
from bcfe_tools.scenarios.metrics import RETURN_WITHIN_S
from bcfe_tools.scenarios.registry import register
from bcfe_tools.scenarios.trace import RunSpec, Trace, bounded_run, fitted_run, nric_run

ALPHAS = (15.0,)
MAX_PUSH_N = 1000.0  # [N] per world axis
MAX_PUSH_S = 60.0  # [s]


@dataclass(frozen=True)
class Exp2Options(rect.RectangleOptions):
    """The rectangle's speed, and the plate and the push: how far the path runs into the plate
    [m], peak push force (3,) [N] (world x y z), push length including its two ramps [s] and
    the rise (and fall) time of each ramp [s]."""

    plate_intrusion: float = option(rect.PLATE_INTRUSION, "How far the desired path runs into the plate, in m "
                                                          "(default 0.02).")
    push_force: tuple[float, float, float] = option((0.0, 40.0, -40.0), "Peak push force at the TCP, world x y z in "
                                                    "N (default 0 40 -40, scaled down to the arm's payload class).")
    push_duration: float = option(2.0, "Push length incl. ramps in s (default 2).")
    push_ramp: float = option(0.2, "Rise and fall time of the push in s (default 0.2; `bcfe tune` pushes with "
                                   "--push-ramp 2 --push-duration 4).")


def _get(entries, run, key):
    for e in entries:
        if e["run"] == run:
            v = e.get(key)
            return None if v is None or (isinstance(v, float) and math.isnan(v)) else v
    return None


@register
class Exp2(Scenario):
    """The rectangle with a plate under its lower edge, then a push at the final pose.

    The plate spans y ∈ [−0.20, −0.02] m under the lower edge (corner included) with its top
    ``plate_intrusion`` [m] above the lowest point of the tool (:func:`rect.tool_lowest_point`)
    at the lower corner; the push starts 1 s after the rectangle closes and is followed by
    3 s of recovery.
    """

    name = "exp2"
    summary = "compliance: plate contact along the lower edge, then a push"

    Options = Exp2Options
    study_objectives = {"peak_plate_force_n": "peak_plate_force_n", "free_rms_m": "rms_position_error_free_m",
                        "push_force_10mm_n": "push_force_10mm_n", "push_force_10mm_censored": "push_force_10mm_censored"}
    # the study reads the force for 10 mm off a slow, nearly quasi-static ramp (docs/tune.md)
    study_options = {"push_force": (0.0, 80.0, -80.0), "push_duration": 4.0, "push_ramp": 2.0}
    # ... and the return after `bcfe run`'s own push (the slow 113 N push leaves every bound, nric too,
    # a few mm off at the end of the run: the return is a property of the push, docs/tune.md)
    study_probe_objectives = {"return_time_s": "return_time_s"}

    def check_options(self, robot, options: Exp2Options, given: set[str]) -> Exp2Options:
        o = options
        if "push_force" not in given:  # scaled to the arm's payload class (1 on the Indy7)
            o = replace(o, push_force=tuple(float(f) * rect.force_scale(robot) for f in o.push_force))
        o = rect.check_speed(o)
        if not (0.0 <= o.plate_intrusion <= 0.1):
            raise RunError(f"--plate-intrusion must be in [0, 0.1] m, got {o.plate_intrusion}")
        if not (0.01 <= o.push_ramp <= MAX_PUSH_S / 2):
            raise RunError(f"--push-ramp must be in [0.01, {MAX_PUSH_S / 2:g}] s, got {o.push_ramp}")
        if not (2.0 * o.push_ramp <= o.push_duration <= MAX_PUSH_S):
            raise RunError(f"--push-duration must be in [{2.0 * o.push_ramp:g}, {MAX_PUSH_S:g}] s (two "
                           f"{o.push_ramp:g} s ramps; equal to two ramps: a triangle), got {o.push_duration}")
        if len(tuple(o.push_force)) != 3 or not np.all(np.abs(np.asarray(o.push_force, dtype=float)) <= MAX_PUSH_N):
            raise RunError(f"--push-force must be three finite numbers within ±{MAX_PUSH_N:g} N (world x y z), "
                           f"got {o.push_force}")
        rect.check_arm(robot)
        return replace(o, push_force=tuple(map(float, o.push_force)))

    def setup(self, robot, o: Exp2Options) -> Setup:
        pl = rect.placement(robot, o.speed, o.tool_axis)
        path, start, R = pl.path, pl.start, pl.rotation.copy()
        # the paper's plate, moved and scaled with the rectangle
        plate = rect.plate_for(robot, RigidBody(robot), path, start.q0, pl.scale, o.plate_intrusion, R)
        push = Push(t_start=path.t_end + 1.0, duration=o.push_duration, force=np.array(o.push_force),
                    ramp=o.push_ramp)
        return Setup(self.name, path, R, start, duration=push.t_release + 3.0, plate=plate, push=push)

    def runs(self) -> list[RunSpec]:
        n = self.name
        return [*(bounded_run(n, a) for a in ALPHAS), fitted_run(n), nric_run(n)]

    def metrics(self, setup: Setup, trace: Trace, ideal: Trace) -> dict:
        from bcfe_tools.scenarios.report import interaction_metrics

        return interaction_metrics(setup, trace, ideal)

    def figures(self, setup: Setup, traces: list[Trace], ideal: Trace, out_dir: Path,
                bands: dict | None = None) -> list[Path]:
        from bcfe_tools.scenarios import figures

        bands = bands or {}
        return [figures.fig7(setup, tr, out_dir / f"fig7_exp2_{tr.spec.label}.png", band=bands.get(tr.spec.label))
                for tr in traces]

    def expectations(self, entries: list[dict], fitted_is_constant: bool = False) -> list[Check]:
        note = " (the config's f is constant)" if fitted_is_constant else ""
        out: list[Check] = []
        pk15, pkn = _get(entries, "bounded-a15", "peak_plate_force_n"), _get(entries, "nric", "peak_plate_force_n")
        if pk15 is not None and pkn:
            out.append(Check("exp2_plate_force", "peak plate force(alpha=15) <= 0.3 x nric's",
                             f"{pk15:.1f} N vs {pkn:.1f} N, ratio {pk15 / pkn:.2f}", pk15 <= 0.3 * pkn))
        d15, dn = _get(entries, "bounded-a15", "push_displacement_m"), _get(entries, "nric", "push_displacement_m")
        if d15 is not None and dn:
            out.append(Check("exp2_push_yield", "push displacement(alpha=15) >= 3 x nric's",
                             f"{d15 * 1e3:.2f} mm vs {dn * 1e3:.2f} mm, ratio {d15 / dn:.1f}", d15 >= 3.0 * dn))
        if d15 is not None:
            rt = _get(entries, "bounded-a15", "return_time_s")
            out.append(Check("exp2_a15_returns", "alpha=15 returns within 2 mm after release",
                             "never" if rt is None else f"after {rt:.2f} s", rt is not None))
        if _get(entries, "bounded-fitted", "push_displacement_m") is not None:
            rt = _get(entries, "bounded-fitted", "return_time_s")
            out.append(Check("fitted_returns", f"fitted f(dq) returns within 2 mm after release in <= {RETURN_WITHIN_S:g} s",
                             f"never{note}" if rt is None else f"after {rt:.2f} s{note}",
                             rt is not None and rt <= RETURN_WITHIN_S))
        pkf = _get(entries, "bounded-fitted", "peak_plate_force_n")
        if pkf is not None and pk15 is not None:
            out.append(Check("fitted_compliance", "fitted f(dq) peak plate force <= alpha=15's (exp2)",
                             f"{pkf:.1f} N vs {pk15:.1f} N{note}", pkf <= pk15))
        return out
