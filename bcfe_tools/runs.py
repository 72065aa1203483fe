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
import hashlib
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
_MARKER_BYTES = 1024 * 1024  # [bytes] a marker lists file names; anything larger is not bcfe's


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


def _marker(folder: Path, name: str = MARKER) -> dict | None:
    """The marker ``name`` of ``folder`` as written by bcfe, or None (missing, unreadable,
    oversized, too deep, or not of bcfe's shape)."""
    from bcfe_tools.reading import load_json

    if not (folder / name).is_file():
        return None
    try:
        doc = load_json(folder / name, RunError, "a bcfe output marker", max_bytes=_MARKER_BYTES, max_depth=2)
    except RunError:
        return None
    return doc if isinstance(doc, dict) else None


def output_stage(folder: Path) -> str | None:
    """The stage whose bcfe output ``folder`` is, as its :data:`MARKER` proves, or None.

    Only the marker counts: a folder of files whose names look like an output (``metrics.json``,
    ``bcfe.toml``) but without bcfe's marker is not bcfe's, and is never replaced."""
    doc = _marker(folder)
    if doc is None:
        return None
    stage, entries = doc.get("stage"), doc.get("entries")
    if stage not in STAGES or not isinstance(entries, list) or not all(isinstance(e, str) for e in entries):
        return None
    return stage


def _foreign_entries(folder: Path) -> list[str]:
    """Entries of a marked output folder that bcfe did not write (added by someone else)."""
    doc = _marker(folder) or {}
    written = set(doc.get("entries", []))
    return sorted(p.name for p in folder.iterdir() if p.name != MARKER and p.name not in written)


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def write_marker(folder: Path, stage: str | None, hashes: bool = True) -> None:
    """Write ``folder``'s :data:`MARKER`: the stage, every entry in it, and (``hashes``) the
    sha256 of each file at its top level, so a later stage can tell an input changed since."""
    entries = sorted(p.name for p in folder.iterdir() if p.name not in (MARKER, TMP_MARKER))
    doc = {"stage": stage, "entries": entries}
    if hashes:
        doc["sha256"] = {e: _sha256(folder / e) for e in entries if (folder / e).is_file()}
    (folder / MARKER).write_text(json.dumps(doc) + "\n")


def changed_inputs(folder: Path, names: tuple[str, ...]) -> list[str] | None:
    """Which of ``names`` in a bcfe output ``folder`` differ from what bcfe wrote there (its
    marker's sha256), or None when the folder has no marker with hashes (not verifiable)."""
    doc = _marker(folder)
    sha = doc.get("sha256") if doc is not None else None
    if not isinstance(sha, dict):
        return None
    return [n for n in names if n in sha and (folder / n).is_file() and _sha256(folder / n) != sha[n]]


def _existing_ancestor(path: Path) -> Path:
    """The nearest ancestor of ``path`` (itself included) that exists or is a link."""
    a = path
    while not (a.exists() or a.is_symlink()) and a != a.parent:
        a = a.parent
    return a


def check_target(path: str | os.PathLike, option: str = "--out") -> Path:
    """The checks every output path goes through, before any work → the path, absolute.

    RunError naming ``option`` and the path when it is a symbolic link (dangling or not: bcfe
    would replace the link, not write where it points), is the current folder or one of its
    ancestors (``--out .``: bcfe would move the folder the shell is in), lies under a file or
    a dangling link, or cannot be written (tried by creating a probe folder, so it also holds
    for root and read-only mounts). What the path may already hold is the caller's rule.
    """
    raw = Path(path).expanduser()
    out = Path(os.path.abspath(raw))
    if raw.is_symlink():
        target = os.readlink(raw)
        state = "a dangling symbolic link" if not raw.exists() else "a symbolic link"
        raise RunError(f"{option} {raw}: is {state} (to {target}); bcfe writes a real folder or file and does not "
                       "replace links: give the link's target itself, or a new name")
    cwd = Path.cwd()
    if out == cwd or out in cwd.parents:
        raise RunError(f"{option} {raw}: is the current folder{' or contains it' if out != cwd else ''}; "
                       "name a new folder for the output, e.g. ./results")
    base = _existing_ancestor(out.parent)
    if base.is_symlink() and not base.exists():
        raise RunError(f"{option} {raw}: cannot create it, {base} is a dangling symbolic link")
    if not base.is_dir():
        raise RunError(f"{option} {raw}: cannot create it, {base} is a file")
    try:  # os.access is no answer for root or read-only mounts: try it
        probe = tempfile.mkdtemp(prefix=".bcfe-probe-", dir=base)
        os.rmdir(probe)
    except OSError as exc:
        raise RunError(f"{option} {raw}: cannot write there ({base}: {exc.strerror or exc})") from None
    return out


def check_output(out: str | os.PathLike, stage: str | None = None, overwrite: bool = False,
                 option: str = "--out") -> Path:
    """Check, before any work, that ``out`` can receive ``stage``'s output; → ``out`` as a Path.

    Raises RunError (naming the path and what to do) when :func:`check_target` refuses it,
    or it is a file, or a non-empty folder that is not a previous output of the same stage as
    its marker proves; a previous output of the same stage needs ``overwrite``, and even then
    is refused when someone added files to it. bcfe never deletes what it did not write: a
    folder without bcfe's marker is refused whatever the flags.
    """
    shown = Path(out).expanduser()
    check_target(shown, option)
    out = shown
    what = f"`bcfe {stage}`" if stage else "bcfe"
    if out.exists():
        if not out.is_dir():
            raise RunError(f"{option} {out}: is a file, not a folder; choose a new folder for the output")
        if any(out.iterdir()):
            kind = output_stage(out)
            if kind is None:
                raise RunError(f"{option} {out}: folder exists and holds files bcfe did not write (no {MARKER} "
                               "marker); bcfe never deletes or replaces them, whatever the flags: choose a new or "
                               "empty folder")
            if stage is not None and kind != stage:
                raise RunError(f"{option} {out}: holds a `bcfe {kind}` output, not a {what} output; "
                               "choose another folder")
            extra = _foreign_entries(out)
            if extra:
                raise RunError(f"{option} {out}: holds files bcfe did not write ({', '.join(extra)}); bcfe does not "
                               "replace it: choose another folder")
            if not overwrite:
                raise RunError(f"{option} {out}: holds a previous {what} output; pass --overwrite to replace it, "
                               "or choose another folder")
    return out


def check_folder(path: str | os.PathLike, option: str) -> Path:
    """Check, before any work, a folder bcfe writes files into without replacing it (tune's
    ``--cache-dir``, init-robot's ``--out``) → the path. An existing folder (also through a
    link: nothing is replaced) must be writable; otherwise :func:`check_target`'s rules."""
    path = Path(path).expanduser()
    if path.is_dir():
        try:
            probe = tempfile.mkdtemp(prefix=".bcfe-probe-", dir=path)
            os.rmdir(probe)
        except OSError as exc:
            raise RunError(f"{option} {path}: cannot write there ({exc.strerror or exc})") from None
        return path
    if path.exists():
        raise RunError(f"{option} {path}: is a file, not a folder")
    check_target(path, option)
    return path


def check_file_output(path: str | os.PathLike, overwrite: bool = False, option: str = "--plot") -> Path:
    """Check, before any work, that a single output file (a figure) can be written at ``path``.

    RunError when :func:`check_target` refuses it, it is a folder, or an existing file and
    ``overwrite`` is not set.
    """
    path = Path(path).expanduser()
    if path.is_dir() and not path.is_symlink():
        raise RunError(f"{option} {path}: is a folder; name the file to write, e.g. {path / 'demo.png'}")
    check_target(path, option)
    if path.exists() and not overwrite:
        raise RunError(f"{option} {path}: already exists; pass --overwrite to replace it, or choose another name")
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
        (tmp / TMP_MARKER).unlink()
        write_marker(tmp, stage)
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
    except BaseException as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        for p in created:  # drop the folders we created for this output, if still empty
            with contextlib.suppress(OSError):
                p.rmdir()
        if isinstance(exc, OSError):  # disk full, a file size limit (ulimit -f), a permission changed
            where = f"{exc.filename}: " if exc.filename else ""
            raise RunError(f"{out}: could not write the output ({where}{exc.strerror or exc}); "
                           "nothing was written") from None
        raise
