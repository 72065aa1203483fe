"""Bad input to `bcfe identify --log`: one clear line, exit code 2, nothing written."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app
from bcfe_tools.identify.log import JointLog, Log, read_log, write_log

PENDULUM = Path(__file__).parent / "data" / "pendulum.xml"


def _frame(n: int = 400) -> pd.DataFrame:
    t = np.arange(1, n + 1) * 1e-3
    q = 0.2 * np.sin(2 * t)
    return pd.DataFrame({"t": t, "q_hinge": q, "dq_hinge": 0.4 * np.cos(2 * t), "tau_hinge": np.sin(t)})


def _run(path: Path, tmp_path: Path, capsys) -> tuple[int, str, Path]:
    out = tmp_path / "out" / "identify"
    code = run_guarded(app, ["identify", "--log", str(path), "--robot", str(PENDULUM), "--out", str(out)])
    err = capsys.readouterr().err.strip()
    return code, err, out


def _bad(tmp_path: Path, capsys, frame: pd.DataFrame | None = None, text: str | None = None, suffix=".csv"):
    path = tmp_path / f"log{suffix}"
    if text is not None:
        path.write_text(text)
    elif suffix == ".csv":
        frame.to_csv(path, index=False)
    else:
        frame.to_parquet(path, index=False)
    code, err, out = _run(path, tmp_path, capsys)
    assert code == 2
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert str(path) in err
    assert not out.exists() and not any(out.parent.glob(".identify.tmp-*")) if out.parent.exists() else True
    return err


def test_missing_column_is_named(tmp_path, capsys):
    """A log without a joint's torque column names that column."""
    err = _bad(tmp_path, capsys, _frame().drop(columns=["tau_hinge"]))
    assert "tau_hinge" in err


def test_unknown_joint_is_named(tmp_path, capsys):
    """Columns for a joint the model does not have name the joint and the model's joints."""
    f = _frame().rename(columns={"q_hinge": "q_elbow", "dq_hinge": "dq_elbow", "tau_hinge": "tau_elbow"})
    err = _bad(tmp_path, capsys, f)
    assert "elbow" in err and "hinge" in err


def test_nan_names_column_and_row(tmp_path, capsys):
    """A NaN is reported with its column and row."""
    f = _frame()
    f.loc[57, "dq_hinge"] = np.nan
    err = _bad(tmp_path, capsys, f)
    assert "dq_hinge" in err and "row 58" in err


def test_inf_names_column_and_row(tmp_path, capsys):
    """An infinite value in a Parquet log is reported with its column and row."""
    f = _frame()
    f.loc[12, "tau_hinge"] = np.inf
    err = _bad(tmp_path, capsys, f, suffix=".parquet")
    assert "tau_hinge" in err and "row 13" in err


def test_decreasing_time_is_rejected(tmp_path, capsys):
    """A timestamp that goes backwards is reported with its row."""
    f = _frame()
    f.loc[100, "t"] = f.loc[98, "t"]
    err = _bad(tmp_path, capsys, f)
    assert "'t'" in err and "row 101" in err and "decreasing" in err


def test_duplicate_time_is_rejected(tmp_path, capsys):
    """A repeated timestamp is reported as a duplicate."""
    f = _frame()
    f.loc[200, "t"] = f.loc[199, "t"]
    err = _bad(tmp_path, capsys, f)
    assert "duplicate" in err and "row 201" in err


def test_too_few_samples(tmp_path, capsys):
    """A log with fewer rows than needed says how many it has."""
    err = _bad(tmp_path, capsys, _frame(30))
    assert "30 rows" in err


def test_degrees_are_detected(tmp_path, capsys):
    """Positions logged in degrees are recognised as such."""
    f = _frame()
    f["q_hinge"] = np.degrees(f["q_hinge"]) * 5
    err = _bad(tmp_path, capsys, f)
    assert "degrees" in err and "q_hinge" in err


def test_velocity_in_degrees_is_detected(tmp_path, capsys):
    """A velocity column in deg/s (q in rad) is recognised."""
    f = _frame()
    f["dq_hinge"] = np.degrees(f["dq_hinge"])
    err = _bad(tmp_path, capsys, f)
    assert "deg/s" in err and "dq_hinge" in err


def test_empty_file(tmp_path, capsys):
    """An empty file is reported as empty."""
    err = _bad(tmp_path, capsys, text="")
    assert "empty" in err


def test_truncated_csv(tmp_path, capsys):
    """A CSV cut off in the middle of a row is reported at that row."""
    text = _frame().to_csv(index=False)
    err = _bad(tmp_path, capsys, text=text[: len(text) - 25])
    assert "row 400" in err


def test_truncated_parquet(tmp_path, capsys):
    """A Parquet file cut short is reported as unreadable."""
    path = tmp_path / "full.parquet"
    _frame().to_parquet(path, index=False)
    data = path.read_bytes()
    bad = tmp_path / "log.parquet"
    bad.write_bytes(data[: len(data) // 2])
    code, err, out = _run(bad, tmp_path, capsys)
    assert code == 2 and "cannot read" in err and str(bad) in err and not out.exists()


def test_no_plateau_found(tmp_path, capsys):
    """A valid log of a joint that never moves at constant speed fails naming the joint."""
    f = _frame()
    f["dq_hinge"] = 0.0
    f["q_hinge"] = 0.0
    err = _bad(tmp_path, capsys, f)
    assert "hinge" in err and "plateau" in err


def test_round_trip_csv_and_parquet(tmp_path):
    """A log written by write_log reads back identical from CSV and Parquet."""
    t = np.arange(200) * 1e-3
    lg = Log(t=t, joints={"hinge": JointLog(q=np.sin(t), dq=np.cos(t), tau=t * 2, temp=25 + t)})
    for suffix in (".csv", ".parquet"):
        back = read_log(write_log(lg, tmp_path / f"l{suffix}"))
        assert np.allclose(back.joints["hinge"].q, lg.joints["hinge"].q, rtol=1e-9, atol=1e-12)
        assert np.allclose(back.joints["hinge"].temp, lg.joints["hinge"].temp)
        assert np.allclose(back.t, t)
