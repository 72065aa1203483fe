"""The tick's numba rigid-body terms (bcfe_tools/control/_rigid.py) against pinocchio's."""
from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from bcfe_tools.config import default_config
from bcfe_tools.control import BoundedNric, ConstantBound, JointTarget, TaskTarget
from bcfe_tools.control import _rigid
from bcfe_tools.control._rigid import inverse_dynamics_rows
from bcfe_tools.dynamics import RigidBody
from bcfe_tools.robot import load_robot

LWA = pin.LOCAL_WORLD_ALIGNED


def _pinocchio_terms(body, q, v):
    m, d, fid = body.model, body.data, body.tcp_id
    pin.forwardKinematics(m, d, q, v, np.zeros(m.nv))
    pin.updateFramePlacement(m, d, fid)
    pin.computeJointJacobians(m, d)
    J = pin.getFrameJacobian(m, d, fid, LWA).copy()
    a = pin.getFrameClassicalAcceleration(m, d, fid, LWA).vector.copy()
    M = pin.crba(m, d, q)
    M = np.triu(M) + np.triu(M, 1).T
    return M, pin.nonLinearEffects(m, d, q, v).copy(), J, a, d.oMf[fid].translation.copy(), d.oMf[fid].rotation.copy()


@pytest.mark.parametrize("name", ["indy7", "ur5", "panda"])
@pytest.mark.parametrize("scaled", [False, True])
def test_terms_equal_pinocchio(name, scaled):
    """M, C q̇ + g, TCP pose, Jacobian and J̇ q̇ agree with pinocchio to 1e-13 relative at 50
    random states (random configurations in range, velocities of 2 rad/s scale), also with
    the link masses scaled (the controller's model-error variant)."""
    body = RigidBody(load_robot(name))
    if scaled:
        body = body.with_link_masses_scaled(1.2)
    n = body.n
    RB = _rigid.pack(body.model, body.tcp_id)
    out = (np.zeros((n, n)), np.zeros(n), np.zeros((6, n)), np.zeros(6), np.zeros(3), np.zeros((3, 3)))
    rng = np.random.default_rng(3)
    pin.seed(3)
    for k in range(50):
        q = pin.randomConfiguration(body.model)
        v = 2.0 * rng.normal(size=n)
        _rigid.rigid_body(RB, q, v, True, *out)
        for label, got, want in zip(("M", "b", "J", "Jdq", "p", "R"), out, _pinocchio_terms(body, q, v)):
            err = np.max(np.abs(got - want)) / max(np.max(np.abs(want)), 1e-12)
            assert err < 1e-13, f"{name} {label} at state {k}: relative error {err:.2e}"


def test_joint_space_skips_the_frame():
    """frame=False computes M and b only and leaves the frame outputs untouched."""
    body = RigidBody(load_robot("indy7"))
    RB = _rigid.pack(body.model, body.tcp_id)
    J = np.full((6, 6), 7.0)
    M, b = np.zeros((6, 6)), np.zeros(6)
    q = np.array([0.1, -0.4, 1.2, 0.3, 0.9, -0.2])
    _rigid.rigid_body(RB, q, np.ones(6), False, M, b, J, np.zeros(6), np.zeros(3), np.zeros((3, 3)))
    np.testing.assert_allclose(M, body.mass_matrix(q), rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(b, body.bias(q, np.ones(6)), rtol=1e-13, atol=1e-12)
    assert np.all(J == 7.0)


def test_out_of_scope_model_is_refused():
    """A model with a non-revolute joint is reported unsupported (the controller then keeps pinocchio)."""
    model = pin.Model()
    j = model.addJoint(0, pin.JointModelPZ(), pin.SE3.Identity(), "slide")
    model.appendBodyToJoint(j, pin.Inertia.Random(), pin.SE3.Identity())
    model.addFrame(pin.Frame("tcp", j, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    assert "JointModelPZ" in _rigid.supported(model)
    with pytest.raises(ValueError, match="do not cover"):
        _rigid.pack(model, model.getFrameId("tcp"))


@pytest.mark.parametrize("space", ["task", "joint"])
def test_controller_numba_equals_pinocchio(space):
    """BoundedNric with dynamics='numba' gives the pinocchio path's commands to 1e-10 N m over
    400 ticks of a moving target (the nominal plant's state feeds back, so differences would grow)."""
    robot, cfg = load_robot("indy7"), default_config("indy7")
    ctrls = [BoundedNric(robot, cfg, bound=ConstantBound(15.0), space=space, dt=2.5e-4, ff_velocity="nominal",
                         dynamics=d) for d in ("numba", "pinocchio")]
    assert [c.dynamics for c in ctrls] == ["numba", "pinocchio"]
    body = RigidBody(robot)
    q0 = np.array([0.0, -0.5, 1.5, 0.0, 1.0, 0.0])
    p0, R0 = body.tcp_pose(q0)
    for c in ctrls:
        c.reset(q0, np.zeros(6))
    for k in range(400):
        t = k * 2.5e-4
        q = q0 + 0.01 * np.sin(20 * t) * np.linspace(1, 0.4, 6)
        dq = 0.2 * np.cos(20 * t) * np.linspace(1, 0.4, 6)
        tg = (TaskTarget(p0 + np.array([0.02 * t, 0.0, 0.0]), R0, np.array([0.02, 0, 0, 0, 0, 0.0]), None)
              if space == "task" else JointTarget(q0 + 0.05 * t, np.full(6, 0.05), None))
        taus = [c.step(t, q, dq, tg) for c in ctrls]
        np.testing.assert_allclose(taus[0], taus[1], rtol=0, atol=1e-10)
    assert not any(c.fault for c in ctrls)


def test_controller_numba_equals_pinocchio_on_a_redundant_arm():
    """The Panda (7 joints: task space with the null-space posture task, X's work rows at n = 7)
    and the UR5: the numba path's commands equal the pinocchio path's to 1e-9 N m over 300 ticks
    of a moving task-space target from the Exp1 start pose."""
    from bcfe_tools.scenarios import build_scenario

    for name in ("panda", "ur5"):
        robot, cfg = load_robot(name), default_config(name)
        ctrls = [BoundedNric(robot, cfg, bound=ConstantBound(5.0), space="task", ff_velocity="nominal", dynamics=d)
                 for d in ("numba", "pinocchio")]
        assert [c.dynamics for c in ctrls] == ["numba", "pinocchio"]
        q0 = build_scenario("exp1", robot).q0
        p0, R0 = RigidBody(robot).tcp_pose(q0)
        n = robot.n
        for c in ctrls:
            c.reset(q0, np.zeros(n))
        for k in range(300):
            t = k * ctrls[0].dt
            q = q0 + 0.005 * np.sin(30 * t) * np.linspace(1, 0.3, n)
            dq = 0.15 * np.cos(30 * t) * np.linspace(1, 0.3, n)
            tg = TaskTarget(p0 + np.array([0.0, 0.03 * t, 0.0]), R0, np.array([0, 0.03, 0, 0, 0, 0.0]), None)
            taus = [c.step(t, q, dq, tg) for c in ctrls]
            np.testing.assert_allclose(taus[0], taus[1], rtol=0, atol=1e-9, err_msg=f"{name} tick {k}")
        assert not any(c.fault for c in ctrls)


def test_reference_feedforward_keeps_pinocchio():
    """ff_velocity='reference' needs J before the kernel: that mode keeps the pinocchio path."""
    robot, cfg = load_robot("indy7"), default_config("indy7")
    assert BoundedNric(robot, cfg, dt=2.5e-4, ff_velocity="reference").dynamics == "pinocchio"


@pytest.mark.parametrize("name", ["indy7", "panda"])
def test_log_inverse_dynamics_equals_pinocchio_rnea(name):
    """identify's inverse dynamics over a log's rows (the numba terms: M q̈ + C q̇ + g) equals
    pinocchio's RNEA row by row to 1e-13 relative, at 300 random states with accelerations."""
    body = RigidBody(load_robot(name))
    rng = np.random.default_rng(5)
    pin.seed(5)
    q = np.array([pin.randomConfiguration(body.model) for _ in range(300)])
    dq, ddq = 2.0 * rng.normal(size=q.shape), 10.0 * rng.normal(size=q.shape)
    got = inverse_dynamics_rows(body, q, dq, ddq)
    want = body.inverse_dynamics_batch(q, dq, ddq)
    assert np.max(np.abs(got - want)) / np.max(np.abs(want)) < 1e-13


def test_log_inverse_dynamics_keeps_pinocchio_where_the_terms_do_not_reach():
    """A model the numba terms cannot represent (a prismatic joint) goes through pinocchio's RNEA."""
    class Body:  # the two attributes inverse_dynamics_rows reads, and pinocchio's batch
        model = pin.Model()
        j = model.addJoint(0, pin.JointModelPZ(), pin.SE3.Identity(), "slide")
        model.appendBodyToJoint(j, pin.Inertia.Random(), pin.SE3.Identity())
        tcp_id = model.addFrame(pin.Frame("tcp", j, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
        n = 1
        data = model.createData()
        inverse_dynamics_batch = RigidBody.inverse_dynamics_batch

    body = Body()
    q, dq, ddq = np.array([[0.1], [0.2]]), np.array([[0.0], [1.0]]), np.array([[1.0], [0.0]])
    want = np.array([pin.rnea(body.model, body.data, q[k], dq[k], ddq[k]) for k in range(2)])
    np.testing.assert_allclose(inverse_dynamics_rows(body, q, dq, ddq), want, rtol=1e-15)
