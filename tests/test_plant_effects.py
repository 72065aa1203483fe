"""The ground-truth effects the fitted models do not capture, each switchable."""
from __future__ import annotations


import numpy as np
import pytest

from bcfe_tools.plant import Plant
from bcfe_tools.plant import load_profile as _load_profile

Q0 = np.array([0.0, -0.5, -1.5, 0.0, -1.1416, 0.0])  # [rad]


def load_profile(name):
    """A bundled profile with a quiet drive (no applied-torque ripple, no encoder jitter, no
    latency): these tests measure the friction law; the drive is tested in test_plant_sensors."""
    return _load_profile(name).with_drive(torque_noise=0.0).with_sensors(encoder_noise=0.0, latency_ticks=0)
KP = np.array([1500, 1500, 800, 200, 200, 100.0])    # [N m/rad] hold the other joints
KV = np.array([150, 150, 80, 20, 20, 10.0])          # [N m s/rad]


def _only(**on):
    """The default profile with only the named effects switched on."""
    base = dict(load_dependent_coulomb=False, ripple=False, thermal=False)
    base.update(on)
    return load_profile("indy7_default").with_effects(**base)


def _slide(plant, rb, j, v, steps):
    """Drive joint j at velocity v [rad/s] (true-state PI), others held; yield each tick."""
    plant.reset(Q0)
    integ, target = 0.0, Q0.copy()
    for k in range(steps):
        q, dq = plant.true_q, plant.true_dq
        g = rb.gravity(q)
        target[j] = Q0[j] + v * k * plant.dt
        integ += (v - dq[j]) * plant.dt
        tau = g + KP * (target - q) - KV * dq
        tau[j] = g[j] + 30.0 * np.sign(v) + 4 * KP[j] / 10 * (v - dq[j]) + 4 * KP[j] * integ
        plant.step(tau)
        yield k, g


def _ripple(jt, q):
    return 1 + jt.ripple1 * np.sin(q + jt.ripple1_phase) + jt.ripple2 * np.sin(2 * q + jt.ripple2_phase)


def test_ripple_modulates_coulomb_with_position(robot, rb):
    """With ripple on, sliding friction is (1 + r1 sin(q+φ1) + r2 sin(2q+φ2)) g(v) + σ2 v."""
    prof = _only(ripple=True)
    jt = prof.joints["joint0"]
    plant = Plant(robot, prof, seed=0)
    got, want, flat = [], [], []
    for k, _ in _slide(plant, rb, 0, 0.6, 2500):
        if k >= 500:
            q, v = plant.true_q[0], plant.true_dq[0]
            got.append(plant.friction_torque[0])
            g = jt.Fc + (jt.Fs - jt.Fc) * np.exp(-((v / jt.vs) ** 2))
            want.append(np.sign(v) * g * _ripple(jt, q) + jt.sigma2 * v)
            flat.append(np.sign(v) * g + jt.sigma2 * v)
    got, want, flat = np.array(got), np.array(want), np.array(flat)
    np.testing.assert_allclose(got, want, rtol=2e-3)
    # the ripple is really there: the law without it misses by far more
    assert np.abs(got - flat).max() > 5 * np.abs(got - want).max()


def test_coulomb_grows_with_load_torque(robot, rb):
    """With load dependence on, a gravity-loaded joint's Coulomb level is Fc + k_load |g(q)|."""
    prof = _only(load_dependent_coulomb=True)
    jt = prof.joints["joint1"]
    plant = Plant(robot, prof, seed=0)
    got, want = [], []
    for k, g in _slide(plant, rb, 1, 0.2, 1500):
        if k >= 700:
            v = plant.true_dq[1]
            got.append(plant.friction_torque[1])
            want.append(np.sign(v) * (jt.Fc + jt.load_coeff * abs(g[1])) + jt.sigma2 * v)
    np.testing.assert_allclose(got, want, rtol=1e-2)
    assert min(abs(x) for x in want) > jt.Fc + 0.5 * jt.load_coeff * 30  # the load is really there


@pytest.mark.parametrize("arm, j, q0", [("ur5", 0, np.zeros(6)), ("indy7", 1, Q0)], ids=["ur5-base", "indy7-joint1"])
def test_load_dependent_coulomb_stays_smooth_at_speed(arm, j, q0):
    """At 0.8 × the velocity limit the load-dependent Coulomb adds only what the load asks for:
    sliding friction within 0.1 N m of the same run without load dependence + k_load |g(q)| (the
    link-side load at constant speed: gravity, none on the UR5's base), and no chatter.

    Fed back unlagged from the previous step, the friction → load → friction loop
    limit-cycled at the 0.25 ms step (UR5 base at 2.5 rad/s: friction ±400 N m every 3 steps,
    mean |τ_load| ~170 N m, sliding friction +3 N m, which the identification duly measured;
    Indy7 joint1 at 2.1 rad/s: friction std 21 N m)."""
    from bcfe_tools.dynamics import RigidBody
    from bcfe_tools.robot import load_robot

    robot = load_robot(arm)
    rb = RigidBody(robot)
    v = 0.8 * robot.velocity_limit[j]
    J = rb.mass_matrix(q0).diagonal()
    kp, kd = 400 * J, 40 * J
    stats = []
    for on in (True, False):
        prof = load_profile(f"{arm}_default").with_effects(load_dependent_coulomb=on, ripple=False, thermal=False)
        jt = prof.joints[robot.joint_names[j]]
        plant = Plant(robot, prof, seed=0)
        plant.reset(q0, np.where(np.arange(robot.n) == j, v, 0.0))
        target, integ, f, load = q0.copy(), 0.0, [], []
        for k in range(2000):                    # 0.5 s; the second half measured
            q, dq = plant.true_q, plant.true_dq
            g = rb.gravity(q)
            target[j] = q0[j] + v * k * plant.dt
            integ += (target[j] - q[j]) * plant.dt
            tau = g + kp * (target - q) - kd * dq
            tau[j] += jt.Fc + jt.sigma2 * v + kd[j] * v + 4000 * J[j] * integ
            plant.step(tau)
            if k >= 1000:
                f.append(plant.friction_torque[j])
                load.append(jt.load_coeff * abs(g[j]))
        stats.append((np.mean(f), np.std(f), np.mean(load)))
    (mean_on, std_on, extra), (mean_off, _, _) = stats
    assert abs(mean_on - mean_off - extra) < 0.1
    assert std_on < 1.0


def test_motor_heats_to_the_thermal_steady_state(robot, rb):
    """Holding against gravity, the motor temperature rises to T_amb + R · c_cu · τ² (±2 %)."""
    prof = _only(thermal=True).with_joint("joint1", thermal_time_constant=1.0)
    jt = prof.joints["joint1"]
    plant = Plant(robot, prof.with_sensors(temp_resolution=0.0), seed=0)
    plant.reset(Q0)
    for _ in range(int(round(8.0 / plant.dt))):   # 8 time constants
        m = plant.step(rb.gravity(plant.true_q))
    tau = plant.applied_torque[1]
    rise = jt.thermal_resistance * jt.copper_loss * tau**2            # [K]
    assert rise > 1.0
    np.testing.assert_allclose(m.temp[1] - prof.thermal.ambient, rise, rtol=0.02)
    assert m.temp[0] == pytest.approx(prof.thermal.ambient, abs=1e-6)  # joint0 carries no load


def test_hot_motor_has_less_friction(robot, rb):
    """At 45 °C sliding friction is Fc (1 − α_c ΔT) sign v + σ2 (1 − α_v ΔT) v, below the cold value."""
    base = _only(thermal=True)
    hot = base.replace(thermal={**base.thermal.model_dump(), "initial": 45.0, "ambient": 45.0})
    jt = base.joints["joint0"]
    result = {}
    for name, prof in (("cold", base), ("hot", hot)):
        plant = Plant(robot, prof, seed=0)
        f = []
        for k, _ in _slide(plant, rb, 0, 0.5, 1200):
            if k >= 800:
                f.append(plant.friction_torque[0])
        result[name] = (np.mean(f), plant.temperature[0], plant.true_dq[0])
    f_hot, T, v = result["hot"]
    dT = T - base.thermal.reference
    want = jt.Fc * (1 - jt.temp_coeff_coulomb * dT) + jt.sigma2 * (1 - jt.temp_coeff_viscous * dT) * v
    assert f_hot == pytest.approx(want, rel=1e-2)
    assert f_hot < 0.9 * result["cold"][0]
