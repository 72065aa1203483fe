"""Closed-loop behaviour: the RIC loop against theory and the DOB (Section II-C), friction
rejection, compliance beyond the bound, task-space regulation — on test plants written here
(the controller sees only their measured q, q̇)."""
from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy import signal

from bcfe_tools.config import BoundTable, ControllerConfig, JointGains, NricGains, TaskGains, default_config
from bcfe_tools.control import BoundedNric, ConstantBound, JointTarget, NoBound, TaskTarget
from bcfe_tools.dynamics import RigidBody
from bcfe_tools.errors import ConfigError
from bcfe_tools.robot import load_robot

ONE_DOF = """<mujoco model="one">
  <worldbody>
    <body name="link">
      <joint name="j" type="hinge" axis="0 0 1"/>
      <inertial pos="0.1 0 0" mass="2" diaginertia="0.3 0.3 0.48"/>
      <site name="tcp" pos="0.2 0 0"/>
    </body>
  </worldbody>
</mujoco>
"""
M1 = 0.48 + 2 * 0.1**2  # inertia about the hinge [kg m²]
C1 = 2.0  # viscous friction of the 1-DOF real plant, unknown to the controller [N m s/rad]
KC, GAMMA, KP, KI = 50.0, 10.0, 20.0, 100.0  # eq. (3) gains of the 1-DOF tests
KCI = KC + 1 / GAMMA**2


@pytest.fixture(scope="module")
def one_dof(tmp_path_factory):
    path = tmp_path_factory.mktemp("one") / "one.xml"
    path.write_text(ONE_DOF)
    robot = load_robot(path)
    cfg = ControllerConfig(
        robot=str(path), joint_names=("j",), control_rate_hz=1e4, friction={"j": None},
        bound={"j": BoundTable.constant(0.0)},
        nric=NricGains(K=np.array([KC]), gamma=np.array([GAMMA]), Kp=np.array([KP]), KI=np.array([KI])),
        joint_gains=JointGains(kp=np.array([25.0]), kv=np.array([10.0])),
        task_gains=TaskGains(M_d=np.ones(6), K_d=np.ones(6), B_d=np.ones(6)), torque_limit=np.array([1e6]))
    return robot, cfg


def _run_one_dof(robot, cfg, dt, t_end=1.5):
    """nric on m q̈ + c q̇ = τ + τ_d (semi-implicit Euler); returns t, τ_c, τ_d, q_r, τ_a."""
    ctrl = BoundedNric(robot, cfg, bound=NoBound(), space="joint", dt=dt)
    n = int(round(t_end / dt))
    t = np.arange(n) * dt
    q = np.zeros(1)
    dq = np.zeros(1)
    ctrl.reset(q, dq)
    tau_c, tau_d, q_r, tau_a = (np.empty(n) for _ in range(4))
    for k in range(n):
        qd = 0.3 * (1 - np.cos(2 * t[k]))
        tgt = JointTarget(np.array([qd]), np.array([0.6 * np.sin(2 * t[k])]), np.array([1.2 * np.cos(2 * t[k])]))
        q_r[k] = q[0]
        tau = ctrl.step(t[k], q, dq, tgt)
        tau_c[k], tau_a[k] = ctrl.last.tau_c[0], ctrl.last.tau_a[0]
        tau_d[k] = 10.0 if t[k] >= 0.5 else 0.0  # step disturbance [N m]
        dq = dq + dt * (tau + tau_d[k] - C1 * dq) / M1
        q = q + dt * dq
    return t, tau_c, tau_d, q_r, tau_a


def _ric_tfs():
    """RIC transfer functions of Section II-C for P_r = 1/(m s² + c s), P_n = 1/(m s²)."""
    N = KCI * np.array([1.0, KP, KI])  # K(s) = N(s)/s
    D_r = np.polyadd(np.polymul([1, 0, 0], [M1, C1]), N)  # s²(ms + c) + N
    D_n = np.polyadd([M1, 0, 0, 0], N)  # m s³ + N
    G1 = signal.TransferFunction(D_n, np.polymul([M1, 0, 0], D_r))  # τ_c → q_r
    G2 = signal.TransferFunction([1, 0], D_r)  # τ_d → q_r
    return G1, G2


def test_ric_loop_response_equals_its_transfer_functions(one_dof):
    """The library's 1-DOF NRIC loop reproduces q_r = P_r(1+P_nK)/(1+P_rK) τ_c + P_r/(1+P_rK) τ_d,
    with an error that shrinks with the control period."""
    robot, cfg = one_dof
    G1, G2 = _ric_tfs()
    errs = []
    for dt in (2e-4, 1e-4):
        t, tau_c, tau_d, q_r, _ = _run_one_dof(robot, cfg, dt)
        _, y1, _ = signal.lsim(G1, tau_c, t, interp=False)
        _, y2, _ = signal.lsim(G2, tau_d, t, interp=False)
        errs.append(np.max(np.abs(q_r - (y1 + y2))))
    assert errs[1] < 2e-4 * np.max(np.abs(q_r))  # whole response (0.6 rad peak)
    assert errs[1] < 0.02 * np.max(np.abs(y2))  # the disturbance part alone (≈ 8 mrad peak)
    assert errs[1] < 0.6 * errs[0], errs  # first-order convergence in dt


def test_ric_and_dob_with_eq5_filter_are_the_same_transfer_functions():
    """With Q = P_nK/(1 + P_nK) (eq. 5) the DOB's τ_c→q_r and τ_d→q_r equal the RIC's at every frequency."""
    s = 1j * np.logspace(-1, 4, 400)
    Pr = 1 / (M1 * s**2 + C1 * s)
    Pn = 1 / (M1 * s**2)
    K = KCI * (s + KP + KI / s)
    Q = Pn * K / (1 + Pn * K)
    X = Pn + (Pr - Pn) * Q
    dob1, dob2 = Pr * Pn / X, Pr * Pn / (1 + Pn * K) / X  # 1 − Q written without cancellation
    G1, G2 = _ric_tfs()
    _, ric1 = signal.freqresp(G1, s.imag)
    _, ric2 = signal.freqresp(G2, s.imag)
    # complex relative error; X = Pn + (Pr − Pn)Q still loses digits to cancellation at low ω
    assert np.max(np.abs(dob1 - ric1) / np.abs(ric1)) < 1e-6
    assert np.max(np.abs(dob2 - ric2) / np.abs(ric2)) < 1e-6
    assert np.max(np.abs(Pr / (1 + Pr * K) - ric2) / np.abs(ric2)) < 1e-9  # sanity of the closed form
    assert np.abs(Q[0]) == pytest.approx(1, abs=1e-3) and np.abs(Q[-1]) < 0.05  # Q is a low-pass filter


def test_auxiliary_input_settles_to_minus_the_disturbance(one_dof):
    """Eq. (6): at steady state τ_a equals the estimated disturbance (minus it, in this sign convention)."""
    robot, cfg = one_dof
    ctrl = BoundedNric(robot, cfg, bound=NoBound(), space="joint", dt=1e-4)
    q, dq = np.zeros(1), np.zeros(1)
    ctrl.reset(q, dq)
    tgt = JointTarget(np.array([0.1]))
    for k in range(30000):  # 3 s
        tau = ctrl.step(k * 1e-4, q, dq, tgt)
        dq = dq + 1e-4 * (tau + 0.7 - C1 * dq) / M1
        q = q + 1e-4 * dq
    assert ctrl.last.tau_a[0] == pytest.approx(-0.7, abs=1e-3)
    assert q[0] == pytest.approx(0.1, abs=1e-4)


def test_reset_refuses_a_sampled_loop_that_cannot_be_stable(one_dof):
    """dt·(K + 1/γ²)/m ≥ 2 raises ConfigError naming the gain; between 1 and 2 it warns."""
    robot, cfg = one_dof
    with pytest.raises(ConfigError, match=r"nric.K: joint 'j'.*unstable"):
        BoundedNric(robot, cfg, bound=NoBound(), space="joint", dt=2.2 * M1 / KCI).reset(np.zeros(1))
    with pytest.warns(RuntimeWarning, match="rings at the Nyquist"):
        BoundedNric(robot, cfg, bound=NoBound(), space="joint", dt=1.5 * M1 / KCI).reset(np.zeros(1))
    ratio = BoundedNric(robot, cfg, bound=NoBound(), space="joint", dt=1e-4).sampling_ratio(np.zeros(1))
    assert ratio[0] == pytest.approx(1e-4 * KCI / M1, rel=1e-12)


def test_task_space_needs_six_joints(one_dof):
    """A task-space controller for a 1-joint robot (fewer than 6 joints) is refused with a ConfigError."""
    robot, cfg = one_dof
    with pytest.raises(ConfigError, match="needs at least 6 joints"):
        BoundedNric(robot, cfg, space="task")


# --- the Indy7 on a test plant -----------------------------------------------------------
Q0 = np.array([0.0, -0.5, 1.5, 0.0, 1.0, 0.0])
FC = np.array([20.0, 12.0, 4.5, 3.0, 3.5, 3.5])  # true Coulomb [N m]
FV = np.array([40.0, 30.0, 10.0, 5.0, 5.0, 5.0])  # true viscous [N m s/rad]
# The default gains are the real Indy7's, used at its 4 kHz rate; at 1 kHz the eq. (3) loop of
# joints 3-5 rings (dt·Kc/m_eff ≈ 1.7, see BoundedNric.sampling_ratio).
DT4 = 2.5e-4


class _TestPlant:
    """Stand-in real robot: pinocchio ABA + friction Fc tanh(q̇/0.05) + Fv q̇ + external torque."""

    def __init__(self, robot, q0, dt=DT4):
        self.model = robot.pinocchio_model()
        self.data = self.model.createData()
        self.q, self.dq, self.dt = q0.copy(), np.zeros(len(q0)), dt

    def step(self, tau, tau_ext=0.0):
        f = FC * np.tanh(self.dq / 0.05) + FV * self.dq
        self.dq = self.dq + self.dt * pin.aba(self.model, self.data, self.q, self.dq, tau + tau_ext - f)
        self.q = self.q + self.dt * self.dq


#: The runs these tests compare, as controller arguments.
RUNS = {"none": {"compensate": False}, "nric": {"bound": NoBound()}, "bounded-a15": {"bound": ConstantBound(15.0)}}


@pytest.fixture(scope="module")
def indy():
    robot = load_robot("indy7")
    cfg = default_config("indy7")
    return robot, cfg.replace(friction={j: None for j in cfg.joint_names}), RigidBody(robot)


def _joint_run(robot, cfg, run, ext=None, t_end=2.0):
    ctrl = BoundedNric(robot, cfg, **RUNS[run], space="joint", dt=DT4)
    plant = _TestPlant(robot, Q0)
    ctrl.reset(plant.q, plant.dq)
    n = int(round(t_end / DT4))
    err, q_log = np.empty((n, 6)), np.empty((n, 6))
    for k in range(n):
        t = k * DT4
        tgt = JointTarget(Q0 + 0.2 * np.sin(t), np.full(6, 0.2 * np.cos(t)), np.full(6, -0.2 * np.sin(t))) \
            if ext is None else JointTarget(Q0)
        tau = ctrl.step(t, plant.q, plant.dq, tgt)
        plant.step(tau, 0.0 if ext is None else ext(t))
        err[k], q_log[k] = plant.q - tgt.q, plant.q
    assert not ctrl.fault
    return err, q_log, ctrl


def test_nric_rejects_unmodelled_friction_in_joint_tracking(indy):
    """With no feed-forward, NRIC tracks a 0.2 rad sinusoid at least 10× better (RMS, every joint) than no compensation."""
    robot, cfg, _ = indy
    e_none, _, _ = _joint_run(robot, cfg, "none")
    e_nric, _, _ = _joint_run(robot, cfg, "nric")
    rms = lambda e: np.sqrt((e[len(e) // 2:] ** 2).mean(axis=0))  # noqa: E731
    assert np.all(rms(e_nric) < 0.1 * rms(e_none)), (rms(e_nric), rms(e_none))


PUSH = 60.0  # [N m] on joint1 from 0.5 s to 1.5 s, four times its α = 15 bound


def _push(t):
    return np.array([0.0, PUSH, 0.0, 0.0, 0.0, 0.0]) if 0.5 <= t < 1.5 else 0.0


def test_bounded_compensation_yields_to_a_push_that_nric_rejects(indy):
    """Under a push beyond the bound, bounded α = 15 moves joint1 at least 3× farther than NRIC."""
    robot, cfg, _ = indy
    _, q_b, _ = _joint_run(robot, cfg, "bounded-a15", ext=_push, t_end=1.5)
    _, q_n, _ = _joint_run(robot, cfg, "nric", ext=_push, t_end=1.5)
    d_b = np.abs(q_b[-1, 1] - Q0[1])
    d_n = np.abs(q_n[-1, 1] - Q0[1])
    assert d_b >= 3 * d_n, (d_b, d_n)


def test_bounded_compensation_returns_after_the_push(indy):
    """After the push, bounded α = 15 brings every joint back within 2 mrad (no friction-held offset).

    The return rate is set by the nominal PD of eq. (7) (ζ ≈ 0.2-0.35 with the default gains), so
    the check is over 6.1-6.5 s, 4.6 s after the release.
    """
    robot, cfg, _ = indy
    _, q_b, _ = _joint_run(robot, cfg, "bounded-a15", ext=_push, t_end=6.5)
    assert np.abs(q_b[int(1.4 / DT4), 1] - Q0[1]) > 0.01  # it did yield
    assert np.all(np.abs(q_b[int(6.1 / DT4):] - Q0) < 2e-3), np.abs(q_b[int(6.1 / DT4):] - Q0).max(axis=0)


def test_a_disturbance_within_the_bound_is_rejected_like_nric(indy):
    """A 5 N m push (below every α = 15 bound) is compensated fully: to_nominal → 0 and the error → 0."""
    robot, cfg, _ = indy
    small = lambda t: np.array([5.0, 5.0, 5.0, 0.0, 0.0, 0.0]) if t >= 0.5 else 0.0  # noqa: E731
    _, q_b, ctrl = _joint_run(robot, cfg, "bounded-a15", ext=small, t_end=3.0)
    assert np.all(np.abs(ctrl.last.to_nominal) < 1e-6)
    assert np.all(np.abs(q_b[-1] - Q0) < 1e-3), q_b[-1] - Q0


def test_task_space_nric_regulates_the_tcp_pose_through_friction(indy):
    """Task space: NRIC brings the TCP within 0.5 mm / 1 mrad of a pose 2 cm away; without compensation it stays 5× farther."""
    robot, cfg, body = indy
    p0, R0 = body.tcp_pose(Q0)
    tgt = TaskTarget(p0 + np.array([0.02, 0.0, -0.01]), pin.exp3(np.array([0.0, 0.05, 0.0])) @ R0)
    final = {}
    for mode in ("none", "nric"):
        ctrl = BoundedNric(robot, cfg, **RUNS[mode], space="task", dt=DT4)
        plant = _TestPlant(robot, Q0)
        ctrl.reset(plant.q, plant.dq)
        for k in range(int(1.5 / DT4)):
            plant.step(ctrl.step(k * DT4, plant.q, plant.dq, tgt))
        p, R = body.tcp_pose(plant.q)
        final[mode] = (np.linalg.norm(p - tgt.p), np.linalg.norm(pin.log3(tgt.R @ R.T)))
    assert final["nric"][0] < 5e-4 and final["nric"][1] < 1e-3, final
    assert final["none"][0] > 5 * final["nric"][0], final
