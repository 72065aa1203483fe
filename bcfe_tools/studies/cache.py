"""Finished runs on disk, so a study re-run reuses them and an interrupted one resumes.

A run's key is the sha256 of (config hash, mode, scenario, seed, variation, scenario options,
plant profile, probe or not, code version); its result is one JSON file ``<root>/<key[:2]>/<key>.json``,
written to a temporary name and renamed when complete, as soon as the run finishes — so an
interruption loses at most the runs still in flight, and a half-written file is never read.
The code version is bcfe's version plus a hash of every ``bcfe_tools`` source file a run
executes: every module except the study's own bookkeeping (:data:`NOT_IN_A_RUN`: candidates,
refinement, front, choice, cache, figure, report, the study loop and its settings, parsing,
evaluation and writing, none of which is imported by
:func:`~bcfe_tools.studies.adapter.run_scenario`; a candidate's config is in the key by its
content). A change to anything a run does starts a fresh cache rather than mixing results
of two programs; a change to how the study picks or reports candidates reuses the runs.
"""
from __future__ import annotations

import functools
import hashlib
import json
import os
from pathlib import Path

from bcfe_tools.studies.adapter import RunTask, config_hash


#: Study modules a run does not execute (relative to ``bcfe_tools``), left out of the code version.
NOT_IN_A_RUN = tuple(f"studies/{m}.py" for m in ("__init__", "cache", "candidates", "evaluation", "figure",
                                                 "front_table", "pareto", "parsing", "refine", "report", "settings",
                                                 "tune", "writing"))


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """``<version>+<sha256 of the bcfe_tools sources a run executes, 12 hex>``."""
    import bcfe_tools

    root = Path(bcfe_tools.__file__).parent
    h = hashlib.sha256()
    for p in sorted(root.rglob("*.py")):
        if p.relative_to(root).as_posix() in NOT_IN_A_RUN:
            continue
        h.update(str(p.relative_to(root)).encode())
        h.update(p.read_bytes())
    try:
        from importlib.metadata import version

        v = version("bcfe")
    except Exception:  # not installed (source tree on sys.path)
        v = "0"
    return f"{v}+{h.hexdigest()[:12]}"


def run_key(task: RunTask) -> str:
    """The cache key of ``task`` (hex sha256)."""
    doc = {"config": config_hash(task.config_toml), "mode": task.mode, "scenario": task.scenario,
           "seed": int(task.seed), "variation": [list(v) for v in task.variation],
           "options": task.options.as_dict(), "profile": task.profile, "probe": task.probe, "code": code_version()}
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()


#: What a cached result of each scenario holds (:func:`~bcfe_tools.studies.adapter.run_scenario`):
#: its ``study_objectives`` keys (a probe run's: ``study_probe_objectives``), of their kind in
#: :data:`~bcfe_tools.studies.objectives.KINDS`,
#: and these: key -> "number" (a number or null: undefined), "count" (an integer ≥ 0), "flag"
#: (a boolean), "numbers" (an array of numbers), "texts" (an array of strings).
_COMMON_KEYS = {"fault_ticks": "count", "peak_abs_tau_a_n_m": "numbers", "warnings": "texts"}


def _is_number(x) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


_KINDS = {"number": lambda x: x is None or _is_number(x),
          "count": lambda x: isinstance(x, int) and not isinstance(x, bool) and x >= 0,
          "flag": lambda x: isinstance(x, bool),
          "numbers": lambda x: isinstance(x, list) and len(x) > 0 and all(_is_number(v) for v in x),
          "texts": lambda x: isinstance(x, list) and all(isinstance(v, str) for v in x)}


def result_problem(doc, scenario: str, probe: bool = False) -> str | None:
    """Why ``doc`` is not a cached result of ``scenario`` (its probe run with ``probe``; the first
    wrong key), or None."""
    if not isinstance(doc, dict):
        return "not a JSON object"
    from bcfe_tools.scenarios.registry import SCENARIOS
    from bcfe_tools.studies.objectives import KINDS

    own = SCENARIOS[scenario].study_measures(probe) if scenario in SCENARIOS else {}
    for key, kind in {**{k: KINDS[k] for k in own}, **_COMMON_KEYS}.items():
        if key not in doc:
            return f"key '{key}' missing"
        if not _KINDS[kind](doc[key]):
            return f"key '{key}' is not {'an integer ≥ 0' if kind == 'count' else 'a ' + kind.rstrip('s')}"
    return None


class RunCache:
    """A folder of finished runs; ``None`` root disables caching (every get misses).

    An entry that cannot be read, is not JSON within :mod:`bcfe_tools.reading`'s bounds, or
    is not of a result's shape (:func:`result_problem`) is discarded — deleted, named in
    :attr:`notes` — and its run is computed again."""

    def __init__(self, root: str | os.PathLike | None):
        self.root = None if root is None else Path(root)
        self.notes: list[str] = []

    def _path(self, key: str) -> Path:
        return self.root / key[:2] / f"{key}.json"

    def get(self, key: str, scenario: str | None = None, probe: bool = False) -> dict | None:
        """The stored result of ``key`` (checked as a result of ``scenario``, or of its probe run,
        when given), or None: missing, or discarded (then it is rerun)."""
        from bcfe_tools.errors import RunError
        from bcfe_tools.reading import load_json

        if self.root is None:
            return None
        p = self._path(key)
        if not p.exists():
            return None
        try:
            doc = load_json(p, RunError, "a tune cache entry", max_bytes=1024 * 1024, max_depth=4)
            problem = result_problem(doc, scenario, probe) if scenario is not None else None
        except RunError as exc:
            problem, doc = str(exc).removeprefix(f"{p}: "), None
        if problem is None:
            return doc
        try:
            p.unlink()
            self.notes.append(f"{p}: discarded a corrupt cache entry ({problem}); its run is computed again")
        except OSError as exc:
            self.notes.append(f"{p}: corrupt cache entry ({problem}) not deleted ({exc.strerror}); its run is "
                              "computed again")
        return None

    def put(self, key: str, result: dict) -> None:
        """Store ``result`` atomically (temporary file, then rename); a write the system refuses
        turns the cache off with a note."""
        if self.root is None:
            return
        p = self._path(key)
        tmp = p.with_name(f".{p.name}.{os.getpid()}.tmp")
        try:
            p.parent.mkdir(parents=True, exist_ok=True)
            tmp.write_text(json.dumps(result))
            os.replace(tmp, p)
        except OSError as exc:  # disk full, a file size limit: the study goes on without storing
            tmp.unlink(missing_ok=True)
            self.notes.append(f"{self.root}: could not store a finished run ({exc.strerror or exc}); the cache is "
                              "off for the rest of this study")
            self.root = None

    def __len__(self) -> int:
        return 0 if self.root is None or not self.root.is_dir() else sum(1 for _ in self.root.glob("*/*.json"))
