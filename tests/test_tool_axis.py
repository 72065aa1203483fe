"""The rectangle scenarios' tool axis: derived from the arm (or --tool-axis), held pointing
down; a rectangle that cannot be placed says why."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app
from bcfe_tools.dynamics import RigidBody
from bcfe_tools.errors import RunError
from bcfe_tools.robot import load_robot
from bcfe_tools.scenarios import rectangle as rect
from bcfe_tools.scenarios.tool_axis import AXES, axis_vector, derived_axis, held_rotation

ROOT = Path(__file__).resolve().parents[1]
#: the Indy7's tcp site turned so its x axis is link6's z (the approach): Rot_y(-90°)
TURNED_SITE = '<site name="tcp" pos="0 0 0.06" xyaxes="0 0 1 0 1 0" size="0.01"/>'


def _x_tool_indy7(tmp_path) -> Path:
    text = (ROOT / "data" / "robots" / "indy7" / "indy7.xml").read_text()
    site = '<site name="tcp" pos="0 0 0.06" size="0.01"/>'
    assert text.count(site) == 1
    p = tmp_path / "indy7_x.xml"
    p.write_text(text.replace(site, TURNED_SITE))
    return p


@pytest.mark.parametrize("name, tcp", [("indy7", None), ("ur5", None), ("panda", None)])
def test_derived_axis_of_the_bundled_and_public_arms_keeps_the_papers_rotation(name, tcp):
    """Indy7 (tcp), UR5 (tool0), Panda (panda_hand_tcp): the approach axis is +z and the held
    rotation is diag(-1, 1, -1) exactly, so their placements do not move."""
    body = RigidBody(load_robot(name, tcp=tcp))
    assert derived_axis(body).axis == "z"
    assert np.array_equal(held_rotation("z"), np.array(rect.TCP_ROTATION))
    assert np.array_equal(held_rotation("z"), np.diag([-1.0, 1.0, -1.0]))


@pytest.mark.parametrize("name, tcp, axis", [("ur5", "ee_link", "x"), ("ur5", "wrist_3_link", "y")])
def test_derived_axis_follows_the_offset_or_the_last_joint(name, tcp, axis):
    """The UR5's ee_link points its x along the flange; wrist_3_link sits on wrist_3_joint,
    whose axis is the link's y."""
    assert derived_axis(RigidBody(load_robot(name, tcp=tcp))).axis == axis


@pytest.mark.parametrize("axis", AXES)
def test_held_rotation_points_the_axis_down(axis):
    R = held_rotation(axis)
    assert np.allclose(R @ axis_vector(axis), [0.0, 0.0, -1.0], atol=0.0)
    assert np.allclose(R.T @ R, np.eye(3), atol=0.0) and np.linalg.det(R) == pytest.approx(1.0)


def test_x_tool_arm_is_placed_like_the_arm_and_runs_exp1(tmp_path, monkeypatch):
    """The Indy7 with its TCP frame turned to point x along the tool: auto finds x, the held
    rotation is the Indy7's physical pose (same q0, same Exp2 plate), a 2-s Exp1 gives the
    Indy7's numbers; --tool-axis x places it the same."""
    from bcfe_tools.config import default_config, save_config

    model = _x_tool_indy7(tmp_path)
    robot = load_robot(model)
    pl, ref = rect.placement(robot, 0.03), rect.placement(load_robot("indy7"), 0.03)
    assert pl.tool.axis == "x" and pl.tool.source.startswith("auto")
    assert np.allclose(pl.start.q0, ref.start.q0, atol=1e-9)
    from bcfe_tools.scenarios.registry import get_scenario

    plates = [get_scenario("exp2").build(r, duration=None).plate for r in (robot, load_robot("indy7"))]
    assert np.allclose(plates[0].pos, plates[1].pos, atol=1e-9)  # Exp2's plate under the same tool
    monkeypatch.setenv("BCFE_RUNS", str(tmp_path / "runs"))
    save_config(default_config().replace(robot=str(model)), tmp_path / "x.toml")
    metrics = {}
    for tag, cfg in (("x", tmp_path / "x.toml"), ("indy7", None)):
        out = tmp_path / f"run-{tag}"
        args = ["run", *(["--config", str(cfg)] if cfg else []), "--profile", "indy7_default", "--scenario", "exp1",
                "--alpha", "5", "--mode", "bounded", "--duration", "2", "--seeds", "1", "--no-traces",
                "--out", str(out)]
        assert run_guarded(app, args) == 0
        metrics[tag] = {e["run"]: e["rms_position_error_m"] for e in json.loads((out / "metrics.json").read_text())["runs"]}
    assert metrics["x"]["bounded-a5"] == pytest.approx(metrics["indy7"]["bounded-a5"], rel=1e-9)
    assert rect.placement(robot, 0.03, "x").start.q0 == pytest.approx(pl.start.q0)


def test_unplaceable_rectangle_is_one_line_with_axis_tries_and_nearest_miss(tmp_path, monkeypatch, capsys):
    """No candidate passes: one error line naming the tool axis and how it was chosen, the
    number of placements tried, the one that got furthest along the path, and --tool-axis;
    nothing is written."""
    robot = load_robot("indy7")
    body = RigidBody(robot)
    good = next(rect._candidates(body, 0.03))

    def far_away(body, speed):  # the paper's rectangle moved out of reach, partly and wholly
        path, seed, scale = good
        for shift in (3.0, 0.95):
            corner = path.corners[0] + np.array([shift, 0.0, 0.0])
            yield rect.rectangle(corner, width=0.24, height=0.18, width_axis=np.array(rect.WIDTH_AXIS),
                                 speed=speed), seed, scale

    monkeypatch.setattr(rect, "_candidates", far_away)
    rect._start_pose.cache_clear()
    try:
        with pytest.raises(RunError) as exc:
            rect.placement(robot, 0.03)
        msg = str(exc.value)
        assert "tool's z axis" in msg and "auto" in msg and "none of 2 placements" in msg
        assert "nearest miss: placement 1" in msg and "--tool-axis (x, y, -x, -y, -z)" in msg and "\n" not in msg
        monkeypatch.setenv("BCFE_RUNS", str(tmp_path / "runs"))
        out = tmp_path / "out"
        rect._start_pose.cache_clear()
        code = run_guarded(app, ["run", "--scenario", "exp1", "--mode", "nric", "--duration", "0.1",
                                 "--tool-axis", "-y", "--out", str(out)])
        err = capsys.readouterr().err.strip()
        assert code == 2 and "tool's -y axis (TCP 'tcp', --tool-axis)" in err and "Traceback" not in err
        assert "\n" not in err and not out.exists()
    finally:
        rect._start_pose.cache_clear()


def test_bad_tool_axis_is_refused_before_anything_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("BCFE_RUNS", str(tmp_path / "runs"))
    out = tmp_path / "out"
    code = run_guarded(app, ["run", "--scenario", "exp2", "--tool-axis", "w", "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "--tool-axis must be auto or one of x, y, z, -x, -y, -z" in err and not out.exists()


def test_public_arm_with_an_x_tool_frame_is_placed():
    """The UR5's ee_link (x along the flange): placed with its x axis pointing down."""
    pl = rect.placement(load_robot("ur5", tcp="ee_link"), 0.03)
    body = RigidBody(load_robot("ur5", tcp="ee_link"))
    _, R = body.tcp_pose(pl.start.q0)
    assert pl.tool.axis == "x" and np.allclose(R[:, 0], [0.0, 0.0, -1.0], atol=1e-6)
