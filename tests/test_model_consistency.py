"""The bundled Indy7 MJCF means the same robot to MuJoCo and to pinocchio."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from bcfe_tools.dynamics import RigidBody
from bcfe_tools.robot import load_robot

# Zero-pose joint positions and axes in the base frame (shared/reference/indy7.md).
REFERENCE_ZERO_POSE = {
    "joint0": ((0, 0, 0.0775), (0, 0, 1)),
    "joint1": ((0, -0.109, 0.2995), (0, -1, 0)),
    "joint2": ((0, -0.0785, 0.7495), (0, -1, 0)),
    "joint3": ((0, -0.0035, 1.0165), (0, 0, 1)),
    "joint4": ((0, -0.1175, 1.0995), (0, -1, 0)),
    "joint5": ((0, -0.1865, 1.2675), (0, 0, 1)),
}
FLANGE = (0, -0.1865, 1.3275)


@pytest.fixture(scope="module")
def indy7():
    robot = load_robot("indy7")
    model = robot.mujoco_model()
    return robot, model, mujoco.MjData(model), RigidBody(robot)


def _rel(a, b):
    return np.abs(a - b).max() / max(np.abs(b).max(), 1e-12)


def test_zero_pose_matches_reference(indy7):
    """At q = 0 every joint anchor, axis and the flange sit where the reference says."""
    robot, model, data, _ = indy7
    mujoco.mj_forward(model, data)
    for j, name in enumerate(robot.joint_names):
        pos, axis = REFERENCE_ZERO_POSE[name]
        np.testing.assert_allclose(data.xanchor[j], pos, atol=1e-9)
        np.testing.assert_allclose(data.xaxis[j], axis, atol=1e-9)
    np.testing.assert_allclose(data.site_xpos[model.site("tcp").id], FLANGE, atol=1e-9)


def test_dynamics_and_jacobian_agree_between_mujoco_and_pinocchio(indy7):
    """At 200 seeded random states M, C q̇ + g and the TCP Jacobian agree to 1e-8 relative."""
    robot, model, data, rb = indy7
    rng = np.random.default_rng(20261214)
    site = model.site("tcp").id
    worst = {"M": 0.0, "bias": 0.0, "J": 0.0, "pose": 0.0}
    for _ in range(200):
        q = rng.uniform(robot.lower, robot.upper)
        dq = rng.uniform(-robot.velocity_limit, robot.velocity_limit)
        data.qpos[:] = q
        data.qvel[:] = dq
        mujoco.mj_forward(model, data)
        M = np.zeros((robot.n, robot.n))
        mujoco.mj_fullM(model, data, M)
        jp, jr = np.zeros((3, robot.n)), np.zeros((3, robot.n))
        mujoco.mj_jacSite(model, data, jp, jr, site)
        p, _ = rb.tcp_pose(q)
        worst["M"] = max(worst["M"], _rel(rb.mass_matrix(q), M))
        worst["bias"] = max(worst["bias"], _rel(rb.bias(q, dq), data.qfrc_bias))
        worst["J"] = max(worst["J"], _rel(rb.tcp_jacobian(q), np.vstack([jp, jr])))
        worst["pose"] = max(worst["pose"], _rel(p, data.site_xpos[site]))
    assert max(worst.values()) < 1e-8, worst


def test_loader_exposes_reference_limits(indy7):
    """Position, velocity and effort limits and gear ratios are those of the reference."""
    robot = indy7[0]
    assert robot.joint_names == tuple(f"joint{i}" for i in range(6))
    np.testing.assert_allclose(np.degrees(robot.upper), [175] * 5 + [215])
    np.testing.assert_allclose(np.degrees(robot.velocity_limit), [150] * 3 + [180] * 3)
    np.testing.assert_allclose(robot.effort_limit, [431.97, 431.97, 197.23, 79.79, 79.79, 79.79])
    np.testing.assert_allclose(robot.gear_ratio, [121] * 3 + [101] * 3)
