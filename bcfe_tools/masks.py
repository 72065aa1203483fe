"""Runs of True in boolean masks (segments, contact intervals, contiguous residual runs)."""
from __future__ import annotations

import numpy as np


def true_runs(mask) -> list[tuple[int, int]]:
    """[start, stop) index pairs of the maximal runs of True in a 1-D boolean array, in order."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]]).astype(np.int8)
    d = np.diff(m)
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)))
