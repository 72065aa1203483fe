"""Type and value checks for TOML-parsed config values; each failure is a ConfigError
naming the file and the dotted key, and saying what was expected."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from bcfe_tools.errors import ConfigError


class Where:
    """The file a config came from, for messages: ``<file>: key 'nric.K': ...``."""

    def __init__(self, source: str | Path | None) -> None:
        self.source = str(source) if source is not None else "<config>"

    def fail(self, key: str, msg: str) -> ConfigError:
        return ConfigError(f"{self.source}: key '{key}': {msg}")


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))


def _describe(v: Any) -> str:
    if isinstance(v, bool):
        return f"boolean {v!r}"
    if isinstance(v, str):
        return f"string {v!r}"
    if isinstance(v, dict):
        return "a table"
    if isinstance(v, (list, tuple)):
        return f"an array of {len(v)}"
    return f"{type(v).__name__} {v!r}"


def table(w: Where, key: str, v: Any) -> dict:
    """A TOML table (dict)."""
    if not isinstance(v, dict):
        raise w.fail(key, f"expected a table ([{key}]), got {_describe(v)}")
    return v


def check_keys(w: Where, prefix: str, d: dict, required: tuple[str, ...], optional: tuple[str, ...] = ()) -> None:
    """Every key of ``d`` known, every required key present."""
    known = required + optional
    for k in d:
        if k not in known:
            name = f"{prefix}.{k}" if prefix else k
            raise w.fail(name, f"unknown key (expected one of: {', '.join(known)})")
    for k in required:
        if k not in d:
            name = f"{prefix}.{k}" if prefix else k
            raise w.fail(name, "missing (required)")


def number(w: Where, key: str, v: Any, *, low: float | None = None, strict: bool = False) -> float:
    """A finite number; ``≥ low`` (``> low`` when ``strict``)."""
    if not _is_number(v):
        raise w.fail(key, f"expected a number, got {_describe(v)}")
    x = float(v)
    if not math.isfinite(x):
        raise w.fail(key, f"expected a finite number, got {x}")
    if low is not None and (x <= low if strict else x < low):
        rel = ">" if strict else "≥"
        what = "negative" if (low == 0 and x < 0) else "out of range"
        raise w.fail(key, f"{what} value {x} (expected {rel} {low:g})")
    return x


def vector(w: Where, key: str, v: Any, n: int | None, *, low: float | None = None, strict: bool = False,
           what: str = "") -> np.ndarray:
    """A list of finite numbers, of length ``n`` when given, each ``≥ low`` (``> low``)."""
    if not isinstance(v, (list, tuple, np.ndarray)):
        raise w.fail(key, f"expected an array of {n if n is not None else ''} numbers{what}, got {_describe(v)}".replace("of  ", "of "))
    if n is not None and len(v) != n:
        raise w.fail(key, f"wrong length {len(v)} (expected {n} values{what})")
    if len(v) == 0:
        raise w.fail(key, "empty array (expected at least one value)")
    out = np.empty(len(v))
    for i, x in enumerate(v):
        out[i] = number(w, f"{key}[{i}]", x, low=low, strict=strict)
    out.setflags(write=False)
    return out


def string(w: Where, key: str, v: Any, choices: tuple[str, ...] | None = None) -> str:
    """A string (one of ``choices`` when given)."""
    if not isinstance(v, str):
        raise w.fail(key, f"expected a string, got {_describe(v)}")
    if choices is not None and v not in choices:
        raise w.fail(key, f"unknown value {v!r} (expected one of: {', '.join(choices)})")
    return v


def integer(w: Where, key: str, v: Any) -> int:
    """An integer (not a boolean, not a float)."""
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise w.fail(key, f"expected an integer, got {_describe(v)}")
    return int(v)
