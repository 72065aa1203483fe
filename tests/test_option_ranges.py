"""Every numeric command-line option has a sane range: out of it, exit 2 with one message
naming the option, before any work (no traceback, no 10-minute run, no memory error)."""
from __future__ import annotations

import pytest

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app
from bcfe_tools.bounds.synthetic import write_identify_folder

ID = ["identify", "--joints", "joint3", "--speeds", "2", "--plateau-s", "0.3", "--centres", "1", "--workers", "1"]
RUN = ["run", "--scenario", "exp1", "--mode", "none", "--no-traces"]
RUN1 = [*RUN, "--duration", "0.1"]
RUN2 = ["run", "--scenario", "exp2", "--mode", "nric", "--no-traces", "--duration", "0.1"]


@pytest.fixture()
def ident(tmp_path, monkeypatch):
    monkeypatch.setenv("BCFE_RUNS", str(tmp_path / "runs"))
    monkeypatch.setenv("COLUMNS", "200")
    return write_identify_folder(tmp_path / "ident", joints=("joint0",))


def _refused(capsys, args, option, tmp_path) -> None:
    out = tmp_path / "out"
    assert run_guarded(app, [*args, "--out", str(out)] if args[0] != "plant-demo" else args) == 2
    cap = capsys.readouterr()
    text = " ".join((cap.err + cap.out).split())
    assert "Traceback" not in text and option in text, text
    assert "config" not in text  # the option is named, not a config key it would have become
    assert not out.exists()


@pytest.mark.parametrize("extra, option", [
    (["--bins", "1000000"], "--bins"), (["--bins", "0"], "--bins"), (["--margin", "inf"], "--margin"),
    (["--margin", "nan"], "--margin"), (["--constant", "nan"], "--constant"), (["--constant", "inf"], "--constant"),
    (["--constant", "2", "--weights", "1,1,1,nan,1,1"], "--weights"), (["--coverage", "nan"], "--coverage"),
    (["--slack", "0"], "--slack")])
def test_fit_bound_option_out_of_range(extra, option, ident, capsys, tmp_path):
    """D7 and the cosmetic items: fit-bound refuses an out-of-range option by its name, at once."""
    _refused(capsys, ["fit-bound", str(ident), "--no-plots", *extra], option, tmp_path)


@pytest.mark.parametrize("extra, option", [
    (["--seed", "-1"], "--seed"), (["--v-min", "inf"], "--v-min"), (["--speeds", "100000"], "--speeds"),
    (["--plateau-s", "1e9"], "--plateau-s"), (["--centres", "100000"], "--centres"),
    (["--workers", "1000"], "--workers")])
def test_identify_option_out_of_range(extra, option, ident, capsys, tmp_path):
    """identify refuses out-of-range sweep options by name before sweeping."""
    _refused(capsys, [*ID, *extra], option, tmp_path)


@pytest.mark.parametrize("args, option", [
    ([*RUN1, "--seed", "-1"], "--seed"), ([*RUN, "--duration", "1e9"], "--duration"),
    ([*RUN, "--speed", "0.0001"], "--speed"), ([*RUN2, "--push-duration", "inf"], "--push-duration"),
    ([*RUN2, "--push-force", "1e9", "0", "0"], "--push-force"), ([*RUN1, "--workers", "1000"], "--workers")])
def test_run_option_out_of_range(args, option, ident, capsys, tmp_path):
    """run refuses out-of-range options by name before simulating (1e9 s used to be a memory error)."""
    _refused(capsys, args, option, tmp_path)


@pytest.mark.parametrize("extra, option", [
    (["--seconds", "inf"], "--seconds"), (["--push", "inf"], "--push"), (["--seed", "-1"], "--seed")])
def test_plant_demo_option_out_of_range(extra, option, capsys, tmp_path):
    """plant-demo refuses infinite durations and pushes and negative seeds by name."""
    _refused(capsys, ["plant-demo", "--seconds", "0.05", *extra], option, tmp_path)
