"""Strict JSON for every file bcfe writes: a value that is not a finite number (NaN, ±inf:
undefined, e.g. a metric of a diverged run) is written as ``null``, never as the bare
``NaN``/``Infinity`` that Python's json emits and other readers reject."""
from __future__ import annotations

import json
import math
from typing import Any

import numpy as np


def json_safe(o: Any) -> Any:
    """``o`` with numpy values as Python ones, tuples as lists and non-finite floats as None."""
    if isinstance(o, dict):
        return {k: json_safe(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [json_safe(v) for v in o]
    if isinstance(o, np.ndarray):
        return json_safe(o.tolist())
    if isinstance(o, np.generic):
        return json_safe(o.item())
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return o


def dumps(doc: Any, indent: int | None = 2, default=None) -> str:
    """Strict JSON text of ``doc`` (see :func:`json_safe`); ``default`` converts other types."""
    if default is not None:
        doc = json.loads(json.dumps(doc, default=default))  # other types first, NaN kept for json_safe
    return json.dumps(json_safe(doc), indent=indent, allow_nan=False)
