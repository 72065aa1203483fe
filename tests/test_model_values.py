"""Robot model values and init-robot (docs/reliability.md, class "physical magnitudes"):
a model's gear ratios and limits must be physical, init-robot writes only files that load,
its output paths are checked first, and an MJCF's own actuators do not act in the plant."""
from __future__ import annotations

import numpy as np
import pytest

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app
from bcfe_tools.errors import ModelError
from bcfe_tools.paths import robot_file
from bcfe_tools.robot import load_robot
from cli_checks import one_line_error

LINK = """<link name="{name}"><inertial><origin xyz="0 0 0.1"/><mass value="1"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>"""


def _urdf(velocity: str = "3", effort: str = "40", reduction: str | None = None) -> str:
    tr = "" if reduction is None else f"""<transmission name="ta"><joint name="a"/>
      <actuator name="ma"><mechanicalReduction>{reduction}</mechanicalReduction></actuator></transmission>"""
    return f"""<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  {LINK.format(name="l1")}
  {LINK.format(name="l2")}
  <joint name="a" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="{effort}" velocity="{velocity}"/></joint>
  <joint name="b" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.2"/>
    <axis xyz="0 1 0"/><limit lower="-1.5" upper="1.5" effort="20" velocity="4"/></joint>
  {tr}
</robot>
"""




@pytest.mark.parametrize("reduction", ["inf", "nan", "0"])
def test_unphysical_gear_ratio_is_refused_naming_the_joint(tmp_path, reduction, capsys):
    """mechanicalReduction inf/nan/0: refused at load (init-robot wrote K = nan, γ = 0)."""
    p = tmp_path / "arm.urdf"
    p.write_text(_urdf(reduction=reduction))
    with pytest.raises(ModelError, match="joint 'a' has gear ratio"):
        load_robot(p)
    out = tmp_path / "cfg"
    assert run_guarded(app, ["init-robot", str(p), "--out", str(out)]) == 2
    one_line_error(capsys, "gear ratio")
    assert not out.exists()


def _mjcf_with(tmp_path, custom: str | None = None, actuators: bool = False):
    text = robot_file("indy7").read_text()
    if custom is not None:
        text = text.replace('data="2.61799387799 2.61799387799 2.61799387799 3.14159265359 3.14159265359 3.14159265359"',
                            f'data="{custom}"')
    if actuators:
        act = "".join(f'<position joint="joint{i}" kp="2000"/>' for i in range(6))
        text = text.replace("</mujoco>", f"<actuator>{act}</actuator></mujoco>")
    p = tmp_path / "indy7.xml"
    p.write_text(text)
    return p


@pytest.mark.parametrize("vel", ["0 2.6 2.6 3.1 3.1 3.1", "nan 2.6 2.6 3.1 3.1 3.1"])
def test_zero_or_nan_velocity_limit_is_refused(tmp_path, vel, capsys):
    """A zero velocity limit gave sigma2 = inf in the written plant.toml."""
    p = _mjcf_with(tmp_path, custom=vel)
    with pytest.raises(ModelError, match="joint0' has velocity limit"):
        load_robot(p)


def test_init_robot_validates_what_it_writes(tmp_path, monkeypatch, capsys):
    """Any derived value that is not finite or out of range is refused before a file is written
    (the same validation as when the file is read), naming file and key."""
    from bcfe_tools import arm_defaults as defaults

    real = defaults.config_doc

    def nan_gains(*a, **k):
        doc = real(*a, **k)
        doc["nric"]["gamma"][0] = float("nan")
        return doc

    monkeypatch.setattr(defaults, "config_doc", nan_gains)
    out = tmp_path / "cfg"
    assert run_guarded(app, ["init-robot", "indy7", "--out", str(out)]) == 2
    one_line_error(capsys, "bcfe.toml", "nric.gamma")
    assert not out.exists()


@pytest.mark.parametrize("where", ["file", "under-file", "unwritable", "plant-folder"])
def test_init_robot_out_checked_before_loading(tmp_path, where, capsys):
    """--out a file, under a file, unwritable; plant.toml a folder with --force: one line, nothing left."""
    f = tmp_path / "f"
    f.write_text("x")
    out = {"file": f, "under-file": f / "sub", "unwritable": tmp_path.parent / "/sys/bcfe-probe"}.get(where)
    if where == "plant-folder":
        out = tmp_path / "cfg"
        (out / "plant.toml").mkdir(parents=True)
    assert run_guarded(app, ["init-robot", "indy7", "--out", str(out), "--force"]) == 2
    one_line_error(capsys, "--out")
    if where == "plant-folder":
        assert sorted(p.name for p in out.iterdir()) == ["plant.toml"]  # no .plant.toml.tmp


def test_mjcf_actuators_do_not_act_in_the_plant(tmp_path):
    """An MJCF with its own (position) actuators: the plant disables them (same motion as
    without), and the robot carries a note saying so (was 121 against 33 mrad RMS)."""
    from bcfe_tools.plant import load_profile
    from bcfe_tools.plant.demo import run_demo

    prof = load_profile("indy7_default")
    with_act = load_robot(_mjcf_with(tmp_path, actuators=True))
    assert any("actuator" in n for n in with_act.notes)
    a = run_demo(with_act, prof, seconds=0.3, seed=0)
    b = run_demo(load_robot("indy7"), prof, seconds=0.3, seed=0)
    np.testing.assert_allclose(a.rms_error, b.rms_error, rtol=1e-9, atol=1e-12)
