"""`bcfe identify` on the simulated robot: outputs as docs/architecture.md says, seeded runs repeat."""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app

SHORT = ["--joints", "joint3", "--speeds", "6", "--plateau-s", "0.6", "--centres", "1", "--workers", "1"]


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "identify"
    code = run_guarded(app, ["identify", *SHORT, "--seed", "3", "--out", str(out)])
    assert code == 0
    return out


def test_outputs_are_written(short_run):
    """The run folder holds the raw log, identification.json, residuals and the figure."""
    for name in ("log.parquet", "identification.json", "residuals.parquet", "friction.png"):
        assert (short_run / name).is_file(), name
    assert not list(short_run.parent.glob(".identify.tmp-*"))


def test_identification_json_shape(short_run):
    """identification.json has the documented keys per joint and model, in SI units."""
    doc = json.loads((short_run / "identification.json").read_text())
    assert doc["source"] == "sim" and doc["seed"] == 3 and doc["robot"] == "indy7"
    j = doc["joints"]["joint3"]
    assert set(j["static"]) == {"Fc", "Fv1", "Fv2"}
    assert set(j["lugre"]) == {"Fc", "Fs", "vs", "sigma0", "sigma1", "sigma2"}
    assert set(j["static_stderr"]) == set(j["static"]) and set(j["lugre_stderr"]) == set(j["lugre"])
    assert j["static_rms"] > 0 and j["lugre_rms"] > 0
    assert list(doc["joints"]) == ["joint3"]
    sweep = doc["sweep"]["joint3"]
    assert sweep["damping_accepted"] and sweep["gain"] >= 1.0
    assert sweep["kd"] == pytest.approx(sweep["gain"] * sweep["kd_base"])


def test_residuals_match_the_models(short_run):
    """residuals.parquet has the documented columns and model_* are the fitted curves at dq."""
    df = pd.read_parquet(short_run / "residuals.parquet")
    from bcfe_tools.identify.fit_steady import other_models

    models = ["model_static", "model_lugre", *(f"model_{m}" for m in other_models())]  # every registered model
    assert list(df.columns) == ["joint", "t", "dq", "friction", *models, "plateau", "settling"]
    doc = json.loads((short_run / "identification.json").read_text())
    s = doc["joints"]["joint3"]["static"]
    want = np.sign(df.dq) * (s["Fc"] + s["Fv1"] * (1 - np.exp(-np.abs(df.dq) / s["Fv2"])))
    assert np.allclose(df.model_static, want)
    assert df.settling.any() and (~df.settling).any()
    assert df.plateau.nunique() == doc["joints"]["joint3"]["n_plateaus"]


def test_log_follows_the_format(short_run):
    """The raw log has t and q_/dq_/tau_/temp_ columns for every model joint."""
    df = pd.read_parquet(short_run / "log.parquet")
    assert df.columns[0] == "t"
    for j in ("joint0", "joint3", "joint5"):
        for p in ("q", "dq", "tau", "temp"):
            assert f"{p}_{j}" in df.columns


def test_json_flag_prints_the_result_and_runs_repeat(short_run, tmp_path, capsys):
    """--json prints identification.json to stdout; the same seed gives the same parameters."""
    out = tmp_path / "again"
    capsys.readouterr()
    code = run_guarded(app, ["identify", *SHORT, "--seed", "3", "--out", str(out), "--json"])
    assert code == 0
    printed = json.loads(capsys.readouterr().out)
    first = json.loads((short_run / "identification.json").read_text())
    assert printed["joints"]["joint3"]["lugre"] == first["joints"]["joint3"]["lugre"]
    assert printed["joints"]["joint3"]["static"] == first["joints"]["joint3"]["static"]


def test_unknown_joint_option(tmp_path, capsys):
    """--joints with a name the model lacks exits 2 naming the known joints."""
    code = run_guarded(app, ["identify", "--joints", "elbow", "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert code == 2 and "elbow" in err and "joint0" in err and not (tmp_path / "x").exists()


def test_log_subset_with_pose_matches_the_full_log(short_run, tmp_path, capsys):
    """A log holding only the swept joint (others held at --pose) gives the fit of the full log."""
    df = pd.read_parquet(short_run / "log.parquet")
    sub = tmp_path / "joint3.csv"
    df[["t", "q_joint3", "dq_joint3", "tau_joint3"]].to_csv(sub, index=False, float_format="%.12g")
    capsys.readouterr()
    code = run_guarded(app, ["identify", "--log", str(sub), "--robot", "indy7", "--pose", "0,0,0,0,0,0",
                             "--out", str(tmp_path / "o"), "--json", "--workers", "1"])
    assert code == 0
    got = json.loads(capsys.readouterr().out)["joints"]["joint3"]
    want = json.loads((short_run / "identification.json").read_text())["joints"]["joint3"]
    for k in ("Fc", "Fs", "vs", "sigma2"):
        assert abs(got["lugre"][k] - want["lugre"][k]) <= 1e-3 * abs(want["lugre"][k]), k
    assert got["n_plateaus"] == want["n_plateaus"]


def test_log_without_presliding_still_gives_the_static_model(tmp_path, capsys):
    """A log with plateaus but no still period yields the static model, LuGre's steady state and a warning."""
    from pathlib import Path

    from bcfe_tools.friction import lugre_steady_state

    rng = np.random.default_rng(0)
    dt, v = 1e-3, []
    for speed in np.geomspace(0.01, 1.0, 8):  # direct reversals: the joint is never still
        v += [speed] * 800 + [-speed] * 800
    v = np.array(v)
    q = np.cumsum(v) * dt
    tau = 2.0 * 9.81 * 0.3 * np.sin(q) + lugre_steady_state(v, 1.5, 2.0, 0.03, 1.2) + rng.normal(0, 0.01, v.size)
    log = tmp_path / "plateaus_only.csv"
    pd.DataFrame({"t": (np.arange(v.size) + 1) * dt, "q_hinge": q, "dq_hinge": v, "tau_hinge": tau}).to_csv(log, index=False)
    capsys.readouterr()
    code = run_guarded(app, ["identify", "--log", str(log), "--robot", str(Path(__file__).parent / "data" / "pendulum.xml"),
                             "--out", str(tmp_path / "o"), "--json"])
    cap = capsys.readouterr()
    assert code == 0
    j = json.loads(cap.out)["joints"]["hinge"]
    assert j["lugre"] is None and set(j["lugre_steady"]) == {"Fc", "Fs", "vs", "sigma2"}
    assert abs(j["lugre_steady"]["Fc"] - 1.5) < 0.05 and j["warnings"] and "presliding" in cap.err
