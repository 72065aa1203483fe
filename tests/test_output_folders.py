"""Output paths (docs/reliability.md): nothing bcfe did not write is deleted, a bad --out or
--plot is refused with one line and exit 2 before any work, killed runs leave no litter."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app
from bcfe_tools.bounds.synthetic import write_identify_folder
from cli_checks import ID_SHORT, one_line_error

UNWRITABLE = Path("/sys/bcfe-probe/out")  # /sys refuses mkdir even to root (chmod does not stop root)
RUN_SHORT = ["run", "--scenario", "exp1", "--mode", "none", "--duration", "0.1", "--no-traces"]
EXPORT = ["export", "--config", "indy7"]


def _refused(capsys, *needles) -> str:
    """One error line naming ``needles``, refused before any progress bar (any work)."""
    return one_line_error(capsys, *needles, no_progress=True)

@pytest.fixture()
def ident(tmp_path):
    return write_identify_folder(tmp_path / "ident", joints=("joint0",))


def _user_folder(tmp_path) -> Path:
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("years of work")
    return mine


@pytest.mark.parametrize("cmd", ["fit-bound", "run", "identify", "export"])
def test_non_empty_foreign_out_is_refused_and_kept(cmd, runs, tmp_path, ident, capsys):
    """D8: --out naming a non-empty folder bcfe did not write gives exit 2 and deletes nothing."""
    mine = _user_folder(tmp_path)
    args = {"fit-bound": ["fit-bound", str(ident), "--no-plots"], "run": RUN_SHORT, "identify": ID_SHORT,
            "export": EXPORT}[cmd]
    assert run_guarded(app, [*args, "--out", str(mine), "--overwrite"]) == 2
    _refused(capsys, str(mine), "bcfe did not write")
    assert [p.name for p in mine.iterdir()] == ["thesis.tex"]
    assert (mine / "thesis.tex").read_text() == "years of work"


def test_previous_output_of_same_stage_needs_overwrite(runs, tmp_path, ident, capsys):
    """D8: a previous fit-bound output is replaced only with --overwrite; without it, exit 2 and kept."""
    out = tmp_path / "fb"
    assert run_guarded(app, ["fit-bound", str(ident), "--no-plots", "--out", str(out)]) == 0
    first = (out / "bcfe.toml").read_text()
    capsys.readouterr()
    assert run_guarded(app, ["fit-bound", str(ident), "--no-plots", "--margin", "2", "--out", str(out)]) == 2
    _refused(capsys, str(out), "--overwrite")
    assert (out / "bcfe.toml").read_text() == first
    assert run_guarded(app, ["fit-bound", str(ident), "--no-plots", "--margin", "2", "--out", str(out),
                             "--overwrite"]) == 0
    assert (out / "bcfe.toml").read_text() != first and "margin 2" in (out / "bcfe.toml").read_text()
    assert sorted(p.name for p in out.parent.iterdir()) == ["fb", "ident"]  # no .old or .tmp left


def test_overwrite_refuses_other_stage_and_added_files(runs, tmp_path, ident, capsys):
    """--overwrite replaces only the same stage's output, and not when someone added files to it."""
    assert run_guarded(app, ["fit-bound", str(ident), "--no-plots", "--out", str(ident), "--overwrite"]) == 2
    _refused(capsys, "identify", str(ident))
    assert (ident / "residuals.parquet").is_file()
    out = tmp_path / "fb"
    assert run_guarded(app, ["fit-bound", str(ident), "--no-plots", "--out", str(out)]) == 0
    (out / "notes.txt").write_text("mine")
    capsys.readouterr()
    assert run_guarded(app, ["fit-bound", str(ident), "--no-plots", "--out", str(out), "--overwrite"]) == 2
    _refused(capsys, "notes.txt")
    assert (out / "notes.txt").read_text() == "mine"


def test_default_output_never_replaces_an_earlier_one(runs, capsys):
    """Two fit-bound runs with the default output keep both results (the second in a new run folder)."""
    ident = write_identify_folder(runs / "20260101-000000-000" / "identify", joints=("joint0",))
    assert run_guarded(app, ["fit-bound", "--no-plots"]) == 0
    first = ident.parent / "fit-bound" / "bcfe.toml"
    before = first.read_text()
    assert run_guarded(app, ["fit-bound", str(ident), "--no-plots", "--margin", "2"]) == 0
    assert first.read_text() == before
    assert len(list(runs.glob("*/fit-bound/bcfe.toml"))) == 2


@pytest.mark.parametrize("cmd", ["fit-bound", "run", "identify", "export"])
def test_out_naming_a_file_is_refused_before_work(cmd, runs, tmp_path, ident, capsys):
    """D9: --out naming an existing file: exit 2 and one line before any work; the file and its folder unchanged."""
    f = tmp_path / "out.txt"
    f.write_text("keep")
    args = {"fit-bound": ["fit-bound", str(ident), "--no-plots"], "run": RUN_SHORT, "identify": ID_SHORT,
            "export": EXPORT}[cmd]
    assert run_guarded(app, [*args, "--out", str(f)]) == 2
    _refused(capsys, str(f), "is a file")
    assert f.read_text() == "keep"
    assert not list(tmp_path.glob(".*tmp*"))


@pytest.mark.parametrize("cmd", ["fit-bound", "run", "identify", "export"])
def test_out_under_a_file_or_unwritable_is_refused_before_work(cmd, runs, tmp_path, ident, capsys):
    """D10: --out under a file or in a place that cannot be written: exit 2, one line, before any work."""
    f = tmp_path / "out.txt"
    f.write_text("keep")
    args = {"fit-bound": ["fit-bound", str(ident), "--no-plots"], "run": RUN_SHORT, "identify": ID_SHORT,
            "export": EXPORT}[cmd]
    assert run_guarded(app, [*args, "--out", str(f / "sub")]) == 2
    _refused(capsys, str(f))
    assert run_guarded(app, [*args, "--out", str(UNWRITABLE)]) == 2
    _refused(capsys, "cannot write")


def test_plant_demo_plot_checked_before_simulating(tmp_path, capsys):
    """D10: --plot onto a folder, under a file, into an unwritable place or onto a file: exit 2 before simulating."""
    f = tmp_path / "f.png"
    f.write_bytes(b"mine")
    for plot, needle in ((tmp_path, "is a folder"), (f / "x.png", "is a file"),
                         (UNWRITABLE / "x.png", "cannot write"), (f, "--overwrite")):
        assert run_guarded(app, ["plant-demo", "--seconds", "0.05", "--plot", str(plot)]) == 2
        cap = capsys.readouterr()
        assert "Traceback" not in cap.err and needle in " ".join(cap.err.split()), cap.err
        assert "joint0" not in cap.out  # no table: nothing was simulated
    assert f.read_bytes() == b"mine"
    assert run_guarded(app, ["plant-demo", "--seconds", "0.05", "--plot", str(f), "--overwrite"]) == 0
    assert f.read_bytes()[:4] == b"\x89PNG"


_KILLED = """
import os, signal, sys
from bcfe_tools.runs import staged_output
with staged_output(sys.argv[1], "run") as tmp:
    (tmp / "metrics.json").write_text("{")
    os.kill(os.getpid(), signal.SIGKILL)
"""


def test_stale_temporary_folders_of_a_killed_run_are_removed_next_time(runs, tmp_path):
    """D11: SIGKILL while writing leaves runs/<stamp>/.run.tmp-*; the next command that writes removes it."""
    killed = runs / "20260101-000000-000" / "run"
    proc = subprocess.run([sys.executable, "-c", _KILLED, str(killed)], env=dict(os.environ))
    assert proc.returncode == -9
    assert len(list(runs.glob("*/.run.tmp-*"))) == 1
    from bcfe_tools.runs import staged_output

    with staged_output(runs / "20260102-000000-000" / "run", "run") as tmp:
        (tmp / "metrics.json").write_text("{}")
    assert not list(runs.glob("*/.*tmp*"))
    assert sorted(p.name for p in runs.iterdir()) == ["20260102-000000-000"]  # the emptied run folder went too


def test_a_running_commands_temporary_folder_is_left_alone(runs):
    """Cleaning removes only folders of dead processes: a live one's temporary folder stays."""
    from bcfe_tools.runs import staged_output

    with staged_output(runs / "a" / "run", "run") as live:
        with staged_output(runs / "b" / "run", "run") as tmp:
            (tmp / "x").write_text("")
        assert live.is_dir()
    assert json.loads((runs / "a" / "run" / ".bcfe-output.json").read_text())["stage"] == "run"
