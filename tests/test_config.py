"""The controller config bcfe.toml: round trip, bundled default, and one message per malformed case."""
from __future__ import annotations

import copy
import tomllib

import numpy as np
import pytest
import tomli_w

from bcfe_tools.config import (
    BoundTable,
    ControllerConfig,
    NricGains,
    config_to_dict,
    default_config,
    default_config_path,
    load_config,
    save_config,
)
from bcfe_tools.errors import ConfigError
from bcfe_tools.friction import LugreParams


@pytest.fixture(scope="module")
def raw() -> dict:
    return tomllib.loads(default_config_path("indy7").read_text())


def _write(tmp_path, doc) -> str:
    p = tmp_path / "bcfe.toml"
    p.write_text(tomli_w.dumps(doc))
    return p


def test_default_config_matches_reference_gains():
    """The bundled Indy7 config loads and carries the published NRIC gains of the reference."""
    cfg = default_config("indy7")
    assert cfg.joint_names == tuple(f"joint{i}" for i in range(6))
    np.testing.assert_array_equal(cfg.nric.K, [550, 600, 450, 250, 250, 175])
    np.testing.assert_array_equal(cfg.nric.gamma, [80, 80, 50, 15, 15, 15])
    np.testing.assert_array_equal(cfg.nric.Kp, [20, 25, 10, 3, 3, 1.5])
    np.testing.assert_array_equal(cfg.nric.KI, [5, 5.5, 2.5, 0.8, 0.8, 0.6])


def test_round_trip_gives_same_values(tmp_path):
    """Writing a config (with a lugre joint, a none joint and a multi-row bound) and loading it gives the same values."""
    cfg = default_config("indy7")
    fr = dict(cfg.friction)
    fr["joint1"] = LugreParams(Fc=10.0, Fs=13.0, vs=0.02, sigma0=3e4, sigma1=150.0, sigma2=20.0)
    fr["joint2"] = None
    bd = dict(cfg.bound)
    bd["joint0"] = BoundTable(np.array([0.001, 0.01, 0.1, 1.0]), np.array([9.0, 7.5, 5.25, 5.25]))
    cfg = cfg.replace(friction=fr, bound=bd, provenance={"coverage": 0.99, "source": "test"})
    path = save_config(cfg, tmp_path / "bcfe.toml", header="round trip")
    back = load_config(path)
    assert config_to_dict(back) == config_to_dict(cfg)
    assert back.friction["joint1"] == fr["joint1"] and back.friction["joint2"] is None
    np.testing.assert_array_equal(back.bound["joint0"].value, [9.0, 7.5, 5.25, 5.25])


def test_bound_table_interpolates_and_is_flat_outside():
    """BoundTable.evaluate is piecewise-linear inside the table and flat outside it."""
    tab = BoundTable(np.array([0.1, 1.0]), np.array([10.0, 4.0]))
    np.testing.assert_allclose(tab.evaluate(np.array([0.0, 0.1, 0.55, 1.0, 5.0])), [10, 10, 7, 4, 4])
    assert BoundTable.constant(15.0).evaluate(3.0) == 15.0


def _set(doc, dotted, value):
    *path, last = dotted.split(".")
    d = doc
    for k in path:
        d = d[k]
    if value is _DEL:
        del d[last]
    else:
        d[last] = value


_DEL = object()

# (dotted key to change, new value, fragments the message must contain)
MALFORMED = [
    ("colour", "red", ["key 'colour'", "unknown key"]),
    ("nric.Kd", [1.0] * 6, ["key 'nric.Kd'", "unknown key"]),
    ("friction.joint0.Fx", 1.0, ["key 'friction.joint0.Fx'", "unknown key"]),
    ("control_rate_hz", "fast", ["key 'control_rate_hz'", "expected a number", "string"]),
    ("control_rate_hz", 0.0, ["key 'control_rate_hz'", "expected ≥ 100"]),
    ("control_rate_hz", 1e12, ["key 'control_rate_hz'", "out of range value 1e+12", "expected ≤ 20000"]),
    ("schema_version", 2, ["key 'schema_version'", "unsupported version 2"]),
    ("schema_version", 1.0, ["key 'schema_version'", "expected an integer"]),
    ("robot", 7, ["key 'robot'", "expected a string"]),
    ("robot", "no_such_robot.xml", ["key 'robot'", "robot model not found"]),
    ("nric.K", [550.0] * 5, ["key 'nric.K'", "wrong length 5", "expected 6"]),
    ("nric.K", 550.0, ["key 'nric.K'", "expected an array"]),
    ("nric.gamma", [80.0, 80.0, 50.0, 15.0, 15.0, 0.0], ["key 'nric.gamma[5]'", "expected ≥ 0.001"]),
    ("nric.K", [550.0, -1.0, 450.0, 250.0, 250.0, 175.0], ["key 'nric.K[1]'", "negative value -1"]),
    ("nric.KI", [5.0, 5.5, 60.0, 0.8, 0.8, 0.6], ["key 'nric.KI[2]'", "Kp² > 2 KI", "joint 'joint2'"]),
    ("nric.Kp", [20.0, 25.0, 10.0, True, 3.0, 1.5], ["key 'nric.Kp[3]'", "expected a number", "boolean"]),
    ("nominal.joint_space.kv", [5.0] * 7, ["key 'nominal.joint_space.kv'", "wrong length 7"]),
    ("nominal.task_space.M_d", [1.0] * 5, ["key 'nominal.task_space.M_d'", "wrong length 5", "expected 6"]),
    ("nominal.task_space.B_d", [40.0, 40.0, -40.0, 40.0, 40.0, 40.0], ["key 'nominal.task_space.B_d[2]'", "negative"]),
    ("limits.torque", [431.97] * 5 + [0.0], ["key 'limits.torque[5]'", "expected ≥ 0.001"]),
    ("limits", _DEL, ["key 'limits'", "missing"]),
    ("bound.joint9", {"velocity": [0.0], "value": [1.0]}, ["key 'bound.joint9'", "joint not in robot 'indy7'"]),
    ("bound.joint3", _DEL, ["key 'bound.joint3'", "missing", "one [bound.<joint>] table per joint"]),
    ("friction.jointX", {"model": "static", "Fc": 1.0, "Fv1": 1.0, "Fv2": 1.0}, ["key 'friction.jointX'", "joint not in robot"]),
    ("bound.joint0.velocity", [0.0, 0.2, 0.1], ["key 'bound.joint0.velocity'", "not strictly ascending at index 2"]),
    ("bound.joint0.velocity", [-0.1], ["key 'bound.joint0.velocity[0]'", "negative"]),
    ("bound.joint0.value", [15.0, 10.0], ["key 'bound.joint0.value'", "wrong length 2", "as many as"]),
    ("bound.joint0.value", [], ["key 'bound.joint0.value'", "wrong length 0"]),
    ("bound.joint0.value", [-15.0], ["key 'bound.joint0.value[0]'", "negative"]),
    ("friction.joint0.model", "coulomb", ["key 'friction.joint0.model'", "expected one of: static, lugre, asymmetric, none"]),
    ("friction.joint0.Fv2", _DEL, ["key 'friction.joint0.Fv2'", "missing"]),
    ("friction.joint0.Fv2", 0.0, ["key 'friction.joint0.Fv2'", "expected > 0"]),
    ("friction.joint0.Fc", -2.0, ["key 'friction.joint0.Fc'", "negative"]),
    ("nominal", {"joint_space": {"kp": [1.0] * 6, "kv": [1.0] * 6}}, ["key 'nominal.task_space'", "missing"]),
]


@pytest.mark.parametrize("key,value,fragments", MALFORMED, ids=[(f"{k} deleted" if v is _DEL else f"{k}={v!r}")[:40] for k, v, _ in MALFORMED])
def test_malformed_config_names_key_and_expectation(tmp_path, raw, key, value, fragments):
    """Each malformed key raises ConfigError naming the file, the key and what was expected."""
    doc = copy.deepcopy(raw)
    _set(doc, key, value)
    path = _write(tmp_path, doc)
    with pytest.raises(ConfigError) as info:
        load_config(path)
    msg = str(info.value)
    assert msg.startswith(str(path)), msg
    for frag in fragments:
        assert frag in msg, f"{frag!r} not in {msg!r}"


def test_not_toml_and_missing_file(tmp_path):
    """A missing file and a file that is not TOML each give a ConfigError naming the file."""
    with pytest.raises(ConfigError, match="not found"):
        load_config(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("robot = [unclosed")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(bad)


def test_programmatic_construction_is_validated():
    """Building the value types in code applies the same checks as loading a file."""
    with pytest.raises(ConfigError, match=r"Kp² > 2 KI"):
        NricGains(K=np.ones(2), gamma=np.ones(2), Kp=np.array([1.0, 1.0]), KI=np.array([0.1, 0.6]))
    cfg = default_config("indy7")
    with pytest.raises(ConfigError, match="key 'bound.joint5': missing"):
        ControllerConfig(**{**{f: getattr(cfg, f) for f in ("robot", "joint_names", "control_rate_hz", "friction",
                             "nric", "joint_gains", "task_gains", "torque_limit")},
                            "bound": {j: cfg.bound[j] for j in cfg.joint_names[:5]}})


def test_relative_robot_path_resolves_beside_the_config(tmp_path, raw):
    """A relative `robot` path is taken relative to the config file's folder."""
    import shutil

    from bcfe_tools.paths import robot_file

    shutil.copy(robot_file("indy7"), tmp_path / "arm.xml")
    doc = copy.deepcopy(raw)
    doc["robot"] = "arm.xml"
    cfg = load_config(_write(tmp_path, doc))
    assert cfg.robot == str((tmp_path / "arm.xml").resolve()) and cfg.n == 6


def test_loading_reads_joint_names_without_building_models(tmp_path, raw, monkeypatch):
    """Loading a config parses the model's joint names from its XML: no MuJoCo or pinocchio model
    is built (both loaders are made to fail)."""
    import shutil

    import bcfe_tools.robot as robot_mod
    from bcfe_tools.paths import robot_file

    shutil.copy(robot_file("indy7"), tmp_path / "arm2.xml")

    def refuse(path):
        raise AssertionError(f"a simulator model was built for {path}")

    monkeypatch.setattr(robot_mod, "_load_mujoco", refuse)
    monkeypatch.setattr(robot_mod, "_load_pinocchio", refuse)
    doc = copy.deepcopy(raw)
    doc["robot"] = "arm2.xml"
    assert load_config(_write(tmp_path, doc)).joint_names == tuple(f"joint{i}" for i in range(6))


def test_xml_joint_names_equal_the_full_loader():
    """The XML reader gives the full loader's joint names, in model order, for every bundled robot
    (MJCF and URDF, locked joints left out) and the test pendulum (a comment with '--' in it)."""
    from pathlib import Path

    from bcfe_tools.config._joints import _mjcf_names, _urdf_names
    from bcfe_tools.paths import bundled_robots, robot_file
    from bcfe_tools.robot import load_robot

    files = [robot_file(n) for n in bundled_robots()] + [Path(__file__).parent / "data" / "pendulum.xml"]
    for p in files:
        parse = _urdf_names if p.suffix == ".urdf" else _mjcf_names
        assert parse(p) == load_robot(p).joint_names, p


def test_unknown_key_lists_the_known_ones(tmp_path, raw):
    """An unknown key's message lists the keys the table accepts."""
    doc = copy.deepcopy(raw)
    doc["nric"]["Kd"] = [1.0] * 6
    with pytest.raises(ConfigError, match=r"key 'nric.Kd': unknown key \(expected one of: K, gamma, Kp, KI\)"):
        load_config(_write(tmp_path, doc))
