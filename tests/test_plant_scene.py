"""The scene: a rigid plate with contact and a push at the TCP. The
plant is stepped at 1 kHz (four 0.25 ms plant steps per call), the step counts below are ms."""
from __future__ import annotations

import numpy as np
import pytest

from bcfe_tools.plant import Plant, Plate, Push, Scene, load_profile

Q0 = np.array([0.0, -0.5, -1.5, 0.0, -1.1416, 0.0])  # [rad] tool pointing straight down
TOOL_REACH = 0.045  # [m] lowest robot geom below the TCP: the flange capsule's end cap


@pytest.fixture(scope="module")
def plate(rb):
    p, _ = rb.tcp_pose(Q0)
    top = p[2] - TOOL_REACH - 0.002                           # 2 mm below the tool
    return Plate(pos=[p[0], p[1], top - 0.005], half_size=[0.2, 0.2, 0.005])


def test_plate_carries_the_push_at_rest(robot, rb, plate):
    """Pressed by a 50 N push on the frictionless arm, the plate reports 50 N (±5 %) at rest."""
    push = Push(t_start=0.2, duration=5.0, force=[0.0, 0.0, -50.0], ramp=0.2)
    plant = Plant(robot, load_profile("indy7_default"), rate_hz=1000, scene=Scene(plate=plate, push=push), ideal=True)
    plant.reset(Q0)
    damping = np.array([5, 5, 5, 1, 1, 1.0])                  # [N m s/rad]
    for _ in range(2000):
        plant.step(rb.gravity(plant.true_q) - damping * plant.true_dq)
    assert np.abs(plant.true_dq).max() < 1e-3                 # at rest
    assert plant.plate_force() == pytest.approx(50.0, rel=0.05)


@pytest.mark.parametrize("force", [50.0, 400.0])
def test_plate_contact_is_about_as_stiff_as_acrylic_on_steel(robot, rb, plate, force):
    """Pressed at rest, the contact stiffness F/δ is 2e6–2e7 N/m (Hertz for a 45 mm steel cap on
    acrylic: 3.7e6 N/m at 50 N, 7.4e6 N/m at 400 N)."""
    push = Push(t_start=0.1, duration=5.0, force=[0.0, 0.0, -force], ramp=0.2)
    plant = Plant(robot, load_profile("indy7_default"), rate_hz=1000, scene=Scene(plate=plate, push=push), ideal=True)
    plant.reset(Q0)
    damping = np.array([5, 5, 5, 1, 1, 1.0])                  # [N m s/rad]
    for _ in range(1200):
        plant.step(rb.gravity(plant.true_q) - damping * plant.true_dq)
    depth = plate.top()[2] - (plant.tcp_pose()[0][2] - TOOL_REACH)   # [m]
    assert 2e6 < plant.plate_force() / depth < 2e7


def test_plate_stops_the_tcp_of_the_real_plant(robot, rb, plate):
    """A joint PD aiming 5 cm below the plate is stopped on it, never more than 2 mm in."""
    plant = Plant(robot, load_profile("indy7_default"), rate_hz=1000, scene=Scene(plate=plate), seed=0)
    m = plant.reset(Q0)
    J = rb.tcp_jacobian(Q0)
    q_goal = Q0 + np.linalg.lstsq(J, np.array([0, 0, -0.05, 0, 0, 0]), rcond=None)[0]
    kp = np.array([3000, 3000, 1500, 300, 300, 100.0])
    kv = np.array([150, 150, 80, 15, 15, 5.0])
    depth = []
    for _ in range(1500):
        m = plant.step(rb.gravity(m.q) + kp * (q_goal - m.q) - kv * m.dq)
        depth.append(plate.top()[2] - (plant.tcp_pose()[0][2] - TOOL_REACH))   # [m] into the plate
    force = plant.plate_force()
    assert force > 50.0                                       # it presses hard
    v_tcp = rb.tcp_jacobian(plant.true_q) @ plant.true_dq
    assert abs(v_tcp[2]) < 1e-3                               # stopped along the normal [m/s]
    assert max(depth) < 2e-3


def test_push_acts_at_the_tcp(robot, rb):
    """A push's first velocity change is h M⁻¹ Jᵀ F with J the TCP Jacobian (force at the TCP)."""
    F = np.array([20.0, -10.0, 5.0])
    plant = Plant(robot, load_profile("indy7_default"), rate_hz=1000, ideal=True,
                  scene=Scene(push=Push(t_start=0.0005, duration=1.0, force=F, ramp=0.0)))
    plant.reset(Q0)
    plant.step(rb.gravity(plant.true_q))                      # t = 0: before the push
    v1, q1 = plant.true_dq, plant.true_q
    plant.step(rb.gravity(q1))                                # t = 1 ms: full push
    dv = plant.true_dq - v1
    wrench = np.concatenate([F, np.zeros(3)])
    want = plant.dt * np.linalg.solve(rb.mass_matrix(q1), rb.tcp_jacobian(q1).T @ wrench)
    np.testing.assert_allclose(dv, want, rtol=2e-3, atol=1e-9)


def test_push_is_a_trapezoid_in_time():
    """Push.scale rises linearly over the ramp, holds 1, falls, and is 0 outside the window."""
    push = Push(t_start=1.0, duration=1.0, force=[0, 0, 10], ramp=0.25)
    ts = [0.5, 1.0, 1.125, 1.25, 1.5, 1.875, 2.0, 2.5]
    assert [push.scale(t) for t in ts] == pytest.approx([0, 0, 0.5, 1, 1, 0.5, 0, 0])
    np.testing.assert_allclose(push.force_at(1.125), [0, 0, 5])
