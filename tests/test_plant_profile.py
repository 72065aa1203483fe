"""Plant profiles: bundled files load, and bad input gives one ProfileError naming file and key."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from bcfe_tools.errors import ProfileError
from bcfe_tools.paths import plant_profile_file
from bcfe_tools.plant import Plant, bundled_profiles, load_profile

DEFAULT_TEXT = plant_profile_file("indy7_default").read_text()


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "plant.toml"
    path.write_text(text)
    return path


def _set(text: str, joint: str, key: str, value: str) -> str:
    """Replace ``key = ...`` inside [joints.<joint>] of the profile text."""
    head, sep, rest = text.partition(f"[joints.{joint}]\n")
    body, nxt, tail = rest.partition("\n[")
    body, n = re.subn(rf"^{key} = .*$", f"{key} = {value}" if value else "", body, flags=re.M)
    assert n == 1
    return head + sep + body + nxt + tail


def test_bundled_profiles_match_the_indy7_and_differ(robot):
    """Both bundled profiles load with one entry per Indy7 joint and different ground truth."""
    assert {"indy7_default", "indy7_alt"} <= set(bundled_profiles())
    a, b = load_profile("indy7_default"), load_profile("indy7_alt")
    assert a.joint_names == b.joint_names == robot.joint_names
    for name in robot.joint_names:
        ja, jb = a.joints[name], b.joints[name]
        assert all(1.2 - 1e-9 <= x.Fs / x.Fc <= 1.4 + 1e-9 for x in (ja, jb))
        assert ja.Fc != jb.Fc and ja.vs != jb.vs and ja.Fs / ja.Fc != pytest.approx(jb.Fs / jb.Fc)


def test_bundled_magnitudes_are_indy7_like():
    """Coulomb levels are tens of N m at J1–J2 and a few N m at J4–J6; σ0 is 1e4–1e5 N m/rad."""
    for name in ("indy7_default", "indy7_alt"):
        j = list(load_profile(name).joints.values())
        assert all(10 <= x.Fc <= 40 for x in j[:2]) and all(1 <= x.Fc <= 6 for x in j[3:])
        assert all(1e4 <= x.sigma0 <= 1e5 for x in j)


def test_sigma1_follows_the_critical_damping_rule(robot):
    """σ1 = 2 √(σ0 J) − σ2 with J the joint's inertia M_ii at q = 0 (within 0.1 N m s/rad)."""
    import mujoco

    model = robot.mujoco_model()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    M = np.zeros((robot.n, robot.n))
    mujoco.mj_fullM(model, data, M)
    for name in ("indy7_default", "indy7_alt"):
        for i, jt in enumerate(load_profile(name).joints.values()):
            assert jt.sigma1 == pytest.approx(2 * np.sqrt(jt.sigma0 * M[i, i]) - jt.sigma2, abs=0.1)


def test_path_and_name_give_the_same_profile():
    """Loading by bundled name or by the file's path gives equal ground truth."""
    a = load_profile("indy7_default")
    b = load_profile(plant_profile_file("indy7_default"))
    assert a.joints == b.joints and a.sensors == b.sensors


@pytest.mark.parametrize(
    "edit,key",
    [
        (lambda t: _set(t, "joint2", "Fc", "-1.0"), "joints.joint2.Fc"),
        (lambda t: _set(t, "joint4", "sigma0", ""), "joints.joint4.sigma0"),
        (lambda t: _set(t, "joint1", "vs", '"fast"'), "joints.joint1.vs"),
        (lambda t: _set(t, "joint0", "Fs", "10.0"), "joints.joint0.Fs"),
        (lambda t: _set(t, "joint3", "thermal_time_constant", "0.0"), "joints.joint3.thermal_time_constant"),
        (lambda t: t.replace("[joints.joint0]\n", "[joints.joint0]\nFcc = 1.0\n"), "joints.joint0.Fcc"),
        (lambda t: t.replace("latency_ticks = 1", "latency_ticks = 1001"), "sensors.latency_ticks"),
        (lambda t: t.replace("latency_ticks = 1", "latency_ticks = 1.5"), "sensors.latency_ticks"),
        (lambda t: t.replace("latency_ticks = 1", "latency_ticks = -1"), "sensors.latency_ticks"),
        (lambda t: t.replace("encoder_noise = 0.5", "encoder_noise = -1"), "sensors.encoder_noise"),
        (lambda t: t.replace("friction_scale = 1.0", "friction_scale = 0"), "drive.friction_scale"),
        (lambda t: t.replace("friction_scale = 1.0", "friction_scale = 1e6"), "drive.friction_scale"),
        (lambda t: t.replace("torque_noise = 0.001", "torque_noise = nan"), "drive.torque_noise"),
        (lambda t: t.replace("initial = 25.0", "initial = 1e9"), "thermal.initial"),
        (lambda t: t.replace("ripple = true", "ripple = 1"), "effects.ripple"),
        (lambda t: t.replace("torque_noise = 0.003", "torque_noise = -0.1"), "sensors.torque_noise"),
        (lambda t: re.sub(r"^dt = .*$", "", t, flags=re.M), "dt"),
        (lambda t: t.replace("schema_version = 1", "schema_version = 2"), "schema_version"),
    ],
)
def test_bad_key_names_file_and_key(tmp_path, edit, key):
    """A missing, negative, mistyped or unknown key raises ProfileError naming file and key."""
    path = _write(tmp_path, edit(DEFAULT_TEXT))
    with pytest.raises(ProfileError) as info:
        load_profile(path)
    msg = str(info.value)
    assert str(path) in msg and key in msg and "\n" not in msg


def test_unparsable_or_missing_file_is_a_profile_error(tmp_path):
    """Invalid TOML and a missing file each give one ProfileError naming the file."""
    bad = _write(tmp_path, "schema_version = = 1\n")
    with pytest.raises(ProfileError, match=re.escape(str(bad)) + ".*not valid TOML"):
        load_profile(bad)
    with pytest.raises(ProfileError, match="nowhere.toml.*not found.*indy7_default"):
        load_profile(tmp_path / "nowhere.toml")


def test_joints_not_matching_the_model_are_rejected(tmp_path, robot):
    """A profile with a missing or misnamed joint is refused by Plant, naming file and joints."""
    start = DEFAULT_TEXT.index("[joints.joint5]")
    five = _write(tmp_path, DEFAULT_TEXT[:start])
    with pytest.raises(ProfileError, match=re.escape(str(five)) + ".*'joints'.*5 joints.*has 6"):
        Plant(robot, load_profile(five))
    renamed = tmp_path / "renamed.toml"
    renamed.write_text(DEFAULT_TEXT.replace("[joints.joint3]", "[joints.wrist1]"))
    with pytest.raises(ProfileError, match="wrist1.*joint3"):
        Plant(robot, load_profile(renamed))


def test_programmatic_joint_change_is_validated():
    """with_joint refuses a negative parameter or an unknown key, naming the key."""
    prof = load_profile("indy7_default")
    assert prof.with_joint("joint1", Fc=5.0).joints["joint1"].Fc == 5.0
    with pytest.raises(ProfileError, match="joints.joint1.sigma2"):
        prof.with_joint("joint1", sigma2=-1.0)
    with pytest.raises(ProfileError, match="joints.joint1.mu"):
        prof.with_joint("joint1", mu=0.1)


def test_every_profile_key_is_documented():
    """Each key of the bundled profile appears (as `key`) in docs/plant.md."""
    import tomllib

    doc = (Path(__file__).resolve().parents[1] / "docs" / "plant.md").read_text()
    data = tomllib.loads(DEFAULT_TEXT)
    keys = {k for k, v in data.items() if not isinstance(v, dict)}
    for table in ("effects", "sensors", "thermal", "plate"):
        keys |= set(data[table])
    keys |= set(data["joints"]["joint0"])
    missing = sorted(k for k in keys if f"`{k}`" not in doc)
    assert not missing, f"undocumented profile keys: {missing}"
