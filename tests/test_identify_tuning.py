"""The sweep's damping check (bcfe_tools/identify/tuning.py): it raises the swept joint's PID
gains only where the slow probe plateaus stick-slip, judged from measured signals alone."""
from __future__ import annotations

import numpy as np
import pytest

from bcfe_tools.dynamics import RigidBody
from bcfe_tools.identify.design import SweepDesign
from bcfe_tools.identify.tuning import MIN_COVERAGE, PlateauLoop, check_damping
from bcfe_tools.plant import Plant, load_profile
from bcfe_tools.robot import load_robot

W = 80.0  # the sweep's bandwidth [rad/s]


def _check(profile_name: str, k: int):
    robot = load_robot("indy7")
    plant = Plant(robot, load_profile(profile_name), seed=5)
    rb = RigidBody(robot)
    pose = np.zeros(robot.n)
    J = rb.mass_matrix(pose).diagonal()
    loop = PlateauLoop(k, 3 * J * W ** 2, 3 * np.maximum(J, 0.2) * W, J[k] * W ** 3, J[k], rb.gravity)
    base_kd = float(loop.kd[k])
    m = plant.reset(pose)
    check, _ = check_damping(plant, m, loop, SweepDesign(), robot.velocity_limit[k], pose)
    return check, loop, base_kd, J[k], plant.dt


def test_gains_are_raised_where_slow_plateaus_stick_slip():
    """On alt joint4 (steep Stribeck drop, light joint) the first probe fails and raised gains pass it."""
    check, loop, base_kd, jk, dt = _check("indy7_alt", 4)
    assert check.trials[0][1] < MIN_COVERAGE
    assert check.accepted and check.trials[-1][1] >= MIN_COVERAGE
    assert check.gain > 1.0 and loop.kd[4] == pytest.approx(check.gain * base_kd)
    assert check.kd <= 2.0 * jk / dt + 1e-9


def test_gentler_stribeck_needs_fewer_raises():
    """Default joint4 (similar inertia, gentler Stribeck slope than alt joint4) passes the
    probe after fewer gain raises, and both end accepted. (With the drive's current-loop
    ripple on, even default joint4's slowest plateaus need a raised gain at the base Kd.)"""
    gentle, loop, base_kd, _, _ = _check("indy7_default", 4)
    steep, *_ = _check("indy7_alt", 4)
    assert gentle.accepted and steep.accepted
    assert len(gentle.trials) < len(steep.trials)
    assert loop.kd[4] == pytest.approx(gentle.gain * base_kd)
