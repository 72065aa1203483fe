"""Physics of the simulated plant against independent truth. Plants are
stepped at 1 kHz (four 0.25 ms plant steps per call): step counts below are ms."""
from __future__ import annotations


import numpy as np
import pytest

from bcfe_tools.friction import lugre_steady_state
from bcfe_tools.plant import Plant
from bcfe_tools.plant import load_profile as _load_profile

Q0 = np.array([0.0, -0.5, -1.5, 0.0, -1.1416, 0.0])  # [rad] arm bent, tool pointing down


def load_profile(name):
    """A bundled profile with a quiet drive (no applied-torque ripple, no encoder jitter, no
    latency): these tests measure the friction law; the drive is tested in test_plant_sensors."""
    return _load_profile(name).with_drive(torque_noise=0.0).with_sensors(encoder_noise=0.0, latency_ticks=0)


@pytest.fixture(scope="module")
def plain(profile):
    """The default profile with every extra effect off: pure LuGre + Stribeck + sensors."""
    return load_profile("indy7_default").with_effects(load_dependent_coulomb=False, ripple=False, thermal=False)


def _hold(plant, rb, extra, steps):
    """Apply g(q_true) + extra for ``steps`` ticks; return the true positions (steps, n)."""
    out = np.empty((steps, plant.n))
    for k in range(steps):
        plant.step(rb.gravity(plant.true_q) + extra)
        out[k] = plant.true_q
    return out


def _ramp_and_hold(plant, rb, j, level, ramp, hold):
    """Ramp joint j's torque (on top of g(q_true)) to ``level`` [N m] in ``ramp`` [s], hold
    it for ``hold`` [s]; return joint j's true positions [rad] over the whole run."""
    extra = np.zeros(plant.n)
    steps = int(round((ramp + hold) / plant.dt))
    out = np.empty(steps)
    for k in range(steps):
        extra[j] = level * min(1.0, (k + 1) * plant.dt / ramp)
        plant.step(rb.gravity(plant.true_q) + extra)
        out[k] = plant.true_q[j]
    return out


@pytest.mark.parametrize("name", ["indy7_default", "indy7_alt"])
@pytest.mark.parametrize("j", range(6))
def test_joint_sticks_below_breakaway(robot, rb, name, j):
    """Ramped in 0.5 s to 0.8 Fs (all effects on), a joint moves < 2 Fs/σ0 in 10 s of holding."""
    profile = load_profile(name)
    jt = profile.joints[robot.joint_names[j]]
    plant = Plant(robot, profile, seed=1, rate_hz=1000)
    plant.reset(Q0)
    q = _ramp_and_hold(plant, rb, j, 0.8 * jt.Fs, 0.5, 10.0)
    drift = np.abs(q - Q0[j]).max()
    assert drift < 2 * jt.Fs / jt.sigma0, f"{robot.joint_names[j]} moved {drift:.3g} rad"


@pytest.mark.parametrize("j,frac", [(0, 0.3), (2, 0.6), (5, 0.8)])
def test_presliding_follows_lugre_curve(robot, rb, plain, j, frac):
    """A slow ramp to τ < Fs deflects the joint by −(Fs/σ0) ln(1 − τ/Fs) (LuGre, q̇ ≪ vs) within 3 %."""
    jt = plain.joints[robot.joint_names[j]]
    plant = Plant(robot, plain, seed=1, rate_hz=1000)
    plant.reset(Q0)
    q = _ramp_and_hold(plant, rb, j, frac * jt.Fs, 1.0, 0.5)
    expected = -(jt.Fs / jt.sigma0) * np.log(1.0 - frac)
    assert abs((q[-1] - Q0[j]) - expected) < 0.03 * expected


@pytest.mark.parametrize("j", [0, 4])
def test_torque_above_breakaway_slides(robot, rb, plain, j):
    """A constant torque of 1.2 Fs starts the joint sliding (displacement ≫ Fs/σ0 in 0.3 s)."""
    jt = plain.joints[robot.joint_names[j]]
    plant = Plant(robot, plain, seed=1, rate_hz=1000)
    plant.reset(Q0)
    extra = np.zeros(6)
    extra[j] = 1.2 * jt.Fs
    q = _hold(plant, rb, extra, 300)
    assert q[-1, j] - Q0[j] > 20 * jt.Fs / jt.sigma0
    assert plant.true_dq[j] > 0


@pytest.mark.parametrize("j,v", [(0, 0.004), (0, -0.02), (0, 0.3), (4, 0.01), (4, -0.05), (4, 0.5)])
def test_steady_friction_matches_stribeck_plus_viscous(robot, rb, plain, j, v):
    """At constant velocity the mean measured τ − g(q) equals sign(v) g(v) + σ2 v within 1 %."""
    jt = plain.joints[robot.joint_names[j]]
    plant = Plant(robot, plain, seed=2, rate_hz=1000)
    plant.reset(Q0)
    kp = np.array([1500, 1500, 800, 200, 200, 100.0])   # [N m/rad] hold the other joints
    kv = np.array([150, 150, 80, 20, 20, 10.0])         # [N m s/rad]
    kpv, kiv = 40 * kp[j] / 100, 400 * kp[j] / 100     # velocity PI of joint j
    integ, ff = 0.0, jt.Fs * np.sign(v)
    target = Q0.copy()
    samples, vel = [], []
    for k in range(2500):
        q, dq = plant.true_q, plant.true_dq
        target[j] = Q0[j] + v * k * plant.dt
        err_v = v - dq[j]
        integ += err_v * plant.dt
        tau = rb.gravity(q) + kp * (target - q) - kv * dq
        tau[j] = rb.gravity(q)[j] + ff + kpv * err_v + kiv * integ
        m = plant.step(tau)
        if k >= 1500:
            samples.append(m.tau[j] - rb.gravity(q)[j])
            vel.append(plant.true_dq[j])
    vbar = float(np.mean(vel))
    assert abs(vbar - v) < 1e-3 * abs(v) + 1e-6, f"velocity {vbar} not held at {v}"
    expected = float(lugre_steady_state(vbar, jt.Fc, jt.Fs, jt.vs, jt.sigma2))
    got = float(np.mean(samples))
    assert abs(got - expected) < 0.01 * abs(expected), f"friction {got:.4f} vs analytic {expected:.4f}"


def test_same_seed_same_trajectory(robot, rb, profile):
    """Two plants with the same seed give bit-identical measurements; another seed differs."""
    runs = []
    for seed in (7, 7, 8):
        plant = Plant(robot, profile, seed=seed, rate_hz=1000)
        m = plant.reset(Q0)
        log = []
        for k in range(400):
            tau = rb.gravity(m.q) + 30.0 * np.sin(0.01 * k) * np.array([1, 1, 0.5, 0.2, 0.2, 0.2])
            m = plant.step(tau)
            log.append(np.concatenate([m.q, m.dq, m.tau, m.temp]))
        runs.append(np.array(log))
    assert np.array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])


def test_changing_the_profile_changes_the_motion(robot, rb):
    """The same torque sequence moves the arm differently under the default and alt profiles."""
    finals = []
    for name in ("indy7_default", "indy7_alt"):
        plant = Plant(robot, load_profile(name), seed=0, rate_hz=1000)
        plant.reset(Q0)
        for k in range(1000):
            plant.step(rb.gravity(plant.true_q) + np.array([40, 30, 12, 4, 4, 4.0]) * np.sin(0.004 * k))
        finals.append(plant.true_q)
    assert np.abs(finals[0] - finals[1]).max() > 1e-2


@pytest.mark.parametrize("name,j", [("indy7_default", 5), ("indy7_alt", 1)])
def test_one_ms_step_converges_to_fine_integration(robot, rb, name, j):
    """Stick-slip under a ±1.5 Fs square wave at the 1 ms step matches 16 substeps per step:
    position within 1 % of the motion's range, friction RMS within 10 % of Fs (measured
    4.2–8.5 % on default joint0/5 and alt joint1/4; see docs/plant.md)."""
    base = load_profile(name)
    jt = base.joints[robot.joint_names[j]]
    runs = []
    for sub in (1, 16):
        plant = Plant(robot, base.replace(substeps=sub), seed=0, rate_hz=1000)
        plant.reset(Q0)
        q, f = np.empty(1500), np.empty(1500)
        extra = np.zeros(6)
        for k in range(1500):
            extra[j] = 1.5 * jt.Fs * np.sign(np.sin(0.005 * k))
            plant.step(rb.gravity(plant.true_q) + extra)
            q[k], f[k] = plant.true_q[j], plant.friction_torque[j]
        runs.append((q, f))
    (q1, f1), (q16, f16) = runs
    assert np.abs(q1 - q16).max() < 0.01 * np.ptp(q16)
    assert np.sqrt(np.mean((f1 - f16) ** 2)) < 0.10 * jt.Fs


@pytest.mark.parametrize("name,j", [("indy7_alt", 4), ("indy7_default", 5)])
def test_slow_velocity_loop_has_no_numerical_limit_cycle(robot, rb, name, j):
    """A PID velocity loop on measured signals at 0.02 rad/s is as steady at the 1 ms step as
    with 8 substeps per step (the friction step adds no limit cycle of its own)."""
    v, ticks = 0.02, 3000
    ripple = []
    for sub in (1, 8):
        plant = Plant(robot, load_profile(name).replace(substeps=sub), seed=0, rate_hz=1000)
        m = plant.reset(Q0)
        J = rb.mass_matrix(Q0).diagonal()
        kp, kd, ki = 3 * J * 80.0 ** 2, 3 * np.maximum(J, 0.5) * 80.0, J[j] * 80.0 ** 3
        integ, vel = 0.0, np.empty(ticks)
        for k in range(ticks):
            q_ref = Q0.copy()
            q_ref[j] += v * k * plant.dt
            e, de = q_ref - m.q, -m.dq
            de[j] += v
            integ += ki * e[j] * plant.dt
            tau = rb.gravity(m.q) + kp * e + kd * de
            tau[j] += integ
            m = plant.step(tau)
            vel[k] = plant.true_dq[j]
        ripple.append(np.std(vel[ticks // 2:]) / v)
    assert ripple[0] < 0.05 and ripple[0] < 3 * ripple[1] + 0.01, ripple
