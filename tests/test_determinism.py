"""Determinism: the same `bcfe run` command twice gives identical metrics
and bit-identical traces, and the seed is recorded."""
from __future__ import annotations

import json

import pandas as pd

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app

TIMING = ("wall_time_s", "real_time_factor")


def test_same_command_same_metrics_and_bit_identical_traces(tmp_path, monkeypatch):
    """Two runs of one command (exp2 with plate and push, seed 7): metrics equal, every trace column bit-identical."""
    monkeypatch.setenv("BCFE_RUNS", str(tmp_path / "runs"))
    monkeypatch.setenv("COLUMNS", "200")
    args = ["run", "--scenario", "exp2", "--mode", "bounded", "--alpha", "10", "--duration", "0.3", "--seed", "7"]
    for name in ("a", "b"):
        assert run_guarded(app, [*args, "--out", str(tmp_path / name)]) == 0
    docs = [json.loads((tmp_path / n / "metrics.json").read_text()) for n in ("a", "b")]
    assert docs[0]["seed"] == 7
    runs = [[{k: v for k, v in e.items() if k not in TIMING} for e in d["runs"]] for d in docs]
    assert runs[0] == runs[1]
    files = sorted(p.name for p in (tmp_path / "a" / "traces").glob("*.parquet"))
    assert files and files == sorted(p.name for p in (tmp_path / "b" / "traces").glob("*.parquet"))
    for f in files:
        a, b = (pd.read_parquet(tmp_path / n / "traces" / f) for n in ("a", "b"))
        assert list(a.columns) == list(b.columns)
        for c in a.columns:
            assert a[c].to_numpy().tobytes() == b[c].to_numpy().tobytes(), (f, c)
