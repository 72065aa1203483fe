"""Fault injection: every drive/sensor/thermal option of the plant profile,
at a sane but clearly non-default level, keeps the closed loop finite and latches no
controller fault, and it really changes the loop (not a silently ignored key)."""
from __future__ import annotations

import numpy as np
import pytest

from bcfe_tools.config import default_config
from bcfe_tools.plant import load_profile
from bcfe_tools.scenarios.metrics import position_error, rms
from bcfe_tools.scenarios.simulate import simulate
from bcfe_tools.scenarios.registry import build_scenario
from bcfe_tools.scenarios.trace import bounded_run

SECONDS = 1.2  # the hold and the start of the first edge


@pytest.fixture(scope="module")
def env(robot):
    cfg = default_config("indy7")
    prof = load_profile("indy7_default")
    sc = build_scenario("exp1", robot, duration=SECONDS)
    base = simulate(bounded_run("exp1", 15.0), sc, robot, cfg, prof, seed=2)
    return cfg, prof, sc, base


FAULTS = {
    "drive ripple x5": lambda p: p.with_drive(torque_noise=5 * p.drive.torque_noise),
    "torque reading noise x5": lambda p: p.with_sensors(torque_noise=5 * p.sensors.torque_noise),
    "encoder jitter 3 counts": lambda p: p.with_sensors(encoder_noise=3.0),
    "latency 0 ticks": lambda p: p.with_sensors(latency_ticks=0),
    "latency 3 ticks": lambda p: p.with_sensors(latency_ticks=3),
    "friction x0.7": lambda p: p.with_drive(friction_scale=0.7),
    "friction x1.5": lambda p: p.with_drive(friction_scale=1.5),
    "cold start 5 C": lambda p: p.with_thermal(initial=5.0, ambient=5.0),
    "hot start 60 C": lambda p: p.with_thermal(initial=60.0, ambient=40.0),
}


@pytest.mark.parametrize("name", list(FAULTS))
def test_fault_keeps_the_loop_finite_and_unlatched(robot, env, name):
    cfg, prof, sc, base = env
    tr = simulate(bounded_run("exp1", 15.0), sc, robot, cfg, FAULTS[name](prof), seed=2)
    for sig in (tr.q, tr.dq, tr.tau, tr.tau_a, tr.p):
        assert np.all(np.isfinite(sig))
    assert not tr.fault.any(), f"{name}: fault latched at t = {tr.t[tr.fault.argmax()]:.3f} s"
    assert np.abs(tr.tau).max() < 0.9 * robot.effort_limit.max()
    err = rms(position_error(tr.p, tr.p_des))
    assert err < 3e-3, f"{name}: RMS tracking error {err * 1e3:.2f} mm"
    if name.startswith("torque reading"):   # the controller never reads the measured torque
        np.testing.assert_array_equal(tr.tau, base.tau)
    else:
        assert not np.array_equal(tr.tau, base.tau), f"{name}: the option changed nothing"


def test_same_seed_same_trace_other_seed_other_trace(robot, env):
    """Determinism with every noise on: the same seed is bit-identical, another seed differs."""
    cfg, prof, sc, base = env
    again = simulate(bounded_run("exp1", 15.0), sc, robot, cfg, prof, seed=2)
    other = simulate(bounded_run("exp1", 15.0), sc, robot, cfg, prof, seed=3)
    np.testing.assert_array_equal(again.tau, base.tau)
    np.testing.assert_array_equal(again.p, base.p)
    assert not np.array_equal(other.tau, base.tau)
