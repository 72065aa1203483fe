"""The friction feed-forward's temperature law: ``[temperature.<joint>]`` in bcfe.toml, the
numpy feed-forward and the controller's kernel parameters at a measured temperature."""
from __future__ import annotations

import numpy as np
import pytest

from bcfe_tools.config import TemperatureCoeffs, default_config, load_config, save_config
from bcfe_tools.control.feedforward import friction_at_temperature, friction_feedforward
from bcfe_tools.errors import ConfigError


def _hot_config():
    cfg = default_config("indy7")
    return cfg.replace(temperature={"joint3": TemperatureCoeffs(a_coulomb=-0.003, a_viscous=-0.01, t_ref=25.0)})


def test_temperature_table_round_trips_and_is_checked(tmp_path):
    cfg = _hot_config()
    save_config(cfg, tmp_path / "bcfe.toml")
    back = load_config(tmp_path / "bcfe.toml")
    assert set(back.temperature) == {"joint3"} and back.temperature["joint3"].a_viscous == -0.01
    text = (tmp_path / "bcfe.toml").read_text()
    (tmp_path / "bad.toml").write_text(text.replace("a_viscous = -0.01", "a_viscous = 0.5"))
    with pytest.raises(ConfigError, match=r"bad.toml.*temperature.joint3.a_viscous"):
        load_config(tmp_path / "bad.toml")
    (tmp_path / "bad2.toml").write_text(text.replace("[temperature.joint3]", "[temperature.elbow]"))
    with pytest.raises(ConfigError, match=r"temperature.elbow.*not in robot"):
        load_config(tmp_path / "bad2.toml")


def test_feedforward_follows_the_measured_temperature():
    """Coulomb part × (1 + a_c ΔT), viscous part × (1 + a_v ΔT) on the joint with coefficients;
    the others and the nominal case (no temperature) unchanged; the controller's packed
    kernel parameters follow set_temperature."""
    from bcfe_tools.control.nric import BoundedNric
    from bcfe_tools.control import _kernels as kern
    from bcfe_tools.robot import load_robot

    cfg = _hot_config()
    names = cfg.joint_names
    temp = np.full(len(names), 45.0)
    dq = np.full(len(names), 0.5)
    nominal = friction_feedforward(dq, cfg.friction, names)
    assert np.array_equal(friction_feedforward(dq, cfg.friction, names, temperature=cfg.temperature), nominal)
    hot = friction_feedforward(dq, cfg.friction, names, temperature=cfg.temperature, temp=temp)
    k = names.index("joint3")
    assert np.array_equal(np.delete(hot, k), np.delete(nominal, k))
    p = cfg.friction["joint3"].as_dict()
    want = {"Fc": p["Fc"] * (1 - 0.06), "Fv1": p["Fv1"] * (1 - 0.2)}
    assert friction_at_temperature(cfg.friction, cfg.temperature, temp, names)["joint3"].as_dict() == \
        pytest.approx({**p, **want}, rel=1e-12)
    assert hot[k] < nominal[k]
    ctrl = BoundedNric(load_robot("indy7"), cfg)
    rows = slice(kern.P_FRICTION, kern.P_FRICTION + 3)
    before = ctrl._P[rows, k].copy()
    ctrl.set_temperature(temp)
    assert ctrl._P[rows, k] == pytest.approx([want["Fc"], want["Fv1"], p["Fv2"]], rel=1e-12)
    ctrl.set_temperature(None)
    assert np.array_equal(ctrl._P[rows, k], before)


def test_scenario_loop_takes_the_feedforward_to_the_measured_temperature(robot, profile, monkeypatch):
    """simulate() applies the config's temperature law at the motor temperature the plant
    reports: a run with coefficients (t_ref 20 K below the plant's motors)
    gives exactly the commands of a run whose friction parameters were written at that
    temperature, and differs from the run at the nominal parameters."""
    from bcfe_tools.plant import Plant
    import bcfe_tools.scenarios.simulate as sim
    from bcfe_tools.scenarios import build_scenario
    from bcfe_tools.scenarios.trace import bounded_run

    monkeypatch.setattr(sim, "TEMPERATURE_PERIOD_S", 100.0)  # one update, at t = 0
    simulate = sim.simulate
    cfg = default_config("indy7")
    sc = build_scenario("exp1", robot, duration=1.0)
    temp0 = Plant(robot, profile, seed=0, rate_hz=cfg.control_rate_hz).reset(sc.q0).temp
    coeffs = {j: TemperatureCoeffs(a_coulomb=-0.003, a_viscous=-0.01, t_ref=float(temp0[i]) - 20.0)
              for i, j in enumerate(cfg.joint_names)}
    hot = cfg.replace(temperature=coeffs)
    at_temp = cfg.replace(friction=friction_at_temperature(cfg.friction, coeffs, temp0, cfg.joint_names))
    spec = bounded_run("exp1", 15.0)
    runs = [simulate(spec, sc, robot, c, profile, seed=0).tau for c in (hot, at_temp, cfg)]
    assert np.array_equal(runs[0], runs[1])
    assert not np.allclose(runs[0], runs[2], rtol=0, atol=1e-2)
