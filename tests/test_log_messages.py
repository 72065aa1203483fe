"""Cosmetic items of issue 9: a bad log value or column is reported as it is in the file."""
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
    """A NaN stored in a Parquet column is reported as NaN with its row."""
    f = _frame()
    f.loc[5, "q_hinge"] = np.nan
    p = tmp_path / "log.parquet"
    f.to_parquet(p, index=False)
    with pytest.raises(LogError, match=r"log.parquet: column 'q_hinge', row 6: value NaN is not"):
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
