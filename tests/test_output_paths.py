"""Output paths, second probe (docs/reliability.md, classes "deletion" and "output paths"):
bcfe replaces only what its marker proves it wrote, whatever the flags, and every output
path of every command is resolved and checked before any work."""
from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app
from bcfe_tools.bounds.synthetic import write_identify_folder
from bcfe_tools.runs import MARKER, check_output, write_marker
from bcfe_tools.errors import RunError
from cli_checks import ID_SHORT, one_line_error

RUN_SHORT = ["run", "--scenario", "exp1", "--mode", "none", "--duration", "0.1", "--no-traces"]


def _refused(capsys, *needles) -> str:
    """One error line naming ``needles``, refused before any progress bar (any work)."""
    return one_line_error(capsys, *needles, no_progress=True)

@pytest.fixture()
def ident(tmp_path):
    return write_identify_folder(tmp_path / "ident", joints=("joint0",))


def _files(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): p.read_text() for p in sorted(folder.rglob("*")) if p.is_file()}


def _look_alike(folder: Path, kind: str) -> Path:
    """A user's folder whose file names look like a bcfe output of ``kind`` (no marker)."""
    folder.mkdir()
    if kind == "run":
        (folder / "metrics.json").write_text('{"mine": 1}')
        (folder / "fig_for_paper.png").write_text("my figure")
        (folder / "traces").mkdir()
        (folder / "traces" / "my_trace_notes.csv").write_text("a,b\n1,2\n")
    elif kind == "fit-bound":
        (folder / "bcfe.toml").write_text("# hand-written\n")
    elif kind == "identify":
        (folder / "identification.json").write_text("{}")
        (folder / "friction.png").write_text("mine")
    else:  # tune
        (folder / "pareto.parquet").write_text("mine")
        (folder / "bcfe.toml").write_text("# mine\n")
    return folder


@pytest.mark.parametrize("kind", ["run", "fit-bound", "identify", "tune"])
def test_look_alike_folder_without_marker_is_never_replaced(kind, runs, tmp_path, ident, capsys):
    """A folder whose names look like an output but has no marker is refused even with
    --overwrite, and the message does not invite --overwrite."""
    mine = _look_alike(tmp_path / "mine", kind)
    before = _files(mine)
    if kind == "tune":  # the check itself: tune calls it before simulating (test below)
        with pytest.raises(RunError, match="bcfe did not write") as e:
            check_output(mine, "tune", overwrite=True)
        assert "--overwrite" not in str(e.value)
        return
    args = {"fit-bound": ["fit-bound", str(ident), "--no-plots"], "run": RUN_SHORT, "identify": ID_SHORT}[kind]
    assert run_guarded(app, [*args, "--out", str(mine), "--overwrite"]) == 2
    err = _refused(capsys, str(mine), "bcfe did not write")
    assert "--overwrite" not in err
    assert _files(mine) == before


def test_marker_of_another_shape_or_oversized_proves_nothing(tmp_path):
    """A marker that is not bcfe's (wrong stage type, entries not a list, huge, deeply nested) is no proof."""
    for text in ('{"stage": "run", "entries": "x"}', '{"stage": 1}', "[" * 100000 + "]" * 100000,
                 '{"stage": "run", "entries": []}' + " " * (2 * 1024 * 1024)):
        folder = tmp_path / f"f{len(list(tmp_path.iterdir()))}"
        folder.mkdir()
        (folder / MARKER).write_text(text)
        (folder / "metrics.json").write_text("mine")
        with pytest.raises(RunError, match="bcfe did not write"):
            check_output(folder, "run", overwrite=True)


def _tune_without_runs(monkeypatch):
    """Make any simulation of tune fail loudly: the checks must come before it."""
    from bcfe_tools.studies.evaluation import CandidateRuns

    def no_runs(self, cands):
        raise AssertionError("tune simulated before checking its output paths")

    monkeypatch.setattr(CandidateRuns, "evaluate", no_runs)


@pytest.fixture()
def fit_bound_folder(tmp_path, ident):
    from bcfe_tools.bounds.pipeline import fit_bounds

    return fit_bounds(ident, out=tmp_path / "fb", plots=False).out


def test_tune_keeps_an_earlier_tune_output_without_overwrite(runs, tmp_path, fit_bound_folder, monkeypatch, capsys):
    """tune has --overwrite; without it a previous tune output is refused before any run."""
    _tune_without_runs(monkeypatch)
    out = tmp_path / "tune"
    out.mkdir()
    (out / "bcfe.toml").write_text("# earlier tune\n")
    write_marker(out, "tune")
    assert run_guarded(app, ["tune", str(fit_bound_folder), "--out", str(out)]) == 2
    _refused(capsys, str(out), "--overwrite")
    assert (out / "bcfe.toml").read_text() == "# earlier tune\n"


@pytest.mark.parametrize("where", ["file", "under-file", "dangling-link", "unwritable"])
@pytest.mark.parametrize("option", ["--out", "--cache-dir"])
def test_tune_paths_checked_before_simulating(option, where, runs, tmp_path, fit_bound_folder, monkeypatch, capsys):
    _tune_without_runs(monkeypatch)
    f = tmp_path / "a-file"
    f.write_text("x")
    link = tmp_path / "dangling"
    link.symlink_to(tmp_path / "nowhere")
    path = {"file": f, "under-file": f / "sub", "dangling-link": link,
            "unwritable": Path("/sys/bcfe-probe/out")}[where]
    if option == "--cache-dir" and where == "dangling-link":
        path = link / "sub"
    assert run_guarded(app, ["tune", str(fit_bound_folder), option, str(path)]) == 2
    _refused(capsys, option, str(path))
    assert f.read_text() == "x"


@pytest.mark.parametrize("cmd", ["identify", "fit-bound", "run"])
def test_dangling_link_as_out_is_refused_before_work(cmd, runs, tmp_path, ident, capsys):
    """A dangling symlink as --out: exit 2 before any work (was FileExistsError after it)."""
    link = tmp_path / "out"
    link.symlink_to(tmp_path / "gone")
    args = {"fit-bound": ["fit-bound", str(ident), "--no-plots"], "run": RUN_SHORT, "identify": ID_SHORT}[cmd]
    assert run_guarded(app, [*args, "--out", str(link)]) == 2
    _refused(capsys, "dangling symbolic link", str(link))
    assert link.is_symlink() and not (tmp_path / "gone").exists()


def test_link_to_a_folder_as_out_is_left_alone(runs, tmp_path, ident, capsys):
    """A symlinked --out is refused: not replaced by a real folder, no .old-<pid> left."""
    target = tmp_path / "real"
    target.mkdir()
    link = tmp_path / "out"
    link.symlink_to(target)
    assert run_guarded(app, ["fit-bound", str(ident), "--no-plots", "--out", str(link), "--overwrite"]) == 2
    _refused(capsys, "symbolic link", str(link))
    assert link.is_symlink() and list(target.iterdir()) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ident", "out", "real"]


def test_link_in_a_parent_is_fine(runs, tmp_path, ident):
    """A link above the output (e.g. /home -> /data/home) is not the output itself: accepted."""
    (tmp_path / "real").mkdir()
    (tmp_path / "via").symlink_to(tmp_path / "real")
    assert run_guarded(app, ["fit-bound", str(ident), "--no-plots", "--out", str(tmp_path / "via" / "fb")]) == 0
    assert (tmp_path / "real" / "fb" / "bcfe.toml").is_file()


@pytest.mark.parametrize("out", [".", "..", "./"])
def test_current_folder_as_out_is_refused_before_work(out, runs, tmp_path, ident, monkeypatch, capsys):
    """`--out .` (also in an empty folder) is refused before the work, not after it."""
    here = tmp_path / "empty" / "here"
    here.mkdir(parents=True)
    monkeypatch.chdir(here)
    assert run_guarded(app, ["fit-bound", str(ident), "--no-plots", "--out", out]) == 2
    _refused(capsys, "current folder")
    assert here.is_dir() and list(here.iterdir()) == []


def test_plant_demo_plot_onto_a_dangling_link_is_refused_before_simulating(tmp_path, capsys):
    link = tmp_path / "demo.png"
    link.symlink_to(tmp_path / "nowhere" / "x.png")
    assert run_guarded(app, ["plant-demo", "--seconds", "600", "--plot", str(link)]) == 2
    _refused(capsys, "--plot", "symbolic link")


def test_write_failure_is_one_line_and_leaves_nothing(runs, tmp_path, ident, monkeypatch, capsys):
    """A write that the system refuses (ulimit -f: EFBIG; disk full: ENOSPC) is one line, exit 2,
    and no temporary folder is left."""
    import errno

    from bcfe_tools.config import controller_file

    def full(*a, **k):
        raise OSError(errno.EFBIG, os.strerror(errno.EFBIG), str(tmp_path / "x" / ".bcfe.toml.tmp"))

    monkeypatch.setattr(controller_file, "save_config", full)
    import bcfe_tools.bounds.pipeline as pipeline

    monkeypatch.setattr(pipeline, "save_config", full)
    out = tmp_path / "fb"
    assert run_guarded(app, ["fit-bound", str(ident), "--no-plots", "--out", str(out)]) == 2
    _refused(capsys, str(out), "File too large")
    assert not out.exists() and not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_marker_records_hashes_and_fit_bound_refuses_an_edited_identification(runs, tmp_path, ident, capsys):
    """fit-bound takes the bound from residuals.parquet and the feed-forward from
    identification.json: when one was changed since identify wrote both, it is refused."""
    write_marker(ident, "identify")  # as `bcfe identify` writes it: with hashes
    doc = json.loads((ident / MARKER).read_text())
    assert set(doc["sha256"]) == {"identification.json", "residuals.parquet"}
    ij = ident / "identification.json"
    d = json.loads(ij.read_text())
    d["joints"]["joint0"]["static"]["Fc"] = 30.0
    ij.write_text(json.dumps(d))
    assert run_guarded(app, ["fit-bound", str(ident), "--no-plots", "--out", str(tmp_path / "fb")]) == 2
    _refused(capsys, "identification.json", "changed since")


def test_holdout_of_the_same_residuals_is_refused(runs, tmp_path, ident, capsys):
    """--holdout X with X the identification itself, or a copy of it, is not held-out."""
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(ident, copy)
    for h in (ident, copy):
        assert run_guarded(app, ["fit-bound", str(ident), "--no-plots", "--out", str(tmp_path / "fb"),
                                 "--holdout", str(h)]) == 2
        _refused(capsys, "--holdout", "in-sample")


def test_bundled_names_do_not_reach_outside_the_data_folder(runs, tmp_path, capsys):
    """`"robot": "../../../../elsewhere/evil"` must not load elsewhere/evil_default.toml."""
    from bcfe_tools.config import default_config_path
    from bcfe_tools.config.controller_file import load_config
    from bcfe_tools.paths import data_dir, plant_profile_file, robot_file

    evil = tmp_path / "elsewhere"
    evil.mkdir()
    src = default_config_path("indy7")
    (evil / "evil_default.toml").write_text(src.read_text().replace("robot = \"indy7\"", "robot = \"indy7\""))
    rel = os.path.relpath(evil / "evil", data_dir() / "configs")
    assert (data_dir() / "configs" / f"{rel}_default.toml").resolve() == (evil / "evil_default.toml").resolve()
    with pytest.raises(Exception, match="no bundled default config"):
        default_config_path(rel)
    assert not plant_profile_file(rel).exists()
    assert not robot_file(rel).exists()
    ident = write_identify_folder(tmp_path / "ident", robot=rel)
    assert run_guarded(app, ["fit-bound", str(ident), "--no-plots", "--out", str(tmp_path / "fb")]) == 2
    err = _refused(capsys)
    assert "evil_default" not in err or "no bundled" in err
    assert load_config(src).robot == "indy7"


def test_file_size_limit_is_one_line_in_a_real_process(tmp_path):
    """`ulimit -f` (EFBIG on the first large write) gave an OSError traceback."""
    import subprocess
    import sys

    ident = write_identify_folder(tmp_path / "ident", joints=("joint0",))
    out = tmp_path / "fb"
    code = (f"import resource, sys; resource.setrlimit(resource.RLIMIT_FSIZE, (2048, 2048)); "
            f"from bcfe_cli._common import run_guarded; from bcfe_cli.main import app; "
            f"sys.exit(run_guarded(app, ['fit-bound', {str(ident)!r}, '--out', {str(out)!r}]))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                       env={**os.environ, "BCFE_RUNS": str(tmp_path / "runs"), "COLUMNS": "200"})
    err = " ".join(r.stderr.split())
    assert r.returncode in (1, 2) and "Traceback" not in r.stderr and err.startswith("error:"), r.stderr
    assert "File too large" in err
    assert not out.exists() and not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
