"""`bcfe run` from the command line: outputs, config discovery, errors."""
from __future__ import annotations

import json

import pytest

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app
from bcfe_tools.config import default_config, save_config

REQUIRED = {"mode", "alpha", "rms_position_error_m", "max_position_error_m", "rms_orientation_error_rad"}
EXP2 = {"peak_plate_force_n", "mean_plate_force_n", "push_displacement_m", "return_time_s"}


@pytest.fixture
def runs_root(tmp_path, monkeypatch):
    root = tmp_path / "runs"
    monkeypatch.setenv("BCFE_RUNS", str(root))
    return root


def _metrics(folder):
    return json.loads((folder / "metrics.json").read_text())


def test_exp1_run_writes_metrics_table_and_figure(tmp_path, runs_root):
    """A short Exp1 run writes metrics.json with the required keys, metrics.md and Fig-6."""
    out = tmp_path / "out"
    code = run_guarded(app, ["run", "--scenario", "exp1", "--mode", "bounded", "--alpha", "15", "--alpha", "5",
                             "--duration", "0.5", "--out", str(out)])
    assert code == 0
    doc = _metrics(out)
    assert [e["run"] for e in doc["runs"]] == ["bounded-a15", "bounded-a5"]
    assert all(REQUIRED <= set(e) for e in doc["runs"])
    assert doc["config"] == "bundled defaults" and doc["seed"] == 0
    assert "| bounded-a15 |" in (out / "metrics.md").read_text()
    assert (out / "fig6_exp1.png").stat().st_size > 10_000
    assert (out / "traces" / "exp1_ideal.parquet").is_file()


def test_exp2_run_writes_interaction_metrics_and_fig7(tmp_path, runs_root):
    """A short Exp2 run has the plate and push keys and one Fig-7 per run."""
    out = tmp_path / "out"
    assert run_guarded(app, ["run", "--scenario", "exp2", "--mode", "nric", "--duration", "0.3",
                             "--out", str(out), "--seed", "4", "--no-traces"]) == 0
    doc = _metrics(out)
    (entry,) = doc["runs"]
    assert EXP2 <= set(entry) and entry["push_displacement_m"] is None  # 0.3 s: before the push
    assert doc["seed"] == 4
    assert (out / "fig7_exp2_nric.png").is_file()
    assert not (out / "traces").exists()


def test_latest_fit_bound_config_is_used_and_output_lands_beside_it(runs_root):
    """With no --config the newest runs/*/fit-bound/bcfe.toml is used; output goes to runs/<stamp>/run."""
    stamp = runs_root / "20260101-000000-000"
    (stamp / "fit-bound").mkdir(parents=True)
    save_config(default_config("indy7"), stamp / "fit-bound" / "bcfe.toml")
    assert run_guarded(app, ["run", "--scenario", "exp1", "--mode", "none", "--duration", "0.2"]) == 0
    doc = _metrics(stamp / "run")
    assert doc["config"].endswith("fit-bound/bcfe.toml")


def test_two_workers_give_the_same_metrics_as_one(tmp_path, runs_root):
    """Running in two worker processes reproduces the single-process metrics exactly."""
    args = ["run", "--scenario", "exp1", "--mode", "bounded", "--alpha", "10", "--duration", "0.4"]
    assert run_guarded(app, args + ["--out", str(tmp_path / "a")]) == 0
    assert run_guarded(app, args + ["--out", str(tmp_path / "b"), "--workers", "2"]) == 0
    strip = [{k: v for k, v in e.items() if k not in ("wall_time_s", "real_time_factor")}
             for e in _metrics(tmp_path / "a")["runs"]]
    assert strip == [{k: v for k, v in e.items() if k not in ("wall_time_s", "real_time_factor")}
                     for e in _metrics(tmp_path / "b")["runs"]]


@pytest.mark.parametrize("args,needle", [
    (["--mode", "pid"], "--mode"),
    (["--scenario", "exp3"], "--scenario"),
    (["--mode", "nric", "--alpha", "3"], "--alpha"),
    (["--duration", "-1"], "--duration"),
    (["--workers", "0"], "--workers"),
    (["--plate-intrusion", "0.5"], "--plate-intrusion"),
    (["--speed", "0"], "--speed"),
    (["--profile", "ur5_default"], "key 'joints'"),  # another arm's plant
])
def test_bad_option_is_one_line_and_exit_2(tmp_path, runs_root, capsys, args, needle):
    """A bad option value exits 2 with one error line naming it and writes nothing."""
    out = tmp_path / "out"
    assert run_guarded(app, ["run", *args, "--out", str(out)]) == 2
    cap = capsys.readouterr()
    err = cap.err.strip()
    assert err.count("\n") == 0 and needle in err and "Traceback" not in err
    assert "%" not in cap.out  # rejected before any progress bar is shown
    assert not out.exists()


def test_bad_config_file_names_the_file(tmp_path, runs_root, capsys):
    """A config with a bad key exits 2 naming the file, and nothing is written."""
    bad = tmp_path / "bcfe.toml"
    bad.write_text('schema_version = 1\nrobot = "indy7"\nbogus = 3\n')
    out = tmp_path / "out"
    assert run_guarded(app, ["run", "--config", str(bad), "--out", str(out), "--duration", "0.1"]) == 2
    assert str(bad) in capsys.readouterr().err
    assert not out.exists()


def test_missing_config_file_is_a_clear_error(tmp_path, runs_root, capsys):
    """--config pointing nowhere exits 2 saying what was expected."""
    assert run_guarded(app, ["run", "--config", str(tmp_path / "nope.toml")]) == 2
    assert "bcfe.toml" in capsys.readouterr().err
