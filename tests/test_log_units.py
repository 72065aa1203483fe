"""Units and types of a log's columns (degrees among them): converted with a note, or
refused with one line naming file and column, exit code 2, nothing written."""
from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import synthlogs as S
from bcfe_cli._common import run_guarded
from bcfe_cli.main import app


def _run(frame, tmp_path, capsys, suffix=".csv", robot=S.WHEEL):
    path = tmp_path / f"log{suffix}"
    frame.to_csv(path, index=False) if suffix == ".csv" else frame.to_parquet(path, index=False)
    capsys.readouterr()
    out = Path(tempfile.mkdtemp(dir=tmp_path)) / "out"  # a fresh folder per run
    code = run_guarded(app, ["identify", "--log", str(path), "--robot", str(robot), "--out", str(out), "--overwrite",
                             "--json"])
    cap = capsys.readouterr()
    err = " ".join(cap.err.split())  # rich wraps long lines
    return code, (json.loads(cap.out) if code == 0 else None), err, out, path


def _refused(frame, tmp_path, capsys, *words, suffix=".csv", robot=S.WHEEL):
    code, _, err, out, path = _run(frame, tmp_path, capsys, suffix, robot)
    assert code == 2 and "error:" in err and err.count("error:") == 1 and "Traceback" not in err
    assert str(path) in err and not out.exists()
    for w in words:
        assert w in err, (w, err)
    return err


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
@pytest.mark.parametrize("as_int", [False, True])
def test_time_in_milliseconds_is_converted_with_a_note(tmp_path, capsys, suffix, as_int):
    """t in ms (float or integer, CSV or Parquet) is converted to s with a note; the fit is unchanged."""
    f = S.sweep()
    ref = _run(f, tmp_path, capsys)[1]["joints"]["spin"]["static"]
    g = f.copy()
    g["t"] = np.round(g["t"] * 1000).astype("int64") if as_int else g["t"] * 1000
    code, doc, err, _, _ = _run(g, tmp_path, capsys, suffix)
    assert code == 0 and "in ms" in err and any("ms" in n for n in doc["log"]["notes"])
    got = doc["joints"]["spin"]["static"]
    for k in ref:
        assert abs(got[k] - ref[k]) <= 1e-3 * abs(ref[k]), k
    assert len(doc["joints"]["spin"]["plateaus"]) == 16


def test_bool_torque_column_is_refused(tmp_path, capsys):
    """A Parquet torque column of dtype bool is refused naming the column."""
    f = S.sweep()
    f["tau_spin"] = f["tau_spin"] > 0
    _refused(f, tmp_path, capsys, "tau_spin", "bool", suffix=".parquet")


def test_datetime_time_is_converted_to_seconds(tmp_path, capsys):
    """A datetime64 time column becomes seconds from the first sample, with a note."""
    f = S.sweep()
    g = f.copy()
    g["t"] = pd.Timestamp("2026-01-01 12:00:00") + pd.to_timedelta(g["t"], unit="s")
    code, doc, err, _, _ = _run(g, tmp_path, capsys, ".parquet")
    assert code == 0 and "seconds from the first sample" in err
    assert abs(doc["log"]["dt_median"] - 1e-3) < 1e-6
    assert abs(doc["joints"]["spin"]["static"]["Fc"] - S.TRUTH["Fc"]) < 0.03


def test_positions_in_degrees_with_velocity_in_rad_are_refused(tmp_path, capsys):
    """Small motions (|q| < 3.4°) logged in degrees while dq is in rad/s: the derivative ratio refuses them."""
    t = np.arange(4000) * 1e-3
    v = 0.05 * np.sin(2 * np.pi * 0.5 * t)
    q = np.cumsum(v) * 1e-3
    f = pd.DataFrame({"t": t, "q_hinge": np.degrees(q), "dq_hinge": v, "tau_hinge": np.sin(t)})
    assert np.max(np.abs(f["q_hinge"])) < 3.4
    _refused(f, tmp_path, capsys, "q_hinge", "degrees", robot=S.PENDULUM)


def test_sweep_in_degrees_is_refused_by_the_velocity_limit(tmp_path, capsys):
    """q and dq both in degrees (consistent, |q| within the range): speeds beyond the velocity limit refuse it."""
    from bcfe_tools.robot import load_robot

    rob = load_robot("indy7")
    t = np.arange(6000) * 1e-3
    q = 0.04 * np.sin(2 * np.pi * 0.5 * t)  # [rad] a 2.3° motion at up to 0.126 rad/s = 7.2 °/s
    cols = {"t": t}
    for n in rob.joint_names:
        cols.update({f"q_{n}": np.degrees(q), f"dq_{n}": np.degrees(np.gradient(q, t)), f"tau_{n}": np.zeros_like(t)})
    f = pd.DataFrame(cols)
    assert np.max(np.abs(f["q_joint0"])) < 3.05
    _refused(f, tmp_path, capsys, "velocity limit", "deg/s", robot="indy7")


def test_units_that_cannot_be_verified_are_warned(tmp_path, capsys):
    """A joint with neither position nor velocity limits: identification runs and warns about units."""
    code, _, err, _, _ = _run(S.sweep(), tmp_path, capsys)
    assert code == 0 and "could not be verified" in err


@pytest.mark.parametrize("side,factor", [("joint", 1.0), ("motor", 50.0)])
def test_motor_current_with_a_torque_constant(tmp_path, capsys, side, factor):
    """i_<joint> [A] with --torque-constant gives the same fit as the torque column (motor side: × gear ratio 50)."""
    f = S.sweep()
    g = f.drop(columns=["tau_spin"])
    g["i_spin"] = f["tau_spin"] / (0.2 * factor)
    path = tmp_path / "cur.csv"
    g.to_csv(path, index=False)
    capsys.readouterr()
    code = run_guarded(app, ["identify", "--log", str(path), "--robot", str(S.DATA / "wheel_geared.xml"),
                             "--out", str(tmp_path / "o"), "--json", "--torque-constant", f"spin=0.2:{side}"])
    cap = capsys.readouterr()
    assert code == 0 and "i_spin" in " ".join(cap.err.split())
    got = json.loads(cap.out)["joints"]["spin"]["static"]
    assert abs(got["Fc"] - S.TRUTH["Fc"]) < 0.03


def test_motor_current_without_a_torque_constant_is_refused(tmp_path, capsys):
    """An i_<joint> column without --torque-constant is refused naming the option."""
    f = S.sweep()
    f = f.rename(columns={"tau_spin": "i_spin"})
    _refused(f, tmp_path, capsys, "i_spin", "--torque-constant")


def _geared_two_link(tmp_path, gear: float = 80.0) -> Path:
    """The two-link arm of synthlogs (gravity on both joints) with a gear ratio on both joints."""
    text = S.TWO_LINK.read_text().replace(
        "<worldbody>", f'<custom><numeric name="bcfe_gear_ratio" data="{gear:g} {gear:g}"/></custom>\n  <worldbody>', 1)
    path = tmp_path / "two_link_geared.xml"
    path.write_text(text)
    return path


def _current_log(tmp_path, sign: float = 1.0) -> Path:
    """one_joint_moves logged as motor current: τ = i × 0.2 N m/A × gear 80 (i = τ / 16 A)."""
    f = S.one_joint_moves(moving="elbow")
    g = f.drop(columns=[c for c in f if c.startswith("tau_")])
    for j in ("shoulder", "elbow"):
        g[f"i_{j}"] = sign * f[f"tau_{j}"] / 16.0
    path = tmp_path / "cur.csv"
    g.to_csv(path, index=False)
    return path


@pytest.mark.parametrize("given,sign,hint", [("0.2:joint", 1.0, "=0.2:motor?"), ("16:motor", 1.0, "=16:joint?"),
                                             ("2", 1.0, None), ("0.2:motor", -1.0, None)])
def test_a_torque_constant_that_the_model_contradicts_is_refused(tmp_path, capsys, given, sign, hint):
    """i × K_t against the rigid-body model's gravity and inertia: a constant on the wrong side of
    the gear (80×), 10× off, or a current of the wrong sign is refused naming the column; the
    hint names the other side when the factor is the gear ratio."""
    robot, path = _geared_two_link(tmp_path), _current_log(tmp_path, sign)
    capsys.readouterr()
    code = run_guarded(app, ["identify", "--log", str(path), "--robot", str(robot), "--out", str(tmp_path / "o"),
                             "--torque-constant", given])
    err = " ".join(capsys.readouterr().err.split())
    assert code == 2 and err.count("error:") == 1 and "Traceback" not in err, err
    assert str(path) in err and "column 'i_" in err and "--torque-constant" in err and not (tmp_path / "o").exists()
    assert (hint in err) if hint else ("did you mean" not in err), err


def test_the_right_torque_constant_on_a_geared_arm_is_accepted(tmp_path, capsys):
    """The same log with the constant on its real side identifies (the elbow's Coulomb level)."""
    robot, path = _geared_two_link(tmp_path), _current_log(tmp_path)
    capsys.readouterr()
    code = run_guarded(app, ["identify", "--log", str(path), "--robot", str(robot), "--out", str(tmp_path / "o"),
                             "--json", "--joints", "elbow", "--torque-constant", "0.2:motor"])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    got = json.loads(cap.out)["joints"]["elbow"]["static"]
    assert abs(got["Fc"] - S.TRUTH["Fc"]) < 0.05


def test_a_jump_that_is_no_multiple_of_2pi_is_not_unwrapped():
    """A position step of −3.63 rad at rest (logs joined end to end, a reset) is no wrap: it is
    left as logged and counted; a wrap at ±π on a moving joint is still removed."""
    from bcfe_tools.identify.units import unwrap

    t = np.arange(2000) * 1e-3
    dq = np.zeros_like(t)
    q = np.where(t < 1.0, 1.2, 1.2 - 3.63)
    w = unwrap(q, dq, t)
    assert w.jumps == 0 and w.other == 1
    np.testing.assert_array_equal(w.q, q)
    dq = np.full_like(t, 2.0)
    true = 2.5 + 2.0 * t  # from 2.5 to 6.5 rad: crosses π once
    wrapped = (true + np.pi) % (2 * np.pi) - np.pi
    w = unwrap(wrapped, dq, t)
    assert w.jumps == 1 and w.other == 0
    np.testing.assert_allclose(w.q, true, atol=1e-9)
