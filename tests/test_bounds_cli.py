"""`bcfe fit-bound` end to end on synthetic identification folders, and its bad-input handling."""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app
from bcfe_tools.config import default_config, load_config
from bcfe_tools.bounds.synthetic import write_identify_folder



def _err_lines(capsys) -> list[str]:
    return [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]


def test_fit_bound_writes_loadable_config_beside_identify(runs, capsys):
    """With no argument fit-bound uses the newest identify folder and writes a valid bcfe.toml beside it."""
    ident = write_identify_folder(runs / "20260101-000000-000" / "identify", joints=("joint0", "joint3"))
    assert run_guarded(app, ["fit-bound"]) == 0
    out = capsys.readouterr().out
    cfg_path = ident.parent / "fit-bound" / "bcfe.toml"
    assert str(cfg_path) in out.replace("\n", "")
    cfg = load_config(cfg_path)
    summary = json.loads((cfg_path.parent / "bounds.json").read_text())
    for j in ("joint0", "joint3"):
        np.testing.assert_allclose(cfg.bound[j].value, summary["joints"][j]["value"])
        assert len(cfg.bound[j].value) > 1 and (cfg_path.parent / f"bound_{j}.png").is_file()
        assert cfg.friction[j].Fc == 10.0  # the identified feed-forward, not the default's
    default = default_config("indy7")
    assert cfg.friction["joint1"] == default.friction["joint1"]  # not identified: kept
    np.testing.assert_array_equal(cfg.nric.K, default.nric.K)
    assert cfg.provenance["kind"] == "velocity" and cfg.provenance["coverage"] == 0.99


def test_constant_bound_option(runs, tmp_path):
    """--constant α --weights w writes f_i = α w_i for every joint."""
    ident = write_identify_folder(tmp_path / "ident", joints=("joint0",))
    out = tmp_path / "fb"
    assert run_guarded(app, ["fit-bound", str(ident), "--constant", "10", "--weights", "1,1,1,0.5,0.5,0.25",
                             "--out", str(out), "--no-plots"]) == 0
    cfg = load_config(out / "bcfe.toml")
    assert [float(cfg.bound[j].evaluate(0.5)) for j in cfg.joint_names] == [10, 10, 10, 5, 5, 2.5]


def test_holdout_coverage_reported(runs, tmp_path):
    """--holdout reports, per joint, ≥ requested − 1 pp coverage on a second synthetic sweep with another seed."""
    fit = write_identify_folder(tmp_path / "a", seed=1, joints=("joint0", "joint4"))
    held = write_identify_folder(tmp_path / "b", seed=2, joints=("joint0", "joint4"))
    out = tmp_path / "fb"
    assert run_guarded(app, ["fit-bound", str(fit), "--holdout", str(held), "--out", str(out), "--no-plots"]) == 0
    summary = json.loads((out / "bounds.json").read_text())
    for j in ("joint0", "joint4"):
        assert summary["held_out"][j]["coverage"] >= 0.99 - 0.01


def _one_line_exit2(capsys, args, *fragments):
    code = run_guarded(app, args)
    lines = _err_lines(capsys)
    assert code == 2 and len(lines) == 1, lines
    for f in fragments:
        assert f in lines[0], lines[0]
    return lines[0]


def test_missing_folder_exit2_one_line(runs, tmp_path, capsys):
    """A folder that does not exist gives exit 2, one line, and writes nothing."""
    _one_line_exit2(capsys, ["fit-bound", str(tmp_path / "nope")], "nope", "not found")
    assert not runs.exists()


def test_no_identify_run_exit2(runs, capsys):
    """With no identify run to default to, exit 2 says to run `bcfe identify` first."""
    _one_line_exit2(capsys, ["fit-bound"], "bcfe identify")


@pytest.mark.parametrize("missing", ["residuals.parquet", "identification.json"])
def test_missing_file_exit2_one_line(runs, tmp_path, capsys, missing):
    """A folder without residuals.parquet or identification.json gives exit 2 naming the file; nothing written."""
    ident = write_identify_folder(runs / "20260101-000000-000" / "identify")
    (ident / missing).unlink()
    _one_line_exit2(capsys, ["fit-bound", str(ident)], missing, "not found")
    assert not (ident.parent / "fit-bound").exists()


def test_missing_column_exit2_names_column(runs, tmp_path, capsys):
    """A residual table without the model column gives exit 2 naming the column."""
    ident = write_identify_folder(tmp_path / "ident")
    df = pd.read_parquet(ident / "residuals.parquet").drop(columns=["model_lugre"])
    df.to_parquet(ident / "residuals.parquet")
    _one_line_exit2(capsys, ["fit-bound", str(ident), "--model", "lugre"], "model_lugre", "missing column")


def test_bad_weights_exit2(runs, tmp_path, capsys):
    """--weights that are not numbers, or not one per joint, give exit 2 with one line."""
    ident = write_identify_folder(tmp_path / "ident")
    _one_line_exit2(capsys, ["fit-bound", str(ident), "--constant", "5", "--weights", "1,a"], "--weights")
    _one_line_exit2(capsys, ["fit-bound", str(ident), "--constant", "5", "--weights", "1,1"], "expected 6")
