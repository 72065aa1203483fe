"""`bcfe identify` as a library call: run_identification returns what it wrote, refuses bad
options before anything runs, and says what to tell the user as structured notices."""
from __future__ import annotations

import json

import pytest

from bcfe_tools.errors import LogError, ModelError, RunError
from bcfe_tools.identify.design import SweepDesign
from bcfe_tools.identify.stage import IdentifyResult, Notice, notices, run_identification

SHORT = SweepDesign(n_speeds=6, plateau_s=0.6, centres=1)


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    out = tmp_path_factory.mktemp("stage") / "identify"
    seen = []
    res = run_identification("indy7", joints=["joint3"], design=SHORT, seed=3, workers=1, out=out,
                             progress=lambda joint, label, done, total: seen.append((joint, done, total)))
    return res, seen


def test_the_result_is_what_was_written(result):
    """The returned document is identification.json of the returned folder, for the chosen joint."""
    res, _ = result
    assert isinstance(res, IdentifyResult) and res.source == "sim"
    assert json.loads((res.out / "identification.json").read_text()) == res.doc
    assert list(res.doc["joints"]) == ["joint3"] and res.doc["seed"] == 3
    assert {"simulation", "fitting", "total"} <= set(res.timings)
    assert list(res.identification.joints) == ["joint3"] and "joint3" in res.log.joints


def test_sweep_progress_reaches_the_caller(result):
    """The progress callback sees the joint's ticks, ending at the total."""
    _, seen = result
    assert seen and all(j == "joint3" for j, _, _ in seen)
    assert seen[-1][1] == seen[-1][2]


def test_sigma1_flag_matches_the_document(result):
    """sigma1_from_rule is True exactly when identification.json says sigma1 came from the rule."""
    res, _ = result
    assert res.sigma1_from_rule("joint3") == res.doc["joints"]["joint3"]["sigma1_source"].startswith("critical")


@pytest.mark.parametrize("kwargs, error, match", [
    ({"method": "magic"}, RunError, "--method must be one of auto, plateaus, trajectory"),
    ({"rate": 100.0}, RunError, "--rate is for a --log"),
    ({"pose": [0.0, 1.0]}, RunError, "--pose needs 6 values"),
    ({"joints": ["elbow"]}, ModelError, "elbow"),
    ({"workers": 0}, RunError, "--workers must be >= 1"),
    ({"load_coulomb": True}, RunError, "--load-coulomb is for --method trajectory"),
])
def test_bad_options_are_refused_before_anything_runs(tmp_path, kwargs, error, match):
    """A bad option raises its BcfeError naming it, and no output folder appears."""
    with pytest.raises(error, match=match):
        run_identification("indy7", out=tmp_path / "x", **kwargs)
    assert not (tmp_path / "x").exists()


def test_a_joint_missing_from_the_log_is_named(result, tmp_path):
    """joints= asking for a joint the log does not hold is a LogError naming it and the log's joints."""
    import pandas as pd

    res, _ = result
    df = pd.read_parquet(res.out / "log.parquet")
    df[[c for c in df.columns if not c.endswith("_joint0")]].to_parquet(tmp_path / "log.parquet")
    with pytest.raises(LogError, match="joint0, which the log does not hold"):
        run_identification("indy7", log=tmp_path / "log.parquet", joints=["joint0", "joint3"], out=tmp_path / "y")
    assert not (tmp_path / "y").exists()


def test_notices_are_structured_by_kind():
    """Sweep gains, log notes and warnings, joint warnings, offsets and unidentified parameters
    become notices of their kind and joint, in that order."""
    rep = {"identified": False, "value": 50.0, "reason": "at its bound", "fallback": "kept"}
    doc = {"sweep": {"joint1": {"gain": 2.0, "kd_base": 1.0, "kd": 2.0, "damping_accepted": False}},
           "log": {"notes": ["time in ms converted"], "warnings": ["units not verified"]},
           "joints": {"joint1": {"warnings": ["few plateaus"], "offset": {"value": 0.1, "stderr": 0.01},
                                 "lugre": None,
                                 "parameters": {"static": {"Fv2": rep},
                                                "lugre": {"sigma1": rep}}}}}  # σ1 of a null lugre: not said
    got = notices(doc)
    assert [(n.kind, n.joint) for n in got] == [
        ("info", "joint1"), ("warning", "joint1"), ("note", None), ("warning", None), ("warning", "joint1"),
        ("info", "joint1"), ("not_identified", "joint1")]
    assert all(isinstance(n, Notice) for n in got)
    assert got[-1].text == "static.Fv2 = 50: at its bound; fallback: kept"


def test_fv2_at_upper_bound_is_said_once():
    """Fv1 and Fv2 both flagged because Fv2 ran to its upper bound: no per-parameter lines,
    one note naming every such joint with its slope; other verdicts still printed."""
    up = {"identified": False, "value": 40.0, "reason": "Fv2 at its upper bound: the viscous part is linear",
          "fallback": "kept"}
    other = {"identified": False, "value": 1.0, "reason": "standard error too large", "fallback": "kept"}
    joint = lambda: {"static": {"Fc": 3.0, "Fv1": 400.0, "Fv2": 40.0}, "lugre": None,  # noqa: E731
                     "parameters": {"static": {"Fv1": up, "Fv2": up}}}
    doc = {"joints": {"a": joint(), "b": joint()}}
    doc["joints"]["b"]["parameters"]["lugre"] = {"Fs": other}
    got = notices(doc)
    assert [(n.kind, n.joint) for n in got] == [("not_identified", "b"), ("note", None)]
    assert "a, b" in got[-1].text and "a 10, b 10 N m s/rad" in got[-1].text and "only the slope" in got[-1].text
