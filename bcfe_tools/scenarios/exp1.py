"""Exp1 of the paper (Section IV, Fig. 6): tracking the rectangle in free space.

Runs: none, ff, bounded α ∈ {5, 10, 15, 30}, bounded with the config's fitted f(q̇), nric.
Figure: Fig-6 (paths and position error of every run). Expectations: the RMS error falls
as α grows, α = 15 is within 1.5× of nric and below 0.25× of none, the fitted bound tracks
at least as well as the best constant α.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from bcfe_tools.scenarios import rectangle as rect
from bcfe_tools.scenarios.base import Check, Scenario, Setup
from bcfe_tools.scenarios.registry import register
from bcfe_tools.scenarios.trace import RunSpec, Trace, bounded_run, ff_run, fitted_run, none_run, nric_run

ALPHAS = (5.0, 10.0, 15.0, 30.0)


def _ratio(a: float, b: float, fmt: str = ".2f") -> str:
    return f"{a / b:{fmt}}" if b else "n/a (zero reference)"


@register
class Exp1(Scenario):
    """The rectangle in free space; lasts until 1.5 s after it closes (16 s)."""

    name = "exp1"
    summary = "tracking: the rectangle in free space"
    Options = rect.RectangleOptions
    study_objectives = {"tracking_rms_m": "rms_position_error_m"}

    def check_options(self, robot, options: rect.RectangleOptions, given: set[str]) -> rect.RectangleOptions:
        options = rect.check_speed(options)
        rect.check_arm(robot)
        return options

    def setup(self, robot, options: rect.RectangleOptions) -> Setup:
        pl = rect.placement(robot, options.speed, options.tool_axis)
        return Setup(self.name, pl.path, pl.rotation.copy(), pl.start, duration=pl.path.t_end + 1.5)

    def runs(self) -> list[RunSpec]:
        n = self.name
        return [none_run(n), ff_run(n), *(bounded_run(n, a) for a in ALPHAS), fitted_run(n), nric_run(n)]

    def figures(self, setup: Setup, traces: list[Trace], ideal: Trace, out_dir: Path,
                bands: dict | None = None) -> list[Path]:
        from bcfe_tools.scenarios import figures

        if not traces:
            return []
        return [figures.fig6(setup, traces, ideal, out_dir / "fig6_exp1.png", width_axis=rect.WIDTH_AXIS,
                             bands=bands)]

    def expectations(self, entries: list[dict], fitted_is_constant: bool = False) -> list[Check]:
        note = " (the config's f is constant)" if fitted_is_constant else ""
        out: list[Check] = []
        rms = {e["run"]: e["rms_position_error_m"] for e in entries}
        alphas = sorted((e["alpha"], e["run"]) for e in entries if e["mode"] == "bounded" and e["alpha"] is not None)
        if len(alphas) >= 2:
            vals = [rms[r] for _, r in alphas]
            out.append(Check("exp1_rms_falls_with_alpha", "RMS error falls as alpha grows",
                             ", ".join(f"a={a:g}: {rms[r] * 1e3:.3f} mm" for a, r in alphas),
                             all(b < a for a, b in zip(vals, vals[1:]))))
        a15, nric, none = rms.get("bounded-a15"), rms.get("nric"), rms.get("none")
        if a15 is not None and nric is not None:
            out.append(Check("exp1_a15_vs_nric", "RMS(alpha=15) <= 1.5 x RMS(nric)",
                             f"ratio {_ratio(a15, nric)}", a15 <= 1.5 * nric))
        if a15 is not None and none is not None:
            out.append(Check("exp1_a15_vs_none", "RMS(alpha=15) <= 0.25 x RMS(none)",
                             f"ratio {_ratio(a15, none, '.3f')}", a15 <= 0.25 * none))
        fit = rms.get("bounded-fitted")
        if fit is not None and alphas:
            best_a, best_r = min(alphas, key=lambda ar: rms[ar[1]])
            out.append(Check("fitted_tracking", "fitted f(dq) RMS <= best constant alpha's (exp1)",
                             f"{fit * 1e3:.3f} mm vs a={best_a:g}: {rms[best_r] * 1e3:.3f} mm{note}",
                             fit <= rms[best_r]))
        return out
