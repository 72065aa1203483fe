"""`bcfe identify --log` on ROS bags (rosbag2 folders, .mcap, ROS 1 .bag) that the tests
write with the same `rosbags` library: the same fit as the CSV, or one line naming the bag."""
from __future__ import annotations

import json
import tempfile
from pathlib import Path

import pytest

import synthlogs as S
from bcfe_cli._common import run_guarded
from bcfe_cli.main import app


def _identify(path, tmp_path, capsys, *extra, robot=S.WHEEL):
    capsys.readouterr()
    out = Path(tempfile.mkdtemp(dir=tmp_path)) / "out"
    code = run_guarded(app, ["identify", "--log", str(path), "--robot", str(robot), "--out", str(out), "--json",
                             *extra])
    cap = capsys.readouterr()
    return code, (json.loads(cap.out) if code == 0 else None), " ".join(cap.err.split()), out


@pytest.fixture(scope="module")
def frame():
    return S.sweep(speeds=S.np.geomspace(0.02, 2.0, 6), hold_s=1.0)


@pytest.mark.parametrize("kind,target", [("mcap", "folder"), ("mcap", "file"), ("sqlite3", "folder"),
                                         ("ros1", "file")])
def test_bag_gives_the_csv_fit(frame, tmp_path, capsys, kind, target):
    """A rosbag2 folder (MCAP or sqlite3), a bare .mcap file and a ROS 1 .bag of JointState
    messages give the fit of the same data as CSV, with a note naming the topic; a gripper
    finger the model does not have is dropped with a note."""
    csv = tmp_path / "log.csv"
    frame.to_csv(csv, index=False)
    ref = _identify(csv, tmp_path, capsys)[1]["joints"]["spin"]["static"]
    path = tmp_path / ("log.bag" if kind == "ros1" else "bag")
    S.write_bag(frame, path, kind=kind, extra_joints=("finger_joint",))
    if target == "file" and kind == "mcap":
        path = next(path.glob("*.mcap"))
    code, doc, err, _ = _identify(path, tmp_path, capsys)
    assert code == 0, err
    got = doc["joints"]["spin"]["static"]
    for k in ref:
        assert abs(got[k] - ref[k]) <= 1e-6 * abs(ref[k]) + 1e-9, k
    assert any("/joint_states" in n for n in doc["log"]["notes"]) and "finger_joint dropped" in err


def test_prefixed_joint_names_are_mapped_with_a_note(frame, tmp_path, capsys):
    """'arm_spin' in the bag is the model's 'spin' (a unique ending), with a note."""
    path = S.write_bag(frame, tmp_path / "bag", prefix="arm_")
    code, doc, err, _ = _identify(path, tmp_path, capsys)
    assert code == 0 and "arm_spin → spin" in err and "spin" in doc["joints"]


def test_topic_option_and_missing_topic(frame, tmp_path, capsys):
    """--topic picks another topic; a missing one is refused naming the JointState topics."""
    path = S.write_bag(frame, tmp_path / "bag", topic="/robot/joint_states")
    code, _, err, out = _identify(path, tmp_path, capsys)
    assert code == 2 and err.count("error:") == 1 and "/robot/joint_states" in err and "--topic" in err
    assert not out.exists()
    code, doc, _, _ = _identify(path, tmp_path, capsys, "--topic", "/robot/joint_states")
    assert code == 0 and "spin" in doc["joints"]


def test_bag_faults_are_one_line(frame, tmp_path, capsys):
    """Not a bag, no model joint in the bag, --topic for a CSV: one line each, exit 2."""
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all")
    code, _, err, _ = _identify(junk, tmp_path, capsys)
    assert code == 2 and "cannot read the ROS bag" in err and err.count("error:") == 1
    path = S.write_bag(frame, tmp_path / "other", prefix="x")  # 'xspin' ends with 'spin' but not at a word break
    code, _, err, _ = _identify(path, tmp_path, capsys)
    assert code == 2 and "none of the bag's joints" in err
    csv = tmp_path / "log.csv"
    frame.to_csv(csv, index=False)
    code, _, err, _ = _identify(csv, tmp_path, capsys, "--topic", "/joint_states")
    assert code == 2 and "--topic is for ROS bags" in err
