"""The controller library's boundary: a task target's R must be a rotation, and arrays of
another shape after the first tick are caught by the kernel every tick (never read out of
bounds), in every mode, task and joint space, on both dynamics paths."""
from __future__ import annotations

import numpy as np
import pytest

from bcfe_tools.config import default_config
from bcfe_tools.control import BoundedNric, FittedBound, JointTarget, TaskTarget, ZeroBound

Q0 = np.array([0.0, -0.3, -1.5, 0.0, -1.3, 0.0])
pytestmark = pytest.mark.filterwarnings("ignore:.*rings at the Nyquist")
KINDS = {"none": dict(bound=ZeroBound(), compensate=False), "bounded": dict(bound=FittedBound()),
         "bounded-pinocchio": dict(bound=FittedBound(), dynamics="pinocchio")}


@pytest.fixture(scope="module")
def ctrls(robot):
    cfg = default_config("indy7")
    return {(k, s): BoundedNric(robot, cfg, space=s, **kw) for k, kw in KINDS.items() for s in ("task", "joint")}


def _rot(axis, angle):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def _hold(ctrl, rb):
    lim = ctrl.torque_limit
    return np.clip(rb.gravity(Q0), -lim, lim)


@pytest.mark.parametrize("kind", list(KINDS))
@pytest.mark.parametrize("R", ["zeros", "ones", "scaled", "reflection", "sheared", "nan"])
def test_task_target_orientation_must_be_a_rotation(ctrls, rb, kind, R):
    """An R that is not a rotation (zeros, all ones, 1.01 × a rotation, a reflection, a shear)
    latches the fault and holds (zeros and ones gave saturated torque for 200 ticks, no fault)."""
    ctrl = ctrls[kind, "task"]
    p, R0 = rb.tcp_pose(Q0)
    bad = {"zeros": np.zeros((3, 3)), "ones": np.ones((3, 3)), "scaled": 1.01 * R0, "reflection": R0 @ np.diag([1, 1, -1.0]),
           "sheared": R0 + 0.01 * np.triu(np.ones((3, 3)), 1), "nan": np.full((3, 3), np.nan)}[R]
    ctrl.reset(Q0)
    tau = ctrl.step(0.0, Q0.copy(), np.zeros(6), TaskTarget(p, np.ascontiguousarray(bad)))
    assert ctrl.fault and "rotation" in ctrl.fault_reason
    np.testing.assert_allclose(tau, _hold(ctrl, rb), atol=1e-9)


@pytest.mark.parametrize("kind", list(KINDS))
def test_rotations_latch_nothing(ctrls, rb, kind):
    """Any rotation (also far from the current one, and rounded to float32) is a plausible target."""
    ctrl = ctrls[kind, "task"]
    p, R0 = rb.tcp_pose(Q0)
    ctrl.reset(Q0)
    for k, (axis, ang) in enumerate([((1, 0, 0), 3.1), ((0, 1, 1), -2.0), ((1, 2, 3), 0.4)]):
        R = np.ascontiguousarray((_rot(axis, ang) @ R0).astype(np.float32).astype(float))
        ctrl.step(k * 1e-3, Q0.copy(), np.zeros(6), TaskTarget(p, R))
        assert not ctrl.fault, ctrl.fault_reason


@pytest.mark.parametrize("space", ["task", "joint"])
@pytest.mark.parametrize("kind", list(KINDS))
@pytest.mark.parametrize("which,length", [("q", 3), ("q", 12), ("dq", 3), ("dq", 12), ("target", 3), ("target", 12)])
def test_wrong_shape_after_the_first_tick_latches_the_fault(ctrls, rb, kind, space, which, length):
    """Shapes (3,) and (12,) after a good first tick: no out-of-bounds read (was finite garbage
    torques for (3,) and heap corruption for (12,)); the fault latches naming the input."""
    ctrl = ctrls[kind, space]
    p, R0 = rb.tcp_pose(Q0)
    good = TaskTarget(p, np.ascontiguousarray(R0)) if space == "task" else JointTarget(Q0.copy())
    ctrl.reset(Q0)
    ctrl.step(0.0, Q0.copy(), np.zeros(6), good)
    assert not ctrl.fault
    q, dq, target = Q0.copy(), np.zeros(6), good
    wrong = np.zeros(length)
    if which == "q":
        q = wrong
    elif which == "dq":
        dq = wrong
    elif space == "task":
        target = TaskTarget(p, np.ascontiguousarray(R0), np.zeros(length))
    else:
        target = JointTarget(np.resize(Q0, length))
    for k in range(1, 50):
        tau = ctrl.step(k * 1e-3, q, dq, target)
    assert ctrl.fault and "shape" in ctrl.fault_reason, ctrl.fault_reason
    np.testing.assert_allclose(tau, _hold(ctrl, rb), atol=1e-9)
