"""Log messages: a bad log value or column is reported as it is in the file."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from bcfe_tools.errors import LogError
from bcfe_tools.identify.log import read_log

PENDULUM = Path(__file__).parent / "data" / "pendulum.xml"


def _frame(n: int = 2000) -> pd.DataFrame:
    t = np.arange(n) * 1e-3
    return pd.DataFrame({"t": t, "q_hinge": 0.2 * np.sin(2 * t), "dq_hinge": 0.4 * np.cos(2 * t),
                         "tau_hinge": np.sin(t)})


def _csv_with(tmp_path, field: str) -> Path:
    p = tmp_path / "log.csv"
    _frame().to_csv(p, index=False)
    lines = p.read_text().splitlines()
    cells = lines[5].split(",")
    cells[1] = field
    lines[5] = ",".join(cells)
    p.write_text("\n".join(lines) + "\n")
    return p


def test_nan_literal_is_not_called_empty(tmp_path):
    """A 'nan' written in a CSV is quoted as it is, not reported as an empty (truncated) value."""
    with pytest.raises(LogError, match=r"log.csv: column 'q_hinge', row 5 \(line 6\): value 'nan' is not"):
        read_log(_csv_with(tmp_path, "nan"))


def test_empty_field_is_still_called_empty(tmp_path):
    """An empty CSV field keeps its 'empty (truncated file?)' message."""
    with pytest.raises(LogError, match=r"row 5 \(line 6\): value empty \(truncated file\?\)"):
        read_log(_csv_with(tmp_path, ""))


def test_parquet_nan_is_called_nan(tmp_path):
    """A NaN written by pandas to Parquet is stored as a null: reported as NaN or null, with its row."""
    f = _frame()
    f.loc[5, "q_hinge"] = np.nan
    p = tmp_path / "log.parquet"
    f.to_parquet(p, index=False)
    with pytest.raises(LogError, match=r"log.parquet: column 'q_hinge', row 6: value NaN or null \(a missing value\) "
                                       r"is not"):
        read_log(p)


def test_duplicate_csv_column_is_named_as_written(tmp_path):
    """A repeated CSV column is named as in the header ('tau_hinge'), not as pandas renames it ('tau_hinge.1')."""
    p = tmp_path / "log.csv"
    f = _frame()
    f.to_csv(p, index=False)
    lines = p.read_text().splitlines()
    p.write_text("\n".join([lines[0] + ",tau_hinge"] + [ln + ",0.1" for ln in lines[1:]]) + "\n")
    with pytest.raises(LogError, match=r"log.csv: column 'tau_hinge' appears more than once"):
        read_log(p)


@pytest.mark.parametrize("decimal", [".", ","])
def test_semicolon_csv_is_read_with_a_note(tmp_path, decimal):
    """A ';'-separated CSV (a spreadsheet's export, with a decimal point or comma) is read, not
    refused as 'missing time column t'."""
    p = tmp_path / "log.csv"
    _frame().to_csv(p, index=False, sep=";", decimal=decimal)
    lg = read_log(p)
    assert np.allclose(lg.joints["hinge"].q, _frame()["q_hinge"]) and any("';'" in n for n in lg.notes)


def test_parquet_null_in_a_text_column_is_not_called_truncated(tmp_path):
    """A Parquet null is a missing value, not an 'empty (truncated file?)' CSV field."""
    f = _frame().astype({"q_hinge": object})
    f.loc[7, "q_hinge"] = None
    p = tmp_path / "log.parquet"
    f.to_parquet(p, index=False)
    with pytest.raises(LogError, match=r"row 8: value (NaN or )?null \(a missing value\)") as e:
        read_log(p)
    assert "truncated" not in str(e.value)


@pytest.mark.parametrize("rate", [1e-6, 0.5, 1e7])
def test_implausible_rate_is_refused_as_a_rate(tmp_path, rate):
    """--rate outside a robot log's rates is refused naming the range, not as 'degrees'."""
    f = _frame().drop(columns="t")
    p = tmp_path / "log.csv"
    f.to_csv(p, index=False)
    with pytest.raises(LogError, match=r"--rate must be a robot log's sample rate") as e:
        read_log(p, rate=rate)
    assert "degree" not in str(e.value)


def test_wrong_rate_is_named_as_the_rate(tmp_path):
    """A log sampled at 1 kHz given --rate 10: every joint's dq is 100x the derivative of q at
    that rate; the message says the rate looks like ~1000 Hz (not ms, not degrees)."""
    f = _frame(4000).drop(columns="t")
    p = tmp_path / "log.csv"
    f.to_csv(p, index=False)
    with pytest.raises(LogError, match=r"--rate 10 Hz.*looks like ~1e\+03 Hz"):
        read_log(p, rate=10.0)
    assert len(read_log(p, rate=1000.0)) == 4000


def test_very_wide_header_is_refused_at_once(tmp_path):
    """200 000 columns: refused by the width limit before parsing; a repeated column among
    5 000 is found by a linear check (the quadratic one took minutes on such headers)."""
    p = tmp_path / "wide.csv"
    p.write_text(",".join(f"c{i}" for i in range(200_000)) + "\n" + ",".join("0" for _ in range(200_000)) + "\n")
    with pytest.raises(LogError, match=r"200000 columns; a log has at most"):
        read_log(p)
    names = [f"q_j{i}" for i in range(5000)] + ["q_j17"]
    p.write_text(",".join(names) + "\n")
    with pytest.raises(LogError, match=r"column 'q_j17' appears more than once"):
        read_log(p)


@pytest.mark.parametrize("dtype", [object, "string", "str"])
def test_iso_time_text_is_converted_whatever_the_dtype(tmp_path, dtype):
    """ISO-8601 time text is seconds from the first sample, whether pandas holds it as object
    (pandas 2), 'str' (pandas 3's default) or 'string'; and through a CSV with the pandas
    installed."""
    from bcfe_tools.identify.units import datetime_seconds

    f = _frame()
    stamps = pd.Timestamp("2026-01-01T12:00:00") + pd.to_timedelta(f["t"], unit="s")
    g = f.assign(t=stamps.dt.strftime("%Y-%m-%dT%H:%M:%S.%f"))
    try:
        g["t"] = g["t"].astype(dtype)
    except TypeError:
        pytest.skip(f"dtype {dtype} not in this pandas")
    t, note = datetime_seconds(g, "log")
    assert t is not None and np.allclose(t, f["t"], atol=1e-9) and "ISO-8601" in note
    p = tmp_path / "iso.csv"
    g.to_csv(p, index=False)
    lg = read_log(p)
    assert np.allclose(lg.t, f["t"], atol=1e-9)
