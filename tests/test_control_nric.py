"""BoundedNric on the Indy7, one tick at a time: eqs. (7), (8), (3), (10), bounds, limits, faults."""
from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from bcfe_tools.config import BoundTable, default_config
from bcfe_tools.control import (BoundedNric, ConstantBound, ControlError, FittedBound, JointTarget, NoBound,
                                TaskTarget, ZeroBound, alpha_bound, friction_feedforward, split_compensation)
from bcfe_tools.dynamics import RigidBody
from bcfe_tools.errors import ConfigError
from bcfe_tools.robot import load_robot

DT = 1e-3
# One-tick tests at 1 kHz with the real Indy7's 4 kHz gains: the sampling warning of reset
# (tested in test_control_closed_loop.py) is expected here.
pytestmark = pytest.mark.filterwarnings("ignore:.*rings at the Nyquist:RuntimeWarning")
Q0 = np.array([0.1, -0.5, 1.4, 0.2, 1.0, -0.3])
DQ0 = np.array([0.2, -0.1, 0.15, 0.3, -0.2, 0.25])


@pytest.fixture(scope="module")
def setup():
    robot = load_robot("indy7")
    return robot, default_config("indy7"), RigidBody(robot)


def _task_target(body, q):
    p, R = body.tcp_pose(q)
    return TaskTarget(p + np.array([0.01, -0.02, 0.015]), pin.exp3(np.array([0.02, -0.01, 0.03])) @ R,
                      np.array([0.01, 0.02, -0.01, 0.05, 0.0, -0.02]), np.array([0.1, 0.0, 0.2, 0.0, 0.1, 0.0]))


def test_task_space_acceleration_is_eq8(setup):
    """One tick's nominal acceleration satisfies J q̈ + J̇ q̇ = a_d + M_d⁻¹(K_d e + B_d(v_d − J q̇))."""
    robot, cfg, body = setup
    ctrl = BoundedNric(robot, cfg, bound=ZeroBound(), space="task", dt=DT)
    ctrl.reset(Q0, DQ0)
    tg = _task_target(body, Q0)
    ctrl.step(0.0, Q0, DQ0, tg)
    qdd = (ctrl.last.dq_n - DQ0) / DT  # τ_a = 0 on the first tick (real = nominal)
    J = body.tcp_jacobian(Q0)
    h = 1e-6
    Jdq = (body.tcp_jacobian(Q0 + h * DQ0) @ DQ0 - body.tcp_jacobian(Q0 - h * DQ0) @ DQ0) / (2 * h)
    p, R = body.tcp_pose(Q0)
    e = np.concatenate([tg.p - p, pin.log3(tg.R @ R.T)])
    g = cfg.task_gains
    expected = tg.a + (g.K_d * e + g.B_d * (tg.v - J @ DQ0)) / g.M_d
    np.testing.assert_allclose(J @ qdd + Jdq, expected, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(ctrl.last.tau_c, body.inverse_dynamics(Q0, DQ0, qdd), rtol=1e-9, atol=1e-9)


def test_joint_space_acceleration_is_eq7(setup):
    """One tick's nominal acceleration is q̈_d + k_v(q̇_d − q̇_n) + k_p(q_d − q_n) and τ_c = M q̈ + C q̇ + g."""
    robot, cfg, body = setup
    ctrl = BoundedNric(robot, cfg, bound=NoBound(), space="joint", dt=DT)
    ctrl.reset(Q0, DQ0)
    tg = JointTarget(Q0 + 0.05, DQ0 * 0.5, np.full(6, 0.3))
    ctrl.step(0.0, Q0, DQ0, tg)
    qdd = (ctrl.last.dq_n - DQ0) / DT
    g = cfg.joint_gains
    np.testing.assert_allclose(qdd, tg.ddq + g.kv * (tg.dq - DQ0) + g.kp * (tg.q - Q0), rtol=1e-9)
    np.testing.assert_allclose(ctrl.last.tau_c, body.inverse_dynamics(Q0, DQ0, qdd), rtol=1e-9, atol=1e-9)


def test_nominal_plant_is_the_rigid_body_driven_by_tau_c_minus_excess(setup):
    """The nominal step is semi-implicit Euler of pinocchio's ABA with input τ_c − Λτ_a (eq. 10)."""
    robot, cfg, body = setup
    ctrl = BoundedNric(robot, cfg, bound=ZeroBound(), space="joint", dt=DT)  # Λ = I: everything to the nominal
    ctrl.reset(Q0, DQ0)
    q_r, dq_r = Q0 - 0.01, DQ0 + 0.05
    ctrl.step(0.0, q_r, dq_r, JointTarget(Q0 + 0.1))
    last = ctrl.last
    assert np.all(np.abs(last.to_nominal) > 0)
    qdd = pin.aba(body.model, body.model.createData(), Q0, DQ0, last.tau_c - last.to_nominal)
    np.testing.assert_allclose(last.dq_n, DQ0 + DT * qdd, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(last.q_n, Q0 + DT * last.dq_n, rtol=1e-12, atol=1e-12)


def test_auxiliary_input_is_eq3_with_the_sign_that_pulls_the_real_plant_to_the_nominal(setup):
    """τ_a = (K + 1/γ²)(ė + Kp e + KI e dt) with e = q_n − q_r, so a lagging real plant gets a push forward."""
    robot, cfg, _ = setup
    ctrl = BoundedNric(robot, cfg, bound=NoBound(), space="joint", dt=DT)
    ctrl.reset(Q0, DQ0)
    q_r, dq_r = Q0 - 0.002, DQ0 - 0.01  # real behind the nominal
    ctrl.step(0.0, q_r, dq_r, JointTarget(Q0))
    n = cfg.nric
    e, de = Q0 - q_r, DQ0 - dq_r
    expected = (n.K + 1 / n.gamma**2) * (de + n.Kp * e + n.KI * e * DT)
    np.testing.assert_allclose(ctrl.last.tau_a, expected, rtol=1e-12)
    assert np.all(ctrl.last.tau_a > 0)
    np.testing.assert_allclose(ctrl.last.tau - ctrl.last.tau_c - ctrl.last.tau_ff, ctrl.last.tau_a, rtol=1e-9)


def test_no_compensation_is_the_nominal_controller_on_the_measured_state(setup):
    """compensate=False: τ = M(q) q̈ + C q̇ + g at the measured state, no feed-forward, no τ_a."""
    robot, cfg, body = setup
    ctrl = BoundedNric(robot, cfg, compensate=False, space="joint", dt=DT)
    ctrl.reset(Q0 + 0.3, DQ0)  # the nominal state is not used
    tg = JointTarget(Q0 + 0.05, DQ0 * 0.5, None)
    tau = ctrl.step(0.0, Q0, DQ0, tg)
    g = cfg.joint_gains
    qdd = g.kv * (tg.dq - DQ0) + g.kp * (tg.q - Q0)
    np.testing.assert_allclose(tau, body.inverse_dynamics(Q0, DQ0, qdd), rtol=1e-9)
    last = ctrl.last
    assert np.all(last.tau_ff == 0) and np.all(last.tau_a == 0)
    np.testing.assert_array_equal(last.q_n, Q0)


def test_feedforward_is_added_to_the_real_command_only(setup):
    """With a zero bound the command is τ_c + τ̂_f(q̇_r) and nothing of τ_a reaches the real plant."""
    robot, cfg, _ = setup
    ctrl = BoundedNric(robot, cfg, bound=ZeroBound(), space="joint", dt=DT)
    ctrl.reset(Q0, DQ0)
    for k in range(5):
        q_r, dq_r = Q0 - 0.001 * k, DQ0 * (1 - 0.1 * k)
        tau = ctrl.step(k * DT, q_r, dq_r, JointTarget(Q0))
        last = ctrl.last
        ff = friction_feedforward(dq_r, cfg.friction, robot.joint_names)
        np.testing.assert_allclose(last.tau_ff, ff, rtol=1e-12)
        np.testing.assert_allclose(tau, np.clip(last.tau_c + ff, -ctrl.torque_limit, ctrl.torque_limit), rtol=1e-12)
        assert np.all(last.to_real == 0) and np.all(last.bound == 0)


@pytest.mark.parametrize("bound", [ConstantBound(15.0), ConstantBound(3.0, (1.0, 2.0, 0.0, 4.0, 0.5, 1.0)),
                                   FittedBound(), NoBound(), ZeroBound()], ids=repr)
def test_tick_split_is_split_compensation(setup, bound):
    """Every tick's (to_real, to_nominal) equals split_compensation(τ_a, f) with the given bound's f."""
    robot, cfg, _ = setup
    rows = [(0.0, 4.0), (0.1, 9.0), (0.5, 20.0), (0.8, 22.0), (1.0, 25.0), (1.5, 30.0)]
    tables = [BoundTable(np.array([r[0] for r in rows[: i + 1]]), np.array([r[1] for r in rows[: i + 1]]))
              for i in range(6)]  # joint i has a table of i + 1 rows
    cfg = cfg.replace(bound=dict(zip(cfg.joint_names, tables)))
    ctrl = BoundedNric(robot, cfg, bound=bound, space="joint", dt=DT)
    ctrl.reset(Q0, DQ0)
    rng = np.random.default_rng(11)
    inside = outside = 0
    for k in range(40):
        scale = 10 ** rng.uniform(-5, -1)  # errors from far inside to far outside the bound
        dq_r = ctrl.last.dq_n + rng.normal(scale=scale, size=6)
        ctrl.step(k * DT, ctrl.last.q_n + rng.normal(scale=scale / 10, size=6), dq_r, JointTarget(Q0))
        last = ctrl.last
        inside += np.sum(np.abs(last.tau_a) <= last.bound)
        outside += np.sum(np.abs(last.tau_a) > last.bound)
        if isinstance(bound, ConstantBound):
            w = np.array(bound.weights) if bound.weights else alpha_bound(1.0, 6)
            expected_bound = bound.alpha * w
        else:
            expected_bound = {ZeroBound: np.zeros(6), NoBound: np.full(6, np.inf)}.get(
                type(bound), cfg.bound_values(np.abs(dq_r)))
        np.testing.assert_allclose(last.bound, expected_bound, rtol=1e-12)
        split = split_compensation(last.tau_a, last.bound)
        np.testing.assert_array_equal(last.to_real, split.to_real)
        np.testing.assert_allclose(last.to_nominal, split.to_nominal, rtol=1e-12, atol=1e-12)
    assert (inside > 0 or isinstance(bound, ZeroBound)) and (outside > 0 or isinstance(bound, NoBound))  # both branches were exercised


def test_commands_saturate_at_the_effort_limits(setup):
    """A target far away gives commands clipped to the torque limit, flagged as saturated."""
    robot, cfg, body = setup
    ctrl = BoundedNric(robot, cfg, bound=NoBound(), space="task", dt=DT)
    ctrl.reset(Q0, DQ0)
    p, R = body.tcp_pose(Q0)
    tau = ctrl.step(0.0, Q0 - 0.5, DQ0, TaskTarget(p + 3.0, R))
    lim = ctrl.torque_limit
    assert np.all(np.abs(tau) <= lim)
    assert ctrl.last.saturated.any()
    np.testing.assert_array_equal(np.abs(tau[ctrl.last.saturated]), lim[ctrl.last.saturated])


@pytest.mark.parametrize("where", ["q", "dq", "t"])
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_nonfinite_measurement_gives_a_latched_gravity_hold(setup, where, bad):
    """A NaN/inf in q, q̇ or t gives the finite hold g(q_last_good) and a fault that lasts until reset."""
    robot, cfg, body = setup
    ctrl = BoundedNric(robot, cfg, bound=FittedBound(), space="task", dt=DT)
    ctrl.reset(Q0, DQ0)
    tg = _task_target(body, Q0)
    q1 = Q0 + 0.001
    ctrl.step(0.0, q1, DQ0, tg)
    q, dq, t = q1.copy(), DQ0.copy(), DT
    if where == "t":
        t = bad
    else:
        (q if where == "q" else dq)[2] = bad
    tau = ctrl.step(t, q, dq, tg)
    hold = np.clip(body.gravity(q1), -ctrl.torque_limit, ctrl.torque_limit)
    np.testing.assert_allclose(tau, hold, rtol=1e-12)
    assert ctrl.fault and ctrl.last.fault
    np.testing.assert_allclose(ctrl.step(2 * DT, q1, DQ0, tg), hold, rtol=1e-12)  # latched
    ctrl.reset(q1, DQ0)
    assert not ctrl.fault
    assert np.all(np.isfinite(ctrl.step(3 * DT, q1, DQ0, tg)))


def test_singular_pose_gives_a_finite_damped_command(setup):
    """At the upright, singular configuration q = 0 the task-space tick stays finite without a fault."""
    robot, cfg, body = setup
    q = np.zeros(6)
    assert np.linalg.svd(body.tcp_jacobian(q), compute_uv=False).min() < 1e-9
    ctrl = BoundedNric(robot, cfg, bound=NoBound(), space="task", dt=DT)
    ctrl.reset(q)
    p, R = body.tcp_pose(q)
    for k in range(50):
        tau = ctrl.step(k * DT, q, np.zeros(6), TaskTarget(p + np.array([0.0, 0.01, -0.01]), R))
        assert np.all(np.isfinite(tau))
    assert not ctrl.fault


def test_near_singular_pose_uses_damped_least_squares(setup):
    """Below the manipulability threshold q̈ = Jᵀ(J Jᵀ + μ² I)⁻¹ p̈_cmd with μ² = μ²_max (1 − w/w0)²."""
    robot, cfg, body = setup
    q = np.array([0.0, 0.2, 0.01, 0.0, 0.5, 0.0])  # elbow almost straight: w ≈ 1.2e-4 < w0 = 1e-3
    ctrl = BoundedNric(robot, cfg, bound=ZeroBound(), space="task", dt=DT, singular_threshold=1e-3, singular_damping=1e-2)
    ctrl.reset(q)
    p, R = body.tcp_pose(q)
    tg = TaskTarget(p + np.array([0.0, 0.01, -0.01]), R)
    ctrl.step(0.0, q, np.zeros(6), tg)
    qdd = ctrl.last.dq_n / DT
    J = body.tcp_jacobian(q)
    w = np.sqrt(np.linalg.det(J @ J.T))
    assert w < 1e-3
    mu2 = 1e-2 * (1 - w / 1e-3) ** 2
    acc = cfg.task_gains.K_d * np.concatenate([tg.p - p, np.zeros(3)]) / cfg.task_gains.M_d  # q̇ = 0: J̇q̇ = 0
    np.testing.assert_allclose(qdd, J.T @ np.linalg.solve(J @ J.T + mu2 * np.eye(6), acc), rtol=1e-8, atol=1e-8)


def test_diagnostics_are_copies(setup):
    """Changing an array of ctrl.last changes neither the controller nor the next snapshot."""
    robot, cfg, _ = setup
    ctrl = BoundedNric(robot, cfg, bound=NoBound(), space="joint", dt=DT)
    ctrl.reset(Q0, DQ0)
    ctrl.step(0.0, Q0 - 0.01, DQ0, JointTarget(Q0))
    a = ctrl.last
    a.q_n[:] = 99.0
    a.tau_a[:] = 99.0
    assert not np.any(ctrl.last.q_n == 99.0) and not np.any(ctrl.last.tau_a == 99.0)


def test_step_before_reset_is_an_error(setup):
    """Stepping a controller that has no nominal state raises ControlError."""
    robot, cfg, _ = setup
    ctrl = BoundedNric(robot, cfg, space="joint")
    with pytest.raises(ControlError, match="before reset"):
        ctrl.step(0.0, Q0, DQ0, JointTarget(Q0))


@pytest.mark.parametrize("q, match", [(np.zeros(5), r"shape \(5,\), expected \(6,\)"),
                                      (np.array([0, 0, np.nan, 0, 0, 0.0]), "non-finite")])
def test_reset_rejects_a_bad_state(setup, q, match):
    """reset names the wrong shape or the non-finite state."""
    robot, cfg, _ = setup
    ctrl = BoundedNric(robot, cfg, space="joint")
    with pytest.raises(ControlError, match=match):
        ctrl.reset(q)


@pytest.mark.parametrize("kwargs, match", [
    ({"bound": "bounded"}, "bound must be FittedBound, ConstantBound"),
    ({"space": "cartesian"}, "space 'cartesian' unknown"),
    ({"bound": ConstantBound(1.0, (1.0, 1.0))}, "2 values for 6 joints"),
    ({"dt": 0.0}, "dt must be a positive"),
    ({"ff_velocity": "desired"}, "ff_velocity 'desired' unknown"),
])
def test_bad_construction_is_a_config_error(setup, kwargs, match):
    """Not a bound, an unknown space, weights for the wrong joint count and a bad dt raise ConfigError saying what is expected."""
    robot, cfg, _ = setup
    with pytest.raises(ConfigError, match=match):
        BoundedNric(robot, cfg, **kwargs)


def test_config_for_other_joints_is_rejected(setup):
    """A config whose joints differ from the robot's raises ConfigError naming both lists."""
    robot, cfg, _ = setup
    other = cfg.replace(joint_names=tuple(f"j{i}" for i in range(6)),
                        friction={f"j{i}": None for i in range(6)},
                        bound={f"j{i}": BoundTable.constant(1.0) for i in range(6)})
    with pytest.raises(ConfigError, match="do not match robot 'indy7' joints"):
        BoundedNric(robot, other)


def test_feedforward_never_reaches_the_nominal_plant(setup):
    """Fed the same measurements, controllers with and without τ̂_f keep identical nominal states and τ_a."""
    robot, cfg, _ = setup
    bare = cfg.replace(friction={j: None for j in cfg.joint_names})
    with_ff = BoundedNric(robot, cfg, bound=ConstantBound(10.0), space="joint", dt=DT)
    without = BoundedNric(robot, bare, bound=ConstantBound(10.0), space="joint", dt=DT)
    for c in (with_ff, without):
        c.reset(Q0, DQ0)
    rng = np.random.default_rng(3)
    for k in range(30):
        q, dq = Q0 + rng.normal(scale=0.01, size=6), DQ0 + rng.normal(scale=0.1, size=6)
        tau1 = with_ff.step(k * DT, q, dq, JointTarget(Q0))
        tau0 = without.step(k * DT, q, dq, JointTarget(Q0))
        a, b = with_ff.last, without.last
        np.testing.assert_array_equal(a.q_n, b.q_n)
        np.testing.assert_array_equal(a.tau_a, b.tau_a)
        assert np.any(a.tau_ff != 0) and np.all(b.tau_ff == 0)
        np.testing.assert_allclose(tau1 - tau0, a.tau_ff, rtol=1e-12, atol=1e-9)


def test_the_controller_package_never_imports_the_plant():
    """Importing bcfe_tools.control (and building a controller) loads no bcfe_tools.plant module."""
    import subprocess
    import sys

    code = ("import sys, warnings; warnings.simplefilter('ignore');"
            "from bcfe_tools.robot import load_robot; from bcfe_tools.config import default_config;"
            "from bcfe_tools.control import BoundedNric;"
            "BoundedNric(load_robot('indy7'), default_config('indy7'), space='joint').reset([0, -0.5, 1.5, 0, 1, 0]);"
            "print(sorted(m for m in sys.modules if m.startswith('bcfe_tools.plant')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_feedforward_at_the_nominal_velocity_when_asked(setup):
    """With ff_velocity='nominal', τ̂_f is evaluated at the nominal q̇_n of the tick, not the measured q̇."""
    robot, cfg, _ = setup
    ctrl = BoundedNric(robot, cfg, bound=ConstantBound(15.0), space="joint", dt=DT, ff_velocity="nominal")
    ctrl.reset(Q0, DQ0)
    for k in range(5):
        dq_n = ctrl.last.dq_n
        ctrl.step(k * DT, Q0, -DQ0, JointTarget(Q0))  # measured velocity of the opposite sign
        np.testing.assert_allclose(ctrl.last.tau_ff, friction_feedforward(dq_n, cfg.friction, robot.joint_names),
                                   rtol=1e-12)


def test_feedforward_at_the_reference_velocity_when_asked(setup):
    """With ff_velocity='reference', τ̂_f is evaluated at the desired joint velocity: a joint
    target's q̇_d, and for a task target J(q_n)⁻¹ v_d."""
    robot, cfg, body = setup
    ctrl = BoundedNric(robot, cfg, bound=ConstantBound(15.0), space="joint", dt=DT, ff_velocity="reference")
    ctrl.reset(Q0, DQ0)
    dqd = np.array([0.1, -0.05, 0.02, 0.0, -0.2, 0.3])
    for k in range(3):
        ctrl.step(k * DT, Q0, -DQ0, JointTarget(Q0, dqd))
        np.testing.assert_allclose(ctrl.last.tau_ff, friction_feedforward(dqd, cfg.friction, robot.joint_names),
                                   rtol=1e-12)
    task = BoundedNric(robot, cfg, bound=ConstantBound(15.0), space="task", dt=DT, ff_velocity="reference")
    task.reset(Q0, DQ0)
    tg = _task_target(body, Q0)
    v = np.array([0.02, -0.01, 0.03, 0.0, 0.0, 0.0])
    q_n = task.last.q_n
    task.step(0.0, Q0, -DQ0, tg._replace(v=v))
    want = np.linalg.solve(body.tcp_jacobian(q_n), v)
    np.testing.assert_allclose(task.last.tau_ff, friction_feedforward(want, cfg.friction, robot.joint_names),
                               rtol=1e-9)


@pytest.mark.parametrize("space, bad, match", [
    ("task", lambda tg: JointTarget(Q0), "expects a TaskTarget"),
    ("task", lambda tg: tg._replace(R=tg.R[:2]), r"TaskTarget.R must be a float64 numpy array of shape \(3, 3\)"),
    ("task", lambda tg: tg._replace(p=[0.1, 0.2, 0.3]), r"TaskTarget.p must be a float64 numpy array"),
    ("joint", lambda tg: JointTarget(Q0.astype(int)), r"JointTarget.q must be a float64 numpy array .* int64"),
])
def test_first_step_checks_the_target(setup, space, bad, match):
    """The first tick after reset names a target of the wrong kind, shape or dtype (ControlError)."""
    robot, cfg, body = setup
    ctrl = BoundedNric(robot, cfg, bound=NoBound(), space=space, dt=DT)
    ctrl.reset(Q0, DQ0)
    with pytest.raises(ControlError, match=match):
        ctrl.step(0.0, Q0, DQ0, bad(_task_target(body, Q0)))
