"""`bcfe identify --log` on logs with the properties of real robots' logs: each is
right within its stated uncertainty, flagged, or refused with one line and exit code 2."""
from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np
import pytest

import synthlogs as S
from bcfe_cli._common import run_guarded
from bcfe_cli.main import app


def _identify(frame, tmp_path, capsys, *extra, name="log.csv", robot=S.WHEEL):
    path = tmp_path / name
    frame.to_csv(path, index=False) if name.endswith(".csv") else frame.to_parquet(path, index=False)
    capsys.readouterr()
    out = Path(tempfile.mkdtemp(dir=tmp_path)) / "out"  # a fresh folder per run
    code = run_guarded(app, ["identify", "--log", str(path), "--robot", str(robot), "--out", str(out), "--overwrite",
                             "--json", *extra])
    cap = capsys.readouterr()
    err = " ".join(cap.err.split())  # rich wraps long lines
    doc = json.loads(cap.out) if code == 0 else None
    return code, doc, err, out


def _static_close(j, rel=0.03):
    for k, want in S.TRUTH.items():
        assert abs(j["static"][k] - want) <= rel * want, (k, j["static"][k])


def test_wrapped_positions_are_unwrapped(tmp_path, capsys):
    """A continuous joint logged in [0, 2π) is unwrapped (with a note), not read as −10 rad/s plateaus."""
    code, doc, err, _ = _identify(S.wrapped(), tmp_path, capsys)
    assert code == 0
    j = doc["joints"]["spin"]
    _static_close(j)
    assert any("unwrapped" in n for n in doc["log"]["notes"]) and "unwrapped" in err
    assert all(abs(p["velocity"]) <= 3.05 for p in j["plateaus"])


def test_multiturn_positions_are_accepted(tmp_path, capsys):
    """Many turns on a joint without limits are not mistaken for degrees."""
    code, doc, err, _ = _identify(S.multiturn(), tmp_path, capsys)
    assert code == 0
    _static_close(doc["joints"]["spin"])
    assert "could not be verified" in err  # no position or velocity limit: the unit is not checkable


def test_one_direction_gives_the_symmetric_model_with_a_warning(tmp_path, capsys):
    """Plateaus in one direction only: the symmetric model, a warning, no offset."""
    code, doc, err, _ = _identify(S.sweep(both=False), tmp_path, capsys)
    assert code == 0
    j = doc["joints"]["spin"]
    _static_close(j)
    assert j["offset"] is None and "positive direction only" in err and j["warnings"]


@pytest.mark.parametrize("mirrored", [False, True])
def test_short_noisy_runs_are_used_and_no_hump_is_invented(tmp_path, capsys, mirrored):
    """Ten 3-s runs from rest with overshoot, noise up to 50 % and 1-s gaps: every run gives a
    plateau (0.26 rad/s at 4 % noise included), the static model is right, and LuGre reports
    no Stribeck hump the data do not show (Fs flagged, Fs = Fc of a linear LuGre steady state,
    which overestimates the concave data at 0.03 rad/s by < 20 %)."""
    code, doc, err, _ = _identify(S.short_runs(mirrored=mirrored), tmp_path, capsys)
    assert code == 0
    j = doc["joints"]["spin"]
    speeds = np.geomspace(0.03, 1.5, 10)
    got = np.abs([p["velocity"] for p in j["plateaus"]])
    for s in speeds:
        assert np.any(np.abs(got - s) < 0.05 * s), s
    _static_close(j, rel=0.05)
    slowest = max(abs(p["friction"]) for p in j["plateaus"] if abs(p["velocity"]) < 0.035)
    assert j["lugre_steady"]["Fs"] <= 1.2 * slowest  # no hump (the log gave Fs = 4.4 x)
    assert not j["parameters"]["lugre"]["Fs"]["identified"] and "not identified" in err
    rejected = [s for s in j["segments"] if not s["accepted"]]
    assert rejected and all(s["reason"] for s in rejected)
    # no plateau spans a time gap
    t_gaps = [4.0 * k - 0.5 for k in range(1, 10 * (2 if mirrored else 1))]
    for s in j["segments"]:
        assert not any(s["t0"] < g < s["t1"] for g in t_gaps)


def test_fourier_peaks_are_not_plateaus(tmp_path, capsys):
    """A Fourier excitation has no plateaus: its velocity peaks are rejected (curvature), and
    the plateau method refuses with one line naming the trajectory method."""
    code, _, err, out = _identify(S.fourier(), tmp_path, capsys, "--method", "plateaus")
    assert code == 2 and "error:" in err and err.count("error:") == 1 and "trajectory" in err and not out.exists()
    from bcfe_tools.identify.segments import scan_plateaus

    f = S.fourier()
    scan = scan_plateaus(f["t"].to_numpy(), f["q_spin"].to_numpy(), f["dq_spin"].to_numpy())
    assert not scan.plateaus and any("curvature" in c.reason for c in scan.candidates)


def test_slow_continuous_motion_is_flagged_or_refused(tmp_path, capsys):
    """Slow sinusoidal motion: the plateau method either refuses or flags what it cannot know."""
    code, doc, err, _ = _identify(S.slow_continuous(), tmp_path, capsys, "--method", "plateaus")
    if code == 2:
        assert "error:" in err and err.count("error:") == 1
        return
    j = doc["joints"]["spin"]
    assert "static.Fv2" in j["not_identified"] and "not identified" in err


def test_irregular_sampling_is_handled_per_sample(tmp_path, capsys):
    """Samples 1–8 ms apart: q̈ from per-sample intervals is right, the fit is right, and the
    log's sampling is reported as irregular."""
    from bcfe_tools.identify.samples import filtered_ddq

    rng = np.random.default_rng(1)
    t = np.cumsum(rng.uniform(1e-3, 8e-3, 3000))
    err_ddq = np.abs(filtered_ddq(t, np.sin(3 * t)) - 3 * np.cos(3 * t))
    assert np.max(err_ddq[20:-20]) < 0.02
    code, doc, _, _ = _identify(S.irregular(), tmp_path, capsys)
    assert code == 0 and doc["log"]["irregular"]
    _static_close(doc["joints"]["spin"])


def test_solver_noise_stays_inside_physical_bounds(tmp_path, capsys):
    """Data pulling Fc below zero give Fc = 0 exactly, and fit-bound accepts the output."""
    from bcfe_tools.bounds.residuals import read_identification

    code, doc, _, out = _identify(S.sweep(truth={"Fc": -0.05, "Fv1": 2.0, "Fv2": 0.5}), tmp_path, capsys)
    assert code == 0
    j = doc["joints"]["spin"]
    assert j["static"]["Fc"] == 0.0 and min(j["lugre_steady"].values()) >= 0.0
    read_identification(out)  # raised for Fc = -3e-8 before


def test_torque_offset_is_fitted_with_its_stderr(tmp_path, capsys):
    """A 0.2 N m torque-sensor offset is reported within 3 standard errors and leaves no residual."""
    code, doc, err, _ = _identify(S.sweep(offset=0.2), tmp_path, capsys)
    assert code == 0
    j = doc["joints"]["spin"]
    assert abs(j["offset"]["value"] - 0.2) <= 3 * j["offset"]["stderr"] + 1e-3
    assert j["static_rms"] < 0.01 and "torque offset" in err
    _static_close(j)


def test_explain_draws_the_segments(tmp_path, capsys):
    """--explain writes explain.png beside the other outputs."""
    code, _, _, out = _identify(S.short_runs(), tmp_path, capsys, "--explain")
    assert code == 0 and (out / "explain.png").stat().st_size > 10_000


def test_rate_gives_the_time_of_a_log_without_t(tmp_path, capsys):
    """--rate HZ stands in for a missing 't' column (and is refused beside one)."""
    f = S.sweep()
    code, doc, _, _ = _identify(f.drop(columns=["t"]), tmp_path, capsys, "--rate", "1000")
    assert code == 0
    _static_close(doc["joints"]["spin"])
    code, _, err, _ = _identify(f, tmp_path, capsys, "--rate", "1000", name="with_t.csv")
    assert code == 2 and "--rate" in err


def test_fourier_excitation_in_auto_mode_uses_the_trajectory_method(tmp_path, capsys):
    """--method auto on a log without plateaus: trajectory mode, the static truth within 3
    standard errors (+0.5 %), the inertial report in identification.json."""
    code, doc, err, _ = _identify(S.fourier(duration=20.0), tmp_path, capsys)
    assert code == 0 and doc["method"] == "trajectory" and "trajectory mode" in err
    j = doc["joints"]["spin"]
    for k, want in S.TRUTH.items():
        assert abs(j["static"][k] - want) <= 3 * j["static_stderr"][k] + 5e-3 * want, k
    tr = doc["trajectory"]
    assert tr["n_base_parameters"] == 1 and tr["condition_number"] < 100 and tr["physically_consistent"]


def test_load_coulomb_is_asked_for_through_the_cli(tmp_path, capsys):
    """--method trajectory --load-coulomb: identification.json's trajectory section says it was
    requested; the wheel's link-side load (its inertia torque) spans less than LOAD_SPAN, so
    no k is fitted and the static truth is found as without it. Refused with other methods."""
    code, doc, _, _ = _identify(S.fourier(duration=20.0), tmp_path, capsys, "--method", "trajectory",
                                "--load-coulomb")
    assert code == 0
    lc = doc["trajectory"]["load_dependent_coulomb"]
    assert lc["requested"] and lc["coeff"] == {}
    _static_close(doc["joints"]["spin"], rel=0.01)
    code, _, err, out = _identify(S.fourier(duration=20.0), tmp_path, capsys, "--load-coulomb")
    assert code == 2 and "--load-coulomb is for --method trajectory" in err and not out.exists()


def test_trajectory_mode_corrects_a_wrong_inertia():
    """With a prior whose inertia is 30 % too large, trajectory mode reports the correction
    (the prior's torque error) and still finds the friction."""
    from bcfe_tools.identify.log import JointLog, Log
    from bcfe_tools.identify.trajectory import identify_trajectory
    from bcfe_tools.robot import load_robot

    rob = load_robot(str(S.WHEEL))
    f = S.fourier(duration=20.0)
    log = Log(t=f["t"].to_numpy(), joints={"spin": JointLog(f["q_spin"].to_numpy(), f["dq_spin"].to_numpy(),
                                                            f["tau_spin"].to_numpy())})
    wrong = rob.pinocchio_model()
    wrong.armature[:] = 0.068  # J = 0.06 -> 0.078 kg m²
    joints, report = identify_trajectory(log, rob, model=wrong)
    assert report.prior_rms["spin"] > 2 * report.fit_rms["spin"]  # the prior's torque error ...
    assert abs(report.correction_rms["spin"] - report.prior_rms["spin"]) < report.prior_rms["spin"] / 2  # ... corrected
    assert abs(report.relative_correction - 0.018 / 0.078) < 0.02
    st = joints["spin"].static
    assert abs(st.params["Fc"] - S.TRUTH["Fc"]) <= 3 * st.stderr["Fc"] + 6e-3


def test_temperature_dependence_is_fitted_where_the_log_spans_a_range(tmp_path, capsys):
    """The sweep run twice while warming from 25 to 45 °C, with Fc and Fv1 rising 0.3 %/K and
    1 %/K: both coefficients are recovered within 3 standard errors and reported."""
    import pandas as pd

    a, b = S.sweep(seed=2), S.sweep(seed=3)
    b["t"] = b["t"] + a["t"].iloc[-1] + 1e-3
    b["q_spin"] = b["q_spin"] + a["q_spin"].iloc[-1]
    f = pd.concat([a, b], ignore_index=True)
    t = f["t"].to_numpy()
    temp = 25.0 + 20.0 * t / t[-1]
    v = np.gradient(f["q_spin"].to_numpy(), t)
    dT = temp - 35.0
    true = np.sign(v) * (S.TRUTH["Fc"] * (1 + 0.003 * dT)
                         + S.TRUTH["Fv1"] * (1 + 0.01 * dT) * (1 - np.exp(-np.abs(v) / S.TRUTH["Fv2"])))
    f["tau_spin"] = f["tau_spin"] - S.true_friction(v) + true
    f["temp_spin"] = np.round(temp, 1)
    code, doc, _, _ = _identify(f, tmp_path, capsys)
    assert code == 0
    tf = doc["joints"]["spin"]["temperature"]
    assert abs(tf["a_coulomb"] - 0.003) <= 3 * tf["a_coulomb_stderr"] + 2e-4
    assert abs(tf["a_viscous"] - 0.01) <= 3 * tf["a_viscous_stderr"] + 5e-4
    assert tf["a_coulomb_identified"] and tf["a_viscous_identified"]
    # → fit-bound writes them into bcfe.toml → the feed-forward at a hot motor is closer to the truth
    from bcfe_tools.config import load_config
    from bcfe_tools.control.feedforward import friction_feedforward

    out = next(p for p in tmp_path.rglob("identification.json")).parent
    fb = tmp_path / "fit-bound"
    assert run_guarded(app, ["fit-bound", str(out), "--no-plots", "--out", str(fb)]) == 0
    cfg = load_config(fb / "bcfe.toml")
    c = cfg.temperature["spin"]
    assert (c.a_coulomb, c.a_viscous, c.t_ref) == (tf["a_coulomb"], tf["a_viscous"], tf["t_ref"])
    hot, v = 45.0, np.array([0.05, 0.3, 1.0, 2.0])
    dT = hot - 35.0
    truth = (S.TRUTH["Fc"] * (1 + 0.003 * dT) + S.TRUTH["Fv1"] * (1 + 0.01 * dT) * (1 - np.exp(-v / S.TRUTH["Fv2"])))
    ff = lambda temp: np.array([friction_feedforward(np.array([x]), cfg.friction, cfg.joint_names, 1e-6,  # noqa: E731
                                                     cfg.temperature, temp)[0] for x in v])
    err_hot, err_nominal = np.abs(ff(np.array([hot])) - truth), np.abs(ff(None) - truth)
    assert np.all(err_hot < err_nominal) and np.max(err_hot / truth) < 0.03 < np.max(err_nominal / truth)


def test_auto_mode_scans_each_joint_once(tmp_path, capsys, monkeypatch):
    """--method auto decides on the plateau scan and the plateau method reuses it."""
    import bcfe_tools.identify.pipeline as pl

    calls = []
    real = pl.scan_plateaus
    monkeypatch.setattr(pl, "scan_plateaus", lambda *a, **k: calls.append(1) or real(*a, **k))
    code, doc, _, _ = _identify(S.sweep(), tmp_path, capsys)
    assert code == 0 and doc["joints"]["spin"]["method"] == "plateaus"
    assert len(calls) == 1
