"""A circle-tracking scenario from outside the bcfe package: this file is all it takes.

The TCP traces a circle of ``--radius`` [m] in the vertical y–z plane in front of the
robot, tool pointing down, one turn in ``--period`` [s] with minimum-jerk timing of the
angle (the TCP starts and stops at the top of the circle at rest). Runs: nric and bounded
α = 15. Importing the module registers it; `bcfe run --scenario circle --radius 0.03`
then runs it, and `bcfe run --help` lists its options (tests/test_scenario_circle.py).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bcfe_tools.dynamics import RigidBody
from bcfe_tools.errors import RunError
from bcfe_tools.scenarios import Check, Scenario, Setup, option, register
from bcfe_tools.scenarios.ik import start_configuration
from bcfe_tools.scenarios.path import PathSample
from bcfe_tools.scenarios.tool_axis import held_rotation, tool_axis
from bcfe_tools.scenarios.trace import bounded_run, nric_run

#: centre of the circle [m] (inside the paper's rectangle on the Indy7) and the IK seed of
#: the elbow-up, wrist-down branch; the held rotation points the arm's tool axis down
CENTRE = (0.50, 0.0, 0.41)
IK_SEED = (0.0, -0.3, -1.5, 0.0, -1.3, 0.0)


@dataclass(frozen=True)
class CircleOptions:
    """The circle's radius [m] and the time of one turn [s]."""

    radius: float = option(0.05, "Radius of the circle in m (default 0.05).")
    period: float = option(8.0, "Time of one turn in s (default 8).")


@dataclass(frozen=True)
class CirclePath:
    """One turn around ``centre`` (3,) [m] of ``radius`` [m] in the y–z plane, starting at
    the top after ``t_start`` [s] at rest; θ(t) = 2π s(τ), s the quintic minimum-jerk blend,
    τ = (t − t_start) / period. p = c + r (sin θ ŷ + cos θ ẑ)."""

    centre: np.ndarray
    radius: float
    period: float
    t_start: float = 0.5

    @property
    def t_end(self) -> float:
        return self.t_start + self.period

    def sample_grid(self, t: np.ndarray) -> PathSample:
        t = np.asarray(t, dtype=float)
        tau = np.clip((t - self.t_start) / self.period, 0.0, 1.0)
        moving = (tau > 0.0) & (tau < 1.0)
        t2 = tau * tau
        th = 2 * np.pi * t2 * tau * (10.0 - 15.0 * tau + 6.0 * t2)
        dth = np.where(moving, 2 * np.pi * 30.0 * t2 * (1.0 - 2.0 * tau + t2) / self.period, 0.0)
        ddth = np.where(moving, 2 * np.pi * 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2) / self.period ** 2, 0.0)
        out_ = np.c_[np.zeros_like(th), np.sin(th), np.cos(th)]  # radial unit vector
        along = np.c_[np.zeros_like(th), np.cos(th), -np.sin(th)]  # d(out_)/dθ
        r = self.radius
        p = np.asarray(self.centre) + r * out_
        v = r * dth[:, None] * along
        a = r * ddth[:, None] * along - r * (dth ** 2)[:, None] * out_
        return PathSample(p, v, a)

    def sample(self, t: float) -> PathSample:
        g = self.sample_grid(np.array([t]))
        return PathSample(g.p[0], g.v[0], g.a[0])

    def sample_many(self, t: np.ndarray) -> np.ndarray:
        return self.sample_grid(t).p

    def describe(self) -> dict:
        return {"centre_m": list(map(float, self.centre)), "radius_m": float(self.radius),
                "period_s": float(self.period)}


@register
class Circle(Scenario):
    """Tracking a circle in free space; lasts until 0.5 s after the turn."""

    name = "circle"
    summary = "tracking: a circle in free space"
    Options = CircleOptions

    def check_options(self, robot, options: CircleOptions, given: set[str]) -> CircleOptions:
        if not 0.005 <= options.radius <= 0.08:
            raise RunError(f"--radius must be in [0.005, 0.08] m, got {options.radius}")
        if not 1.0 <= options.period <= 60.0:
            raise RunError(f"--period must be in [1, 60] s, got {options.period}")
        if robot.n < 6:
            raise RunError(f"{robot.path}: the circle needs an arm with at least 6 joints, got {robot.n}")
        return options

    def setup(self, robot, options: CircleOptions) -> Setup:
        path = CirclePath(np.array(CENTRE), options.radius, options.period)
        body = RigidBody(robot)
        R = held_rotation(tool_axis(body).axis)  # the tool's approach axis down (diag(-1, 1, -1) on the Indy7)
        start = start_configuration(body, path.sample_many(np.linspace(0.0, path.t_end, 200)), R, np.array(IK_SEED))
        return Setup(self.name, path, R, start, duration=path.t_end + 0.5)

    def runs(self):
        return [nric_run(self.name), bounded_run(self.name, 15.0)]

    def expectations(self, entries: list[dict], fitted_is_constant: bool = False) -> list[Check]:
        rms = {e["run"]: e["rms_position_error_m"] for e in entries}
        if "nric" not in rms:
            return []
        return [Check("circle_nric_tracks", "RMS(nric) <= 1 mm", f"{rms['nric'] * 1e3:.3f} mm", rms["nric"] <= 1e-3)]
