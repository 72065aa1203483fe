"""Reading the text files bcfe is given (TOML, JSON) with bounded size, depth and time.

Every TOML and JSON file bcfe reads — ``bcfe.toml``, plant profiles, ``identification.json``,
the output marker, the tune cache — goes through :func:`load_toml` or :func:`load_json`:

- size: at most :data:`MAX_BYTES` (a file larger than that is refused before it is read,
  which also bounds the parse time: both parsers are linear in the text);
- depth: tables/arrays/objects nested at most :data:`MAX_DEPTH` deep (bcfe's own files
  nest four deep); a deeper one is refused, including one so deep that the parser itself
  would run out of stack (Python's ``RecursionError``);
- text: UTF-8, a leading byte-order mark accepted; JSON's non-standard ``NaN`` and
  ``Infinity`` are refused (bcfe writes ``null`` for an undefined number, :mod:`.jsonio`).

Each failure is one ``error`` (a :class:`~bcfe_tools.errors.BcfeError` subclass) whose
message names the file and what was expected.
"""
from __future__ import annotations

import json
import os
import tomllib
from pathlib import Path
from typing import Any

from bcfe_tools.errors import BcfeError

MAX_BYTES = 32 * 1024 * 1024  # [bytes] largest TOML/JSON file read (bcfe's own are < 1 MB)
MAX_DEPTH = 32  # deepest nesting of tables/arrays accepted (bcfe's own files: 4)


def read_text(path: str | os.PathLike, error: type[BcfeError], what: str, max_bytes: int = MAX_BYTES) -> str:
    """The UTF-8 text of ``path`` (a leading BOM dropped), ``what`` naming the kind of file in
    messages; ``error`` when it is missing, not a file, larger than ``max_bytes`` or not UTF-8."""
    path = Path(path)
    try:
        if not path.is_file():
            raise error(f"{path}: not found (expected {what})")
        size = path.stat().st_size
        if size > max_bytes:
            raise error(f"{path}: {size} bytes, larger than the {max_bytes} bytes accepted for {what}")
        with open(path, "rb") as fh:
            data = fh.read(max_bytes + 1)
    except OSError as exc:
        raise error(f"{path}: cannot read {what}: {exc.strerror or exc}") from None
    if len(data) > max_bytes:  # grew while we looked, or a device
        raise error(f"{path}: larger than the {max_bytes} bytes accepted for {what}")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error(f"{path}: not a UTF-8 text file (byte {exc.start}; expected {what})") from None


def depth(doc: Any) -> int:
    """Nesting depth of a parsed document (a scalar: 0), without recursion."""
    deepest, stack = 0, [(doc, 0)]
    while stack:
        x, d = stack.pop()
        if isinstance(x, dict):
            x = list(x.values())
        elif not isinstance(x, list):
            continue
        d += 1
        deepest = max(deepest, d)
        stack.extend((v, d) for v in x if isinstance(v, dict | list))
    return deepest


def _check_depth(path: Path, doc: Any, error: type[BcfeError], what: str, max_depth: int) -> Any:
    if depth(doc) > max_depth:
        raise error(f"{path}: nested more than {max_depth} levels deep (expected {what})")
    return doc


def _no_constant(name: str):
    raise ValueError(f"bare {name} is not JSON (an undefined number is written as null)")


def load_json(path: str | os.PathLike, error: type[BcfeError], what: str, max_bytes: int = MAX_BYTES,
              max_depth: int = MAX_DEPTH) -> Any:
    """Parse the JSON file ``path`` within the bounds of this module; ``error`` otherwise."""
    path = Path(path)
    text = read_text(path, error, what, max_bytes)
    try:
        doc = json.loads(text, parse_constant=_no_constant)
    except RecursionError:
        raise error(f"{path}: nested too deeply to parse (more than {max_depth} levels; expected {what})") from None
    except ValueError as exc:
        raise error(f"{path}: not valid JSON: {exc} (expected {what})") from None
    return _check_depth(path, doc, error, what, max_depth)


def parse_toml(text: str, path: str | os.PathLike, error: type[BcfeError], what: str,
               max_depth: int = MAX_DEPTH) -> dict:
    """Parse TOML ``text`` (read from ``path``, named in messages) within the depth bound."""
    try:
        doc = tomllib.loads(text)
    except RecursionError:
        raise error(f"{path}: nested too deeply to parse (more than {max_depth} levels; expected {what})") from None
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path}: not valid TOML: {exc}") from None
    return _check_depth(Path(path), doc, error, what, max_depth)


def load_toml(path: str | os.PathLike, error: type[BcfeError], what: str, max_bytes: int = MAX_BYTES,
              max_depth: int = MAX_DEPTH) -> dict:
    """Parse the TOML file ``path`` within the bounds of this module; ``error`` otherwise."""
    return parse_toml(read_text(path, error, what, max_bytes), path, error, what, max_depth)
