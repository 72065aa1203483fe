"""The scenario runner's compiled blocks of ticks (bcfe_tools/scenarios/_loop.py) give the
Python per-tick loop's trace bit for bit: in free space, in plate contact, under a push, with
the feed-forward following the motor temperature, and across a controller fault (the
compiled blocks hand the rest of the run to the Python loop at the faulting tick)."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from bcfe_tools.config import default_config
from bcfe_tools.plant import Push, load_profile
from bcfe_tools.robot import load_robot
from bcfe_tools.scenarios import build_scenario
from bcfe_tools.scenarios.path import PathSample
from bcfe_tools.scenarios.simulate import simulate
from bcfe_tools.scenarios.trace import bounded_run, ideal_run, none_run

SIGNALS = ("t", "q", "dq", "tau", "tau_a", "to_real", "bound", "p", "R", "p_des", "plate_force", "port_power",
           "fault")


@pytest.fixture(scope="module")
def env():
    return load_robot("indy7"), default_config("indy7"), load_profile("indy7_default")


def _same(a, b) -> None:
    for name in SIGNALS:
        x, y = getattr(a, name), getattr(b, name)
        assert (x is None) == (y is None), name
        if x is not None:
            np.testing.assert_array_equal(x, y, err_msg=name)
    assert a.warnings == b.warnings and a.sim_warnings == b.sim_warnings


@pytest.fixture(scope="module")
def contact_and_push(env):
    """Exp2 at the faster setting to 3.5 s (plate contact from ~2.7 s), a push at 3.0-3.4 s on top."""
    robot, _, _ = env
    sc = build_scenario("exp2", robot, speed=0.06)
    return replace(sc, duration=3.5, push=Push(t_start=3.0, duration=0.4, force=np.array([0.0, 40.0, -40.0]),
                                               ramp=0.1))


@pytest.mark.parametrize("make", [lambda: bounded_run("exp2", 15.0), lambda: none_run("exp2"),
                                  lambda: ideal_run("exp2")], ids=["bounded", "none", "ideal"])
def test_compiled_blocks_equal_the_python_loop_in_contact_and_push(env, contact_and_push, make):
    robot, cfg, prof = env
    spec = make()
    fast = simulate(spec, contact_and_push, robot, cfg, prof, seed=4)
    slow = simulate(spec, contact_and_push, robot, cfg, prof, seed=4, loop="python")
    _same(fast, slow)
    if not spec.ideal:  # the case exercised what it is meant to
        assert (fast.plate_force > 1.0).sum() > 500
        assert np.abs(fast.port_power[:, 2]).max() > 0.0


def test_compiled_blocks_follow_the_temperature_law(env):
    """A config with [temperature.*] coefficients re-packs the feed-forward between blocks."""
    from bcfe_tools.config.controller import TemperatureCoeffs

    robot, cfg, prof = env
    coeffs = {j: TemperatureCoeffs(a_coulomb=-0.003, a_viscous=-0.01, t_ref=25.0) for j in cfg.joint_names}
    hot = cfg.replace(temperature=coeffs)
    sc = build_scenario("exp1", robot, duration=0.6)
    warm = prof.with_thermal(initial=60.0, ambient=40.0)
    fast = simulate(bounded_run("exp1", 15.0), sc, robot, hot, warm, seed=1)
    slow = simulate(bounded_run("exp1", 15.0), sc, robot, hot, warm, seed=1, loop="python")
    _same(fast, slow)
    plain = simulate(bounded_run("exp1", 15.0), sc, robot, cfg, warm, seed=1)
    assert not np.array_equal(fast.tau, plain.tau)


class _PathWithHole:
    """A scenario path whose target is NaN from ``t_bad`` on (the controller's plausibility
    check latches a fault there)."""

    def __init__(self, path, t_bad: float) -> None:
        self.path, self.t_bad = path, t_bad

    def sample_grid(self, t):
        g = self.path.sample_grid(t)
        p = g.p.copy()
        p[np.asarray(t) >= self.t_bad] = np.nan
        return PathSample(p, g.v, g.a)

    def __getattr__(self, name):
        return getattr(self.path, name)


def test_a_fault_hands_the_run_to_the_python_loop(env):
    robot, cfg, prof = env
    sc = build_scenario("exp1", robot, duration=0.5)
    sc = replace(sc, path=_PathWithHole(sc.path, 0.3))
    fast = simulate(bounded_run("exp1", 15.0), sc, robot, cfg, prof, seed=1)
    slow = simulate(bounded_run("exp1", 15.0), sc, robot, cfg, prof, seed=1, loop="python")
    _same(fast, slow)
    k = int(np.argmax(fast.fault))
    assert fast.fault[k] and fast.fault[k:].all() and not fast.fault[:k].any()
    assert fast.t[k] == pytest.approx(0.3, abs=1e-3)


def test_an_unknown_loop_is_refused(env, contact_and_push):
    robot, cfg, prof = env
    with pytest.raises(ValueError, match="loop must be"):
        simulate(bounded_run("exp2", 15.0), contact_and_push, robot, cfg, prof, seed=4, loop="fast")


def test_a_controller_with_its_own_step_runs_as_written(env):
    """A BoundedNric subclass that changes step() is never replaced by the compiled tick."""
    from bcfe_tools.control import BoundedNric

    class Offset(BoundedNric):
        def step(self, t, q, dq, target):
            return super().step(t, q, dq, target) + 0.5

    robot, cfg, prof = env
    sc = build_scenario("exp1", robot, duration=0.2)
    plain = simulate(bounded_run("exp1", 15.0), sc, robot, cfg, prof, seed=1)
    fast = simulate(bounded_run("exp1", 15.0), sc, robot, cfg, prof, seed=1, controller=Offset)
    slow = simulate(bounded_run("exp1", 15.0), sc, robot, cfg, prof, seed=1, controller=Offset, loop="python")
    _same(fast, slow)
    np.testing.assert_array_equal(fast.tau[0], plain.tau[0] + 0.5)


def test_this_mujoco_build_gets_the_compiled_contact_reads():
    """The bundled MuJoCo passes the layout checks, so the tests above ran compiled blocks."""
    from bcfe_tools.plant import _contacts, _kernels

    if not _kernels.mj_step_address():
        pytest.skip("no C mj_step to call on this build: the plant steps from Python")
    assert _contacts.layout() is not None


def test_without_a_checked_layout_the_python_reads_give_the_same_run(env, contact_and_push, monkeypatch):
    """A build whose contact layout fails its checks: the plant reads contacts through the
    binding, the run goes through the Python loop, and only the port power's last bits differ
    (numpy's products instead of the kernel's)."""
    from bcfe_tools.plant import _contacts

    robot, cfg, prof = env
    sc = replace(contact_and_push, duration=3.1)
    fast = simulate(bounded_run("exp2", 15.0), sc, robot, cfg, prof, seed=4)
    monkeypatch.setattr(_contacts, "_LAYOUT", None)
    monkeypatch.setattr(_contacts, "_LAYOUT_DONE", True)
    slow = simulate(bounded_run("exp2", 15.0), sc, robot, cfg, prof, seed=4)
    for name in SIGNALS:
        if name != "port_power":
            np.testing.assert_array_equal(getattr(fast, name), getattr(slow, name), err_msg=name)
    assert (fast.plate_force > 1.0).sum() > 100
    np.testing.assert_allclose(fast.port_power, slow.port_power, rtol=1e-12, atol=1e-12)
