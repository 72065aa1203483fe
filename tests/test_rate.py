"""The control rate against the plant: a run's control period must
be a whole number of plant steps; the bundled config runs at the real Indy7's 4 kHz without
a sampled-loop warning; gains_for_rate gives passing K for other rates."""
from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app
from bcfe_tools.config import default_config, save_config
from bcfe_tools.control import BoundedNric
from bcfe_tools.control.checks import gains_for_rate, smallest_effective_inertia
from bcfe_tools.errors import ConfigError
from bcfe_tools.paths import plant_profile_file
from bcfe_tools.plant import Plant, load_profile
from bcfe_tools.plant.plant import plant_steps_per_period
from bcfe_tools.scenarios.plan import plan_runs
from bcfe_tools.scenarios.runner import prepare


def _profile_1ms(tmp_path):
    text = re.sub(r"^dt = .*$", "dt = 0.001", plant_profile_file("indy7_default").read_text(), flags=re.M)
    p = tmp_path / "plant_1ms.toml"
    p.write_text(text)
    return p


@pytest.mark.parametrize("rate,ok", [(4000, 1), (2000, 2), (1000, 4), (3000, None), (8000, None), (1e12, None)])
def test_rate_must_divide_the_plant_step_rate(rate, ok):
    prof = load_profile("indy7_default")
    if ok is None:
        with pytest.raises(ConfigError, match="control_rate_hz"):
            plant_steps_per_period(prof, rate)
    else:
        assert plant_steps_per_period(prof, rate) == ok


def test_plant_period_is_the_control_period(robot):
    """At 1 kHz on the 0.25 ms plant one step advances 1 ms (four plant steps)."""
    plant = Plant(robot, load_profile("indy7_default"), rate_hz=1000)
    plant.reset(np.zeros(6))
    m = plant.step(np.zeros(6))
    assert plant.dt == pytest.approx(1e-3) and m.t == pytest.approx(1e-3)


def test_2khz_config_on_a_1ms_plant_is_refused_before_running(tmp_path, monkeypatch, capsys):
    """D5: control_rate_hz = 2000 on a plant stepping at 1 ms: one line, exit 2, nothing written."""
    monkeypatch.setenv("BCFE_RUNS", str(tmp_path / "runs"))
    cfg = tmp_path / "bcfe.toml"
    save_config(default_config("indy7").replace(control_rate_hz=2000.0), cfg)
    with pytest.raises(ConfigError, match="control_rate_hz = 2000 Hz.*1 ms"):
        prepare(plan_runs("exp1", "nric"), config=cfg, profile=str(_profile_1ms(tmp_path)))
    out = tmp_path / "out"
    code = run_guarded(app, ["run", "--config", str(cfg), "--profile", str(_profile_1ms(tmp_path)),
                             "--scenario", "exp1", "--mode", "nric", "--duration", "0.1", "--out", str(out)])
    err = capsys.readouterr()
    assert code == 2 and "control_rate_hz" in err.err + err.out and "Traceback" not in err.err + err.out
    assert not out.exists()


def test_bundled_config_has_no_sampled_loop_warning_at_its_rate(robot):
    """The bundled config (4 kHz, the real Indy7's gains) passes the sampling check at the
    scenario start pose and at 64 other poses; at 1 kHz the same gains would warn."""
    from bcfe_tools.scenarios.registry import build_scenario

    cfg = default_config("indy7")
    assert cfg.control_rate_hz == 4000.0
    poses = [build_scenario("exp1", robot).q0] + list(np.random.default_rng(0).uniform(-2, 2, (64, 6)))
    for q in poses:
        ctrl = BoundedNric(robot, cfg, space="task")
        assert ctrl.sampling_ratio(q).max() <= 1.0
    with pytest.warns(RuntimeWarning, match="rings at the Nyquist"):
        BoundedNric(robot, cfg, space="task", dt=1e-3).reset(poses[0], np.zeros(6))


@pytest.mark.parametrize("rate", [500.0, 1000.0, 2000.0])
def test_gains_for_rate_pass_the_check(robot, rb, rate):
    """K from gains_for_rate keeps dt·(K + 1/γ²)/m_eff ≤ 0.8 at sampled poses and at others,
    lowers K only where needed, and leaves γ, Kp, KI alone."""
    cfg = default_config("indy7")
    g = cfg.nric
    m_eff = smallest_effective_inertia(rb, robot.lower, robot.upper)
    K = gains_for_rate(g.K, g.gamma, m_eff, rate)
    assert np.all(K <= g.K) and np.all(K > 0)
    assert np.any(K < g.K)  # the 4 kHz gains do not all pass below 4 kHz
    new = cfg.replace(control_rate_hz=rate, nric=type(g)(**{**g.__dict__, "K": K}))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for q in np.random.default_rng(1).uniform(-2, 2, (16, 6)):
            BoundedNric(robot, new, space="task").reset(q, np.zeros(6))


def test_identify_control_rate_is_checked_and_kept_apart_from_the_log_rate(tmp_path, capsys):
    """`identify --control-rate` must divide the plant's step rate (3 kHz on the 4 kHz plant: one
    line, exit 2, nothing written) and is refused with --log (whose rate is --rate)."""
    out = tmp_path / "id"
    code = run_guarded(app, ["identify", "--joints", "joint5", "--control-rate", "3000", "--out", str(out)])
    err = capsys.readouterr()
    assert code == 2 and "control_rate_hz = 3000 Hz" in err.err + err.out and "Traceback" not in err.err + err.out
    assert not out.exists()
    log = tmp_path / "log.csv"
    log.write_text("q_joint5,dq_joint5,tau_joint5\n0,0,0\n")
    code = run_guarded(app, ["identify", "--log", str(log), "--control-rate", "2000", "--out", str(out)])
    err = capsys.readouterr()
    assert code == 2 and "--control-rate is for the simulated sweep" in err.err + err.out
    assert not out.exists()


def test_identify_sweep_runs_at_the_control_rate(robot):
    """The sweep's loop and log run at the asked rate (2 kHz: 0.5 ms samples) with gains that
    pass the sampled-damper rule at that rate."""
    from bcfe_tools.identify.design import SweepDesign
    from bcfe_tools.identify.sweep import run_sweeps

    log = run_sweeps(robot, load_profile("indy7_default"), ["joint5"],
                     SweepDesign(n_speeds=2, plateau_s=0.3, centres=1), seed=0, workers=1, rate_hz=2000.0)
    assert np.allclose(np.diff(log.t[:100]), 5e-4)
    K = gains_for_rate(np.array([1e4]), np.inf, np.array([0.1]), 250.0)
    assert K[0] * (1 / 250.0) / 0.1 == pytest.approx(0.8)
