"""Run folders: ``runs/<stamp>/<stage>/`` where stage is identify, fit-bound or run.

Each command writes into a temporary sibling folder and renames it into place only on
success (:func:`staged_output`), so a failed or interrupted command leaves nothing
half-written. The next command finds the previous stage's newest output by default
(:func:`latest_stage`), so ``identify → fit-bound → run`` chain without arguments.
"""
from __future__ import annotations

import contextlib
import datetime as _dt
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from bcfe_tools.errors import RunError

STAGES = ("identify", "fit-bound", "run")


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
        before = {"identify": "bcfe identify", "fit-bound": "bcfe fit-bound", "run": "bcfe run"}[stage]
        raise RunError(f"{base}: no '{stage}' output found; run `{before}` first or pass the folder explicitly")
    return found[-1]


def default_out(stage: str, after: Path | None = None, root: str | os.PathLike | None = None) -> Path:
    """Output folder for ``stage``: beside ``after`` (the input stage's folder) when that is a
    run folder, else a new ``runs/<stamp>/<stage>``."""
    if after is not None and after.parent.parent.resolve() == runs_root(root).resolve():
        return after.parent / stage
    return runs_root(root) / new_stamp() / stage


@contextlib.contextmanager
def staged_output(out: str | os.PathLike, overwrite: bool = True) -> Iterator[Path]:
    """Yield a temporary folder beside ``out``; on success move it to ``out``.

    On any exception the temporary folder is removed and ``out`` is left as it was.
    """
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=out.parent))
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it 0700; the result is an ordinary folder
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        with contextlib.suppress(OSError):  # drop a run folder we created and left empty
            if not any(out.parent.iterdir()):
                out.parent.rmdir()
        raise
    if out.exists():
        if not overwrite:
            shutil.rmtree(tmp, ignore_errors=True)
            raise RunError(f"{out}: already exists")
        shutil.rmtree(out)
    os.replace(tmp, out)
