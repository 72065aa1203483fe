"""The sweep's compiled tick loop (bcfe_tools/identify/ticks.py, _sweep_loop.py) against its
Python loop, and its gravity against pinocchio's."""
from __future__ import annotations

import numpy as np
import pytest

from bcfe_tools.dynamics import RigidBody
from bcfe_tools.identify._sweep_loop import Gravity
from bcfe_tools.identify.design import SweepDesign
from bcfe_tools.identify.sweep import sweep_joint
from bcfe_tools.plant import load_profile
from bcfe_tools.robot import load_robot

SHORT = SweepDesign(n_speeds=3, plateau_s=0.3, centres=1, probe_levels=2, probe_s=0.4, ramp_s=0.2)


@pytest.fixture(scope="module")
def indy7():
    return load_robot("indy7"), load_profile("indy7_default")


@pytest.mark.parametrize("k", [0, 5])
def test_compiled_and_python_sweeps_are_bit_identical(indy7, k):
    """Probes, plateaus, the move back, the hold and the released ramp give the same log bit for bit."""
    robot, profile = indy7
    a = sweep_joint(robot, profile, k, SHORT, seed=3, loop_mode="compiled")
    b = sweep_joint(robot, profile, k, SHORT, seed=3, loop_mode="python")
    assert a.t.size > 1000
    assert np.array_equal(a.t, b.t)
    for name in robot.joint_names:
        for f in ("q", "dq", "tau", "temp"):
            assert np.array_equal(getattr(a.joints[name], f), getattr(b.joints[name], f)), (name, f)
    assert a.sweep == b.sweep


def test_compiled_sweep_runs_compiled(indy7):
    """On the bundled Indy7 the sweep takes the compiled path (the plant's step kernel and the numba gravity)."""
    from bcfe_tools.identify.ticks import SweepTicks
    from bcfe_tools.identify.tuning import PlateauLoop
    from bcfe_tools.plant import Plant

    robot, profile = indy7
    g = Gravity.of(RigidBody(robot))
    assert g is not None
    n = robot.n
    loop = PlateauLoop(0, np.ones(n), np.ones(n), 1.0, 1.0, g)
    assert SweepTicks(Plant(robot, profile), loop, g).compiled
    assert not SweepTicks(Plant(robot, profile), loop, g, mode="python").compiled
    with pytest.raises(ValueError, match="loop must be"):
        SweepTicks(Plant(robot, profile), loop, g, mode="numba")


def test_numba_gravity_matches_pinocchio(indy7):
    """g(q) of the numba rigid-body terms equals pinocchio's computeGeneralizedGravity to 1e-12 N m."""
    robot, _ = indy7
    rb = RigidBody(robot)
    g = Gravity.of(rb)
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.uniform(robot.lower, robot.upper)
        assert np.max(np.abs(g(q) - rb.gravity(q))) < 1e-12 * max(1.0, np.max(np.abs(rb.gravity(q))))


def test_sweep_without_the_numba_model_falls_back_to_pinocchio(indy7, monkeypatch):
    """A model the numba rigid-body terms cannot represent is swept by the Python loop with
    pinocchio's g(q): the same log to rounding (the loop amplifies the 1e-14 N m difference)."""
    from bcfe_tools.identify import sweep

    robot, profile = indy7
    design = SweepDesign(n_speeds=2, plateau_s=0.2, centres=1, probe_levels=0, ramp_s=0.1)
    a = sweep_joint(robot, profile, 3, design, seed=1)
    monkeypatch.setattr(sweep.Gravity, "of", classmethod(lambda cls, rb: None))
    b = sweep_joint(robot, profile, 3, design, seed=1)
    assert np.array_equal(a.t, b.t)
    assert np.max(np.abs(a.joints["joint3"].q - b.joints["joint3"].q)) < 1e-3  # [rad]
