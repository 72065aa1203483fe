"""`bcfe run --seeds N` and the robustness options: medians with intervals over plant seeds,
n_seeds per run, checks across the intervals; --payload, --friction-scale, --model-error
change the run and are recorded as metrics columns; bad values are refused."""
from __future__ import annotations

import json

import pytest

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app

BASE = ["run", "--scenario", "exp1", "--mode", "bounded", "--alpha", "15", "--alpha", "5",
        "--duration", "0.6", "--no-traces"]


@pytest.fixture
def runs_root(tmp_path, monkeypatch):
    monkeypatch.setenv("BCFE_RUNS", str(tmp_path / "runs"))
    return tmp_path / "runs"


def _run(tmp_path, name, extra):
    out = tmp_path / name
    assert run_guarded(app, BASE + extra + ["--out", str(out)]) == 0
    return json.loads((out / "metrics.json").read_text())


def test_seeds_give_medians_intervals_and_n_seeds(tmp_path, runs_root):
    doc = _run(tmp_path, "s3", ["--seeds", "3", "--seed", "7"])
    assert doc["n_seeds"] == 3 and doc["seeds"] == [7, 8, 9] and doc["control_rate_hz"] == 4000.0
    for e in doc["runs"]:
        lo, hi = e["rms_position_error_m_ci"]
        assert e["n_seeds"] == 3 and lo <= e["rms_position_error_m"] <= hi
        assert hi > lo                      # the seeds really differ (noise is in the loop)
        assert e["ci_coverage"] == pytest.approx(0.75)   # [min, max] of 3: 1 - 2/8
    assert all("interval" in c["measured"] for c in doc["expectations"])
    assert doc["warnings"] == []            # 4 kHz: no sampled-loop warning
    one = _run(tmp_path, "s1", ["--seeds", "1", "--seed", "8"])
    mid = [e for e in one["runs"]][0]["rms_position_error_m"]
    lo, hi = doc["runs"][0]["rms_position_error_m_ci"]
    assert lo <= mid <= hi                  # seed 8 alone lies inside the 7-9 interval


def test_robustness_options_are_columns_and_change_the_run(tmp_path, runs_root):
    base = _run(tmp_path, "base", ["--seeds", "1"])
    e0 = base["runs"][0]
    assert (e0["payload_kg"], e0["friction_scale"], e0["model_error"]) == (0.0, 1.0, 0.0)
    for opt, val, key in (("--payload", "5", "payload_kg"), ("--friction-scale", "1.5", "friction_scale"),
                          ("--model-error", "0.2", "model_error")):
        doc = _run(tmp_path, key, ["--seeds", "1", opt, val])
        e = doc["runs"][0]
        assert e[key] == float(val) and doc[key] == float(val)
        assert e["rms_position_error_m"] != e0["rms_position_error_m"], opt
        assert e["fault_ticks"] == 0


@pytest.mark.parametrize("opt,val", [("--seeds", "0"), ("--seeds", "1000"), ("--payload", "-1"),
                                     ("--payload", "nan"), ("--friction-scale", "0"), ("--model-error", "5")])
def test_bad_values_are_refused(tmp_path, runs_root, capsys, opt, val):
    out = tmp_path / "bad"
    assert run_guarded(app, BASE + [opt, val, "--out", str(out)]) == 2
    err = capsys.readouterr()
    assert opt in err.err + err.out and "Traceback" not in err.err + err.out
    assert not out.exists()
