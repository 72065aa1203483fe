"""`bcfe identify --log` on the experiments real arms are identified with: one joint at a
time, long excitations, one-direction runs from rest, one-direction continuous motion. Each
gives the truth within its stated uncertainty, a flag, or one clear refusal."""
from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np
import pytest

import synthlogs as S
from bcfe_cli._common import run_guarded
from bcfe_cli.main import app


def _identify(frame, tmp_path, capsys, *extra, robot=S.WHEEL, name="log.csv"):
    path = tmp_path / name
    frame.to_csv(path, index=False) if name.endswith(".csv") else frame.to_parquet(path, index=False)
    capsys.readouterr()
    out = Path(tempfile.mkdtemp(dir=tmp_path)) / "out"
    code = run_guarded(app, ["identify", "--log", str(path), "--robot", str(robot), "--out", str(out), "--json",
                             *extra])
    cap = capsys.readouterr()
    return code, (json.loads(cap.out) if code == 0 else None), " ".join(cap.err.split()), out


def _static_close(j, rel=0.03, truth=S.TRUTH):
    for k, want in truth.items():
        assert abs(j["static"][k] - want) <= rel * want, (k, j["static"][k])


@pytest.fixture(scope="module")
def one_joint():
    return S.one_joint_moves()


def test_one_joint_moving_the_other_still_is_accepted(one_joint, tmp_path, capsys):
    """The elbow is swept, the shoulder held at 1 rad: accepted without deleting columns;
    the still joint is named as not identified, the moving one is right."""
    code, doc, err, _ = _identify(one_joint, tmp_path, capsys, robot=S.TWO_LINK)
    assert code == 0, err
    assert list(doc["joints"]) == ["elbow"] and doc["still_joints"] == ["shoulder"]
    assert "shoulder: does not move in the log" in err
    _static_close(doc["joints"]["elbow"])


@pytest.mark.parametrize("method", ["plateaus", "trajectory"])
def test_logged_state_of_unidentified_joints_goes_into_the_model(one_joint, tmp_path, capsys, method):
    """--joints elbow with the shoulder logged at 1 rad: the shoulder's logged position (not
    --pose, default 0) sets the elbow's gravity torque, so no offset is invented and Fc is right."""
    code, doc, err, _ = _identify(one_joint, tmp_path, capsys, "--joints", "elbow", "--method", method,
                                  robot=S.TWO_LINK)
    assert code == 0, err
    j = doc["joints"]["elbow"]
    _static_close(j, rel=0.05)
    assert j["offset"] is None or abs(j["offset"]["value"]) < 0.05


def test_a_joint_that_never_moves_is_refused_by_name(one_joint, tmp_path, capsys):
    """--joints naming the still joint, and a log where nothing moves: one line, exit 2."""
    code, _, err, out = _identify(one_joint, tmp_path, capsys, "--joints", "shoulder", robot=S.TWO_LINK)
    assert code == 2 and err.count("error:") == 1 and "'shoulder' does not move" in err and not out.exists()
    rest = S.wheel_frame(np.arange(3000) * 1e-3, np.zeros(3000), np.random.default_rng(0))
    for method in ("auto", "plateaus", "trajectory"):
        code, _, err, _ = _identify(rest, tmp_path, capsys, "--method", method)
        assert code == 2 and err.count("error:") == 1 and "no joint moves" in err and "Traceback" not in err


def test_excitation_peaks_are_not_plateaus_in_auto_mode(tmp_path, capsys):
    """A 50-s 12-harmonic excitation with 0.01 rad/s velocity noise: dozens of its velocity
    peaks pass the flatness test, but they cover a small part of the motion, so auto mode
    chooses the trajectory method and says why (console and identification.json); the
    plateau method, when forced, flags the low coverage."""
    from bcfe_tools.identify.segments import scan_plateaus

    f = S.excitation()
    scan = scan_plateaus(f["t"].to_numpy(), f["q_spin"].to_numpy(), f["dq_spin"].to_numpy())
    assert len(scan.plateaus) >= 10 and scan.coverage < 0.3  # the trap: many peaks accepted one by one
    code, doc, err, _ = _identify(f, tmp_path, capsys)
    assert code == 0 and doc["method"] == "trajectory", err
    assert "not a plateau experiment" in doc["method_reason"] and "method trajectory: auto" in err
    j = doc["joints"]["spin"]
    for k, want in S.TRUTH.items():
        assert abs(j["static"][k] - want) <= 3 * j["static_stderr"][k] + 0.02 * want, k
    code, doc, err, _ = _identify(f, tmp_path, capsys, "--method", "plateaus")
    if code == 0:
        assert "plateaus hold only" in err and doc["method_reason"] == "--method plateaus"


def test_one_direction_runs_from_rest_are_plateaus_in_auto_mode(tmp_path, capsys):
    """Seven 3-s runs from rest in one direction at 0.3–0.8 rad/s (a speed span below 3):
    a plateau experiment, so auto mode uses the plateau method and says why."""
    f = S.short_runs(speeds=np.geomspace(0.3, 0.8, 7))
    code, doc, err, _ = _identify(f, tmp_path, capsys)
    assert code == 0 and doc["method"] == "plateaus", err
    assert "a plateau experiment" in doc["method_reason"] and "method plateaus: auto" in err
    assert doc["joints"]["spin"]["n_plateaus"] >= 6


@pytest.mark.parametrize("method", ["trajectory", "plateaus"])
def test_one_direction_fits_the_identifiable_combination(tmp_path, capsys, method):
    """One direction only, with a −0.5 N m torque offset: offset and Coulomb level are one
    column, so no offset is reported as fitted; Fc is flagged and holds Fc + b, the friction
    the data show in that direction."""
    f = S.one_way_motion() if method == "trajectory" else S.sweep(both=False, offset=-0.5)
    code, doc, err, _ = _identify(f, tmp_path, capsys, "--method", method)
    assert code == 0, err
    j = doc["joints"]["spin"]
    assert j["offset"] is None
    rep = j["parameters"]["static"]["Fc"]
    assert not rep["identified"] and "one direction only" in rep["reason"] and "static.Fc" in j["not_identified"]
    assert abs(j["static"]["Fc"] - (S.TRUTH["Fc"] - 0.5)) < 0.05
    assert "only Fc + b is determined" in err


def test_log_edges_gaps_and_resets_carry_no_filter_artefacts(tmp_path, capsys):
    """An excitation that stops mid-motion, with a 0.5-s gap and an encoder reset (q jumps by
    1 rad): trajectory mode filters each piece on its own and gives no weight to samples
    within the filters' start-up of any piece's ends, so residuals.parquet (fit-bound's input)
    holds no sample inside the gap or at an edge, and its largest residual is noise-sized."""
    import pandas as pd

    from bcfe_tools.identify.trajectory import EDGE_S

    f = S.excitation(duration=20.0, f0=0.1, harmonics=5, dq_noise=2e-4)
    f = f[~((f["t"] > 9.0) & (f["t"] < 9.5)) & (f["t"] < 19.37)].reset_index(drop=True)
    f.loc[f["t"] >= 14.0, "q_spin"] -= 1.0
    code, doc, err, out = _identify(f, tmp_path, capsys, "--method", "trajectory")
    assert code == 0, err
    assert doc["trajectory"]["samples"]["pieces"] == 3 and doc["trajectory"]["samples"]["edge_samples"] > 0
    r = pd.read_parquet(out / "residuals.parquet")
    res = (r["friction"] - r["model_static"]).to_numpy()
    t = r["t"].to_numpy()
    for lo, hi in [(0.0, EDGE_S), (9.0 - EDGE_S, 9.5 + EDGE_S), (14.0 - EDGE_S, 14.0 + EDGE_S),
                   (19.37 - EDGE_S, 20.0)]:
        assert not np.any((t > lo + 0.011) & (t < hi - 0.011)), (lo, hi)
    assert np.max(np.abs(res)) <= 5 * np.sqrt(np.mean(res ** 2))


def _slow_limit_model(tmp_path) -> Path:
    """The two-link arm whose model gives a velocity limit of 0.8 rad/s (lower than the 1.5 rad/s
    the logged arm runs at, as URDFs often are)."""
    text = S.TWO_LINK.read_text().replace(
        "<worldbody>", '<custom><numeric name="bcfe_velocity_limit" data="0.8 0.8"/></custom>\n  <worldbody>')
    p = tmp_path / "two_link_slow_limit.xml"
    p.write_text(text)
    return p


def test_velocity_limit_is_a_hint_the_torques_overrule(one_joint, tmp_path, capsys):
    """A rad/s log faster than 1.5x the model's velocity limit: the torques fit the rigid-body
    model far better in rad than in degrees, so the log is accepted with a warning naming
    both; --units rad accepts it without the hint; --units deg reads the same log written in
    degrees to the same fit."""
    model = _slow_limit_model(tmp_path)
    code, doc, err, _ = _identify(one_joint, tmp_path, capsys, robot=model)
    assert code == 0, err
    assert "a hint of deg/s" in err and "better in rad than in degrees" in err
    ref = doc["joints"]["elbow"]["static"]
    _static_close(doc["joints"]["elbow"])
    code, doc, err, _ = _identify(one_joint, tmp_path, capsys, "--units", "rad", robot=model)
    assert code == 0 and "a hint of deg/s" not in err and any("--units rad" in n for n in doc["log"]["notes"])
    deg = one_joint.copy()
    for c in deg.columns:
        if c.startswith(("q_", "dq_")):
            deg[c] = np.degrees(deg[c])
    code, _, err, _ = _identify(deg, tmp_path, capsys, robot=model)
    assert code == 2 and "degrees" in err and "--units deg" in err
    code, doc, err, _ = _identify(deg, tmp_path, capsys, "--units", "deg", robot=model)
    assert code == 0, err
    for k, v in ref.items():
        assert abs(doc["joints"]["elbow"]["static"][k] - v) <= 1e-6 * abs(v), k


def test_fit_bound_says_when_the_gains_are_generic(tmp_path, capsys):
    """A robot without a bundled config, identified from a log: fit-bound writes the generic
    gains of `bcfe init-robot` and says so (console and provenance), with the log's rate."""
    f = S.one_joint_moves(held=0.0)
    f = f[[c for c in f.columns if not c.endswith("_shoulder")]]
    code, _, err, out = _identify(f, tmp_path, capsys, robot=S.TWO_LINK)
    assert code == 0, err
    capsys.readouterr()
    code = run_guarded(app, ["fit-bound", str(out), "--out", str(tmp_path / "fb"), "--no-plots"])
    cap = capsys.readouterr()
    text = " ".join((cap.out + cap.err).split())
    assert code == 0, text
    assert "generic ones of `bcfe init-robot`" in text and "identified from a log" in text and "1000 Hz" in text
    assert "--gains" in text
    import tomllib

    cfg = tomllib.loads((tmp_path / "fb" / "bcfe.toml").read_text())
    assert "generic" in json.dumps(cfg)
