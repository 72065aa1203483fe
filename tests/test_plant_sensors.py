"""Sensors, saturation and the ideal plant (sensors like a real cobot's)."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from bcfe_tools.plant import Plant

Q0 = np.array([0.0, -0.5, -1.5, 0.0, -1.1416, 0.0])  # [rad]


def _wave(k, rb, q):
    """A command that makes every joint slide back and forth: g(q) + 1.5 Fs-ish wave [N m]."""
    return rb.gravity(q) + np.array([45, 35, 15, 8, 8, 8.0]) * np.sin(2 * np.pi * 0.5 * k * 1e-3)


def _run(plant, rb, steps):
    m = plant.reset(Q0)
    meas, true_q = [m], [plant.true_q]
    for k in range(steps):
        m = plant.step(_wave(k, rb, plant.true_q))
        meas.append(m)
        true_q.append(plant.true_q)
    return meas, np.array(true_q)


def test_encoder_is_quantised_to_one_count(robot, rb, profile):
    """Measured q is a whole number of encoder counts; without jitter and delay it is within
    half a count of the truth."""
    plant = Plant(robot, profile.with_sensors(encoder_noise=0.0, latency_ticks=0), seed=0)
    meas, true_q = _run(plant, rb, 800)
    q = np.array([m.q for m in meas])
    step = 2 * np.pi / (profile.sensors.encoder_counts * robot.gear_ratio)   # [rad]
    counts = q / step
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
    assert np.all(np.abs(q - true_q) <= 0.5 * step * (1 + 1e-9))
    assert np.ptp(q, axis=0).min() > 100 * step.max()  # the arm really moved


def test_encoder_jitter_has_the_profile_sigma(robot, rb, profile):
    """With encoder_noise = 2 counts the reading − truth (in counts) has σ ≈ √(2² + 1/12)
    (jitter + quantisation) and zero mean, and the readings stay whole counts."""
    plant = Plant(robot, profile.with_sensors(encoder_noise=2.0, latency_ticks=0), seed=1)
    meas, true_q = _run(plant, rb, 3000)
    step = 2 * np.pi / (profile.sensors.encoder_counts * robot.gear_ratio)
    q = np.array([m.q for m in meas])
    np.testing.assert_allclose(q / step, np.round(q / step), atol=1e-6)
    err = ((q - true_q) / step)[1:]
    np.testing.assert_allclose(err.std(axis=0), np.sqrt(4 + 1 / 12), rtol=0.08)
    assert np.all(np.abs(err.mean(axis=0)) < 0.2)


def test_velocity_is_filtered_encoder_difference(robot, rb, profile):
    """Measured q̇ equals a first-order low-pass (cut-off from the profile) of Δq_meas / dt."""
    plant = Plant(robot, profile, seed=0)
    meas, _ = _run(plant, rb, 800)
    q = np.array([m.q for m in meas])
    dq = np.array([m.dq for m in meas])
    beta = 1 - np.exp(-2 * np.pi * profile.sensors.velocity_filter_hz * plant.dt)
    ref = np.empty_like(dq)
    ref[0] = dq[0]
    for k in range(1, len(q)):
        ref[k] = ref[k - 1] + beta * ((q[k] - q[k - 1]) / plant.dt - ref[k - 1])
    np.testing.assert_allclose(dq, ref, atol=1e-9)


def test_torque_noise_has_the_profile_sigma(robot, rb, profile):
    """Measured τ − applied torque has zero mean and σ = 0.3 % of the effort limit (±10 %)."""
    plant = Plant(robot, profile.with_sensors(latency_ticks=0), seed=3)
    plant.reset(Q0)
    err = []
    for k in range(4000):
        m = plant.step(_wave(k, rb, plant.true_q))
        err.append(m.tau - plant.applied_torque)
    err = np.array(err)
    sigma = profile.sensors.torque_noise * robot.effort_limit
    np.testing.assert_allclose(err.std(axis=0), sigma, rtol=0.1)
    assert np.all(np.abs(err.mean(axis=0)) < 4 * sigma / np.sqrt(len(err)))


def test_drive_ripple_is_on_the_applied_torque(robot, rb, profile):
    """The torque the drive produces = saturated command + Gaussian ripple of σ =
    drive.torque_noise × effort limit (±10 %), zero mean, fresh every tick; a zero ripple
    applies the command exactly."""
    plant = Plant(robot, profile, seed=4)
    plant.reset(Q0)
    err = []
    for k in range(4000):
        cmd = _wave(k, rb, plant.true_q)
        plant.step(cmd)
        err.append(plant.applied_torque - np.clip(cmd, -robot.effort_limit, robot.effort_limit))
    err = np.array(err)
    sigma = profile.drive.torque_noise * robot.effort_limit
    assert profile.drive.torque_noise > 0
    np.testing.assert_allclose(err.std(axis=0), sigma, rtol=0.1)
    assert np.all(np.abs(err.mean(axis=0)) < 4 * sigma / np.sqrt(len(err)))
    assert np.abs(np.corrcoef(err[1:, 0], err[:-1, 0])[0, 1]) < 0.06
    quiet = Plant(robot, profile.with_drive(torque_noise=0.0), seed=4)
    quiet.reset(Q0)
    cmd = _wave(3, rb, Q0)
    quiet.step(cmd)
    np.testing.assert_array_equal(quiet.applied_torque, cmd)


def test_commands_saturate_at_effort_limits(robot, profile):
    """A command of twice the effort limit is applied (and measured, noise-free) at the limit."""
    plant = Plant(robot, profile.with_sensors(torque_noise=0.0, latency_ticks=0).with_drive(torque_noise=0.0), seed=0)
    plant.reset(Q0)
    cmd = 2.0 * robot.effort_limit * np.array([1, -1, 1, -1, 1, -1])
    m = plant.step(cmd)
    np.testing.assert_array_equal(plant.applied_torque, np.sign(cmd) * robot.effort_limit)
    np.testing.assert_array_equal(m.tau, np.sign(cmd) * robot.effort_limit)


@pytest.mark.parametrize("lat", [1, 3, 7])
def test_latency_delays_every_reading(robot, rb, profile, lat):
    """With latency_ticks = L each measurement equals the undelayed one of L ticks before."""
    runs = []
    for ticks in (0, lat):
        plant = Plant(robot, profile.with_sensors(latency_ticks=ticks), seed=5)
        plant.reset(Q0)
        rows = []
        for k in range(300):
            m = plant.step(_wave(k, rb, plant.true_q))   # command from the truth: same motion
            rows.append(np.concatenate([m.q, m.dq, m.tau, m.temp]))
        runs.append(np.array(rows))
    np.testing.assert_array_equal(runs[1][lat:], runs[0][:-lat])


def test_ideal_plant_is_the_bare_rigid_body(robot, rb, profile):
    """ideal=True: zero friction, exact sensors, and the same motion as a bare MuJoCo model."""
    plant = Plant(robot, profile, seed=0, ideal=True)
    m = plant.reset(Q0)
    model = robot.mujoco_model()
    model.opt.timestep = plant.dt   # the plant's step (the bundled profiles: 0.25 ms)
    data = mujoco.MjData(model)
    data.qpos[:] = Q0
    for k in range(500):
        tau = np.clip(_wave(k, rb, m.q), -robot.effort_limit, robot.effort_limit)
        m = plant.step(tau)
        data.qfrc_applied[:] = tau
        mujoco.mj_step(model, data)
        np.testing.assert_array_equal(plant.friction_torque, 0.0)
        np.testing.assert_array_equal(m.q, plant.true_q)
        np.testing.assert_array_equal(m.dq, plant.true_dq)
        np.testing.assert_array_equal(m.tau, tau)
    np.testing.assert_allclose(plant.true_q, data.qpos, atol=1e-12)


def test_real_plant_differs_from_ideal(robot, rb, profile):
    """The same command sequence ends elsewhere on the real plant than on the ideal one."""
    ends = []
    for ideal in (False, True):
        plant = Plant(robot, profile, seed=0, ideal=ideal)
        _run(plant, rb, 500)
        ends.append(plant.true_q)
    assert np.abs(ends[0] - ends[1]).max() > 1e-2


def test_bad_commands_are_refused_with_the_joint_named(robot, profile):
    """A NaN command raises ValueError naming the joint; a wrong-length command names the size."""
    plant = Plant(robot, profile, seed=0)
    plant.reset(Q0)
    with pytest.raises(ValueError, match="non-finite torque command for joint2"):
        plant.step(np.array([0, 0, np.nan, 0, 0, 0.0]))
    assert np.all(np.isfinite(plant.true_q))
    with pytest.raises(ValueError, match="needs 6 values.*shape \\(5,\\)"):
        plant.step(np.zeros(5))
    assert plant.step([0, 0, 0, 0, 0, 0]).q.shape == (6,)   # a list is converted
