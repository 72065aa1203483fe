"""Run folders: ``runs/<stamp>/<stage>/`` where stage is identify, fit-bound, run, tune or export.

Each command writes into a temporary sibling folder and renames it into place only on
success (:func:`staged_output`), so a failed or interrupted command leaves nothing
half-written. The next command finds the previous stage's newest output by default
(:func:`latest_stage`), so ``identify → fit-bound → run`` chain without arguments.

Nothing bcfe did not write is ever deleted (docs/reliability.md): :func:`check_output`
refuses, before any work, an output path that is a file, lies under a file, cannot be
written, or is a non-empty folder other than a previous output of the same stage — and
that one is replaced only with ``overwrite``. Every output folder holds a marker
(:data:`MARKER`) naming its stage and the entries bcfe wrote. Temporary folders left by a
killed command (SIGKILL) are removed by the next command that writes (:func:`clean_stale`).
"""
from __future__ import annotations

import contextlib
import datetime as _dt
import fnmatch
import json
import os
import shutil
import socket
import tempfile
from collections.abc import Iterator
from pathlib import Path

from bcfe_tools.errors import RunError

STAGES = ("identify", "fit-bound", "run", "tune", "export")
MARKER = ".bcfe-output.json"  # in every output folder: {"stage": ..., "entries": [...]}
TMP_MARKER = ".bcfe-tmp.json"  # in every temporary folder: {"pid": ..., "host": ...}
# What each stage wrote before the marker existed: a folder holding the first entry and only
# entries matching these patterns is recognised as that stage's output.
_LEGACY = {"identify": ("identification.json", "log.parquet", "residuals.parquet", "friction.png", "explain.png"),
           "fit-bound": ("bcfe.toml", "bounds.json", "bound_*.png"),
           "run": ("metrics.json", "metrics.md", "fig*.png", "traces")}


def runs_root(root: str | os.PathLike | None = None) -> Path:
    """The folder holding run folders: ``root``, else ``$BCFE_RUNS``, else ``./runs``."""
    return Path(root if root is not None else os.environ.get("BCFE_RUNS", "runs"))


def new_stamp() -> str:
    """A sortable timestamp for a new run folder, e.g. ``20261214-235959-123``."""
    now = _dt.datetime.now()
    return now.strftime("%Y%m%d-%H%M%S-") + f"{now.microsecond // 1000:03d}"


def latest_stage(stage: str, root: str | os.PathLike | None = None, required_file: str | None = None) -> Path:
    """Newest ``runs/<stamp>/<stage>/`` (that holds ``required_file`` if given).

    Raises RunError saying which command to run first when there is none.
    """
    base = runs_root(root)
    found = sorted(p for p in base.glob(f"*/{stage}") if p.is_dir() and
                   (required_file is None or (p / required_file).is_file()))
    if not found:
        before = f"bcfe {stage}"
        raise RunError(f"{base}: no '{stage}' output found; run `{before}` first or pass the folder explicitly")
    return found[-1]


def default_out(stage: str, after: Path | None = None, root: str | os.PathLike | None = None,
                overwrite: bool = False) -> Path:
    """Output folder for ``stage``: beside ``after`` (the input stage's folder) when that is a
    run folder and holds no ``stage`` output yet (or ``overwrite``), else a new
    ``runs/<stamp>/<stage>`` — a default output never replaces an earlier one unasked."""
    if after is not None and after.parent.parent.resolve() == runs_root(root).resolve():
        beside = after.parent / stage
        if overwrite or not beside.exists():
            return beside
    return runs_root(root) / new_stamp() / stage


def output_stage(folder: Path) -> str | None:
    """The stage whose bcfe output ``folder`` is (marker, else the pre-marker file set), or None."""
    marker = folder / MARKER
    if marker.is_file():
        try:
            stage = json.loads(marker.read_text()).get("stage")
        except (OSError, ValueError, AttributeError):
            return None
        return stage if stage in STAGES else None
    names = [p.name for p in folder.iterdir()]
    for stage, patterns in _LEGACY.items():
        if patterns[0] in names and all(any(fnmatch.fnmatch(n, pat) for pat in patterns) for n in names):
            return stage
    return None


def _foreign_entries(folder: Path) -> list[str]:
    """Entries of a marked output folder that bcfe did not write (added by someone else)."""
    try:
        written = set(json.loads((folder / MARKER).read_text()).get("entries", []))
    except (OSError, ValueError, AttributeError):
        return []
    return sorted(p.name for p in folder.iterdir() if p.name != MARKER and p.name not in written)


def _existing_ancestor(path: Path) -> Path:
    a = path.absolute()
    while not a.exists() and a != a.parent:
        a = a.parent
    return a


def check_output(out: str | os.PathLike, stage: str | None = None, overwrite: bool = False) -> Path:
    """Check, before any work, that ``out`` can receive ``stage``'s output; → ``out`` as a Path.

    Raises RunError (naming the path and what to do) when ``out`` is a file, lies under a
    file, cannot be written, or is a non-empty folder that is not a previous output of the
    same stage; a previous output of the same stage needs ``overwrite``, and even then is
    refused when someone added files to it (bcfe never deletes what it did not write).
    """
    out = Path(out).expanduser()
    what = f"`bcfe {stage}`" if stage else "bcfe"
    base = _existing_ancestor(out.parent)
    if not base.is_dir():
        raise RunError(f"{out}: cannot create the output folder, {base} is a file")
    if out.exists() or out.is_symlink():
        if not out.is_dir():
            raise RunError(f"{out}: is a file, not a folder; choose a new folder for the output")
        if any(out.iterdir()):
            kind = output_stage(out)
            if kind is None:
                raise RunError(f"{out}: folder exists and holds files bcfe did not write; bcfe never deletes "
                               "them: choose a new or empty folder")
            if stage is not None and kind != stage:
                raise RunError(f"{out}: holds a `bcfe {kind}` output, not a {what} output; choose another folder")
            if not overwrite:
                raise RunError(f"{out}: holds a previous {what} output; pass --overwrite to replace it, "
                               "or choose another folder")
            extra = _foreign_entries(out)
            if extra:
                raise RunError(f"{out}: holds files bcfe did not write ({', '.join(extra)}); move them away "
                               "before --overwrite replaces this output")
    try:  # os.access is no answer for root or read-only mounts: try it
        probe = tempfile.mkdtemp(prefix=".bcfe-probe-", dir=base)
        os.rmdir(probe)
    except OSError as exc:
        raise RunError(f"{out}: cannot write there ({base}: {exc.strerror or exc})") from None
    return out


def check_file_output(path: str | os.PathLike, overwrite: bool = False) -> Path:
    """Check, before any work, that a single output file (a figure) can be written at ``path``.

    RunError when ``path`` is a folder, lies under a file, cannot be written, or is an
    existing file and ``overwrite`` is not set.
    """
    path = Path(path).expanduser()
    base = _existing_ancestor(path.parent)
    if not base.is_dir():
        raise RunError(f"{path}: cannot create it, {base} is a file")
    if path.is_dir():
        raise RunError(f"{path}: is a folder; name the file to write, e.g. {path / 'demo.png'}")
    if path.exists() and not overwrite:
        raise RunError(f"{path}: already exists; pass --overwrite to replace it, or choose another name")
    try:
        probe = tempfile.mkdtemp(prefix=".bcfe-probe-", dir=base)
        os.rmdir(probe)
    except OSError as exc:
        raise RunError(f"{path}: cannot write there ({base}: {exc.strerror or exc})") from None
    return path


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, ValueError):
        return True
    return True


def clean_stale(folders) -> list[Path]:
    """Remove temporary output folders left in ``folders`` (and in their run-folder children)
    by a bcfe process on this host that no longer runs (SIGKILL, power loss) → removed paths.

    Only folders holding :data:`TMP_MARKER` with a dead pid are removed; a run folder left
    empty by that is removed too.
    """
    removed, host = [], socket.gethostname()
    for folder in folders:
        folder = Path(folder)
        if not folder.is_dir():
            continue
        for tmp in [*folder.glob(".*.tmp-*"), *folder.glob("*/.*.tmp-*")]:
            try:
                info = json.loads((tmp / TMP_MARKER).read_text())
                pid, its_host = int(info["pid"]), info["host"]
            except (OSError, ValueError, KeyError, TypeError):
                continue
            if its_host != host or _pid_alive(pid):
                continue
            shutil.rmtree(tmp, ignore_errors=True)
            removed.append(tmp)
            parent = tmp.parent
            if parent != folder and parent.parent == folder:
                with contextlib.suppress(OSError):  # a run folder holding nothing else
                    parent.rmdir()
    return removed


@contextlib.contextmanager
def staged_output(out: str | os.PathLike, stage: str | None = None, overwrite: bool = False,
                  root: str | os.PathLike | None = None) -> Iterator[Path]:
    """Yield a temporary folder beside ``out``; on success move it to ``out``.

    ``out`` is checked first (:func:`check_output`; pass --overwrite through ``overwrite``)
    and stale temporary folders beside it and under the runs root are removed
    (:func:`clean_stale`). On success the folder gets the :data:`MARKER` naming ``stage``; a
    previous output is replaced only after the new one is complete. On any exception the
    temporary folder is removed and ``out`` is left as it was.
    """
    out = check_output(out, stage, overwrite)
    clean_stale({out.parent.absolute(), runs_root(root).absolute()})
    created = [p for p in (out.parent, *out.parent.parents) if not p.exists()]
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=out.parent))
    (tmp / TMP_MARKER).write_text(json.dumps({"pid": os.getpid(), "host": socket.gethostname()}))
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it 0700; the result is an ordinary folder
    try:
        yield tmp
        entries = sorted(p.name for p in tmp.iterdir() if p.name != TMP_MARKER)
        (tmp / MARKER).write_text(json.dumps({"stage": stage, "entries": entries}) + "\n")
        (tmp / TMP_MARKER).unlink()
        old = None
        if out.exists():
            check_output(out, stage, overwrite)  # someone may have written there meanwhile
            old = out.parent / f".{out.name}.old-{os.getpid()}"
            os.replace(out, old)
        try:
            os.replace(tmp, out)
        except OSError:
            if old is not None:
                os.replace(old, out)
            raise
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        for p in created:  # drop the folders we created for this output, if still empty
            with contextlib.suppress(OSError):
                p.rmdir()
        raise
