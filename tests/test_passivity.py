"""Energy at the contact port (Plant.port_power, bcfe_tools/scenarios/passivity.py) on cases
with a known answer: synthetic power traces, and a passive PD-damped arm pressed sliding into
the plate and pushed, whose energy must balance and come out passive."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from bcfe_tools.plant import Plant, Plate, Push, Scene
from bcfe_tools.scenarios.passivity import PLATE, PLATE_TANGENTIAL, PUSH, port_energy
from bcfe_tools.scenarios.rectangle import tool_lowest_point


def _power(t, plate=None, tangential=None, push=None):
    P = np.zeros((len(t), 3))
    for col, v in ((PLATE, plate), (PLATE_TANGENTIAL, tangential), (PUSH, push)):
        if v is not None:
            P[:, col] = v
    return P


def test_a_spring_contact_returns_what_it_took():
    """Power of a linear contact pressed and released (P = −k δ δ̇ for 0 < t < 1): E falls to
    −½ k δ_max² and comes back to 0; the margin is min E + S(t0)."""
    t = np.linspace(0.0, 2.0, 20001)
    k, dmax = 1e5, 1e-3
    depth = dmax * np.clip(np.sin(np.pi * t), 0.0, None)
    rate = np.gradient(depth, t)
    P = _power(t, plate=np.where(depth > 0, -k * depth * rate, 0.0))
    pe = port_energy(t, P, lambda kk: 0.01)
    assert pe.plate_energy_min_j == pytest.approx(-0.5 * k * dmax**2, rel=0.01)
    assert pe.plate_energy_end_j == pytest.approx(0.0, abs=0.01 * 0.5 * k * dmax**2)
    assert pe.plate_friction_energy_j == 0.0 and pe.push_t0_s is None
    assert pe.port_energy_min_j == pe.plate_energy_min_j
    assert pe.passivity_margin_j == pytest.approx(pe.port_energy_min_j + 0.01)


def test_a_push_that_moves_the_tcp_puts_energy_in():
    """10 N along a 5 mm/s motion for 1 s: the push port gets +0.05 J, from the step that
    starts at t = 0 (its storage is read there)."""
    t = np.linspace(0.0, 1.0, 1001)
    push = np.full(len(t), 0.05)
    push[0] = 0.0
    seen = []
    pe = port_energy(t, _power(t, push=push), lambda kk: seen.append(kk) or 0.0)
    assert pe.push_t0_s == 0.0 and pe.t0_s == 0.0 and 0 in seen
    assert pe.push_energy_end_j == pytest.approx(0.05, rel=1e-9)
    assert pe.push_energy_min_j == pytest.approx(0.0, abs=1e-12)
    assert pe.plate_t0_s is None


def test_no_contact_no_numbers():
    t = np.linspace(0.0, 1.0, 11)
    pe = port_energy(t, np.zeros((11, 3)), lambda kk: 0.0)
    assert pe.t0_s is None and pe.passivity_margin_j is None and pe.push_passivity_margin_j is None


def _energy(model, data) -> float:
    d = mujoco.MjData(model)
    d.qpos[:], d.qvel[:] = data.qpos, data.qvel
    mujoco.mj_forward(model, d)
    return float(d.energy.sum())


def test_a_pd_arm_pressed_into_the_plate_balances_and_is_passive(robot, rb, profile):
    """No gravity, no friction: τ = Kp (q_d − q) − Kd q̇ with q_d 20 mm below the plate and
    10 mm sideways (the tool slides), then a 180 N push. The port's work must balance the
    arm's kinetic energy and the controller's work (exact for MuJoCo's step); the port
    power must be the plate's full constraint force on the arm; and the arm, a spring plus
    dampers, must be passive at the port: E(t) ≥ −S(t0) with S = ½q̇ᵀMq̇ + ½eᵀKp e."""
    q0 = np.array([0.0, -0.3, -1.6, 0.0, -1.2, 0.0])
    p, _ = rb.tcp_pose(q0)
    low = tool_lowest_point(robot, q0)
    plate = Plate(pos=np.array([p[0], p[1], low - 0.0005 - 0.005]), half_size=np.array([0.1, 0.1, 0.005]))
    push = Push(t_start=0.25, duration=0.2, force=np.array([0.0, 150.0, 100.0]), ramp=0.05)
    qd = q0 + np.linalg.pinv(rb.tcp_jacobian(q0)[:3]) @ np.array([0.0, 0.01, -0.02])
    pl = Plant(robot, profile, scene=Scene(plate=plate, push=push), ideal=True, rate_hz=4000)
    pl.model.opt.gravity[:] = 0.0
    pl.model.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    pl.reset(q0)
    Kp = np.array([3000.0, 3000.0, 1500.0, 300.0, 300.0, 300.0])
    Kd = 0.05 * Kp
    steps = 2400
    power = np.zeros((steps, 3))
    t = np.arange(steps) * pl.dt
    w_act = np.zeros(steps)
    stored = np.zeros(steps)
    kin0 = _energy(pl.model, pl.data)
    e = q0 - qd
    stored[0] = kin0 + 0.5 * e @ (Kp * e)
    v0 = pl.true_dq
    for k in range(1, steps):
        q, dq = pl.true_q, pl.true_dq
        pl.step(Kp * (qd - q) - Kd * dq)
        power[k] = pl.port_power()
        v = pl.true_dq
        w_act[k] = w_act[k - 1] + pl.applied_torque @ (0.5 * (v0 + v)) * pl.dt
        if pl.data.ncon:   # the only constraints are the plate's contacts
            assert power[k, PLATE] == pytest.approx(pl.data.qfrc_constraint @ (0.5 * (v0 + v)), rel=1e-9, abs=1e-9)
        v0 = v
        e = pl.true_q - qd
        stored[k] = _energy(pl.model, pl.data) + 0.5 * e @ (Kp * e)
    w_port = np.cumsum((power[:, PLATE] + power[:, PUSH]) * pl.dt)
    kin = _energy(pl.model, pl.data)
    assert np.abs(power[:, PLATE]).max() > 1.0 and power[:, PUSH].max() > 1.0
    assert w_port[-1] + w_act[-1] == pytest.approx(kin - kin0, abs=1e-4 * np.abs(w_port).max())  # O(dt²) per step
    tan = np.cumsum(power[:, PLATE_TANGENTIAL] * pl.dt)
    assert tan[-1] < -1e-3    # sliding: the plate's friction took energy from the arm
    pe = port_energy(t, power, lambda k: stored[k])
    assert pe.plate_t0_s is not None and pe.push_t0_s == pytest.approx(push.t_start, abs=2 * pl.dt)
    assert pe.passivity_margin_j > 0.0 and pe.push_passivity_margin_j > 0.0
    assert pe.push_energy_end_j > 0.0   # a spring-damper keeps part of what the push put in as heat
