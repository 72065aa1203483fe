"""Pareto front of two objectives to minimise, its knee, and the choice for a requirement.

Points are (tracking, force) pairs — tracking RMS error [m] and peak plate force [N] — at
their medians over seeds. A point is on the front when no other point is at least as good in
both and better in one.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from bcfe_tools.errors import RunError


def front_mask(points: np.ndarray) -> np.ndarray:
    """(k, 2) objectives to minimise -> (k,) bool, True for the non-dominated points
    (of exact duplicates only the first is kept on the front)."""
    P = np.asarray(points, dtype=float)
    k = len(P)
    keep = np.ones(k, dtype=bool)
    for i in range(k):
        better_eq = np.all(P <= P[i], axis=1)
        strictly = np.any(P < P[i], axis=1)
        dup = np.all(P == P[i], axis=1) & (np.arange(k) < i)
        if np.any(better_eq & strictly) or np.any(dup):
            keep[i] = False
    return keep


def _normalise(P: np.ndarray, ref: np.ndarray) -> np.ndarray:
    lo, hi = ref.min(axis=0), ref.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    return (P - lo) / span


def knee_index(points: np.ndarray, mask: np.ndarray) -> int:
    """Index of the knee of the front ``points[mask]``: objectives scaled to [0, 1] over the
    front, the point farthest below the chord joining the front's two ends (with 1–2 front
    points: the one with the smallest sum of scaled objectives)."""
    idx = np.flatnonzero(mask)
    F = _normalise(np.asarray(points, dtype=float)[idx], np.asarray(points, dtype=float)[idx])
    if len(idx) <= 2:
        return int(idx[np.argmin(F.sum(axis=1))])
    a, b = F[np.argmin(F[:, 0])], F[np.argmax(F[:, 0])]
    d = b - a
    # signed distance to the chord, negative on the utopia (origin) side
    dist = (d[0] * (F[:, 1] - a[1]) - d[1] * (F[:, 0] - a[0])) / np.hypot(*d)
    return int(idx[np.argmax(-dist)])


class Domination(NamedTuple):
    """The front point that dominates a point, nearest in scaled objectives, and by how much
    (d_tracking [m], d_force [N]; both ≥ 0, what the point gives away)."""

    by: int
    d_tracking: float
    d_force: float


def dominated_by(points: np.ndarray, mask: np.ndarray, i: int) -> Domination | None:
    """None when point ``i`` is on the front, else its nearest dominating front point."""
    P = np.asarray(points, dtype=float)
    if mask[i]:
        return None
    cand = [j for j in np.flatnonzero(mask) if np.all(P[j] <= P[i])]
    if not cand:  # a duplicate of a front point
        cand = [j for j in np.flatnonzero(mask) if np.all(P[j] == P[i])]
    F = _normalise(P, P[mask])
    j = min(cand, key=lambda j: float(np.linalg.norm(F[j] - F[i])))
    return Domination(int(j), float(P[i, 0] - P[j, 0]), float(P[i, 1] - P[j, 1]))


class Choice(NamedTuple):
    """The chosen point's index and the reason, in words."""

    index: int
    reason: str


def choose(points: np.ndarray, upper: np.ndarray, mask: np.ndarray, names: list[str], choosable: np.ndarray,
           max_force: float | None = None, max_tracking: float | None = None) -> Choice:
    """Choose a front point for a requirement.

    ``points`` (k, 2) medians (tracking [m], force [N]); ``upper`` (k, 2) the upper ends of
    their intervals (a requirement must hold there); ``choosable`` (k,) bool (nric is not).
    max_force [N]: best tracking whose force ≤ max_force; max_tracking [m]: lowest force whose
    tracking ≤ max_tracking; both: the knee of the front of the points meeting both; neither:
    the knee. RunError when no candidate meets the requirement.
    """
    P, U = np.asarray(points, dtype=float), np.asarray(upper, dtype=float)
    ok = np.asarray(choosable, dtype=bool).copy()
    if max_force is not None:
        ok &= U[:, 1] <= max_force
    if max_tracking is not None:
        ok &= U[:, 0] <= max_tracking
    if not ok.any():
        want = " and ".join(s for s in (None if max_force is None else f"peak plate force <= {max_force:g} N",
                                        None if max_tracking is None else
                                        f"tracking RMS error <= {max_tracking * 1e3:g} mm") if s)
        c = np.flatnonzero(choosable)
        best_f, best_t = c[np.argmin(U[c, 1])], c[np.argmin(U[c, 0])]
        raise RunError(f"no candidate meets {want} (upper end of its interval over seeds); the lowest force is "
                       f"{names[best_f]}: {U[best_f, 1]:.1f} N, the best tracking {names[best_t]}: "
                       f"{U[best_t, 0] * 1e3:.3f} mm")
    sub = np.flatnonzero(ok)
    fm = front_mask(P[sub])
    if max_force is not None and max_tracking is None:
        i = int(sub[fm][np.argmin(P[sub[fm], 0])])
        return Choice(i, f"best tracking ({P[i, 0] * 1e3:.3f} mm) among the candidates whose peak plate force "
                         f"stays <= {max_force:g} N ({U[i, 1]:.1f} N at the top of its interval)")
    if max_tracking is not None and max_force is None:
        i = int(sub[fm][np.argmin(P[sub[fm], 1])])
        return Choice(i, f"lowest peak plate force ({P[i, 1]:.1f} N) among the candidates whose tracking RMS error "
                         f"stays <= {max_tracking * 1e3:g} mm ({U[i, 0] * 1e3:.3f} mm at the top of its interval)")
    i = int(sub[knee_index(P[sub], fm)])
    what = "the candidates meeting both requirements" if max_force is not None else "all candidates"
    return Choice(i, f"knee of the front of {what}: the point farthest below the line joining the front's ends, "
                     "with both objectives scaled to [0, 1] over the front")
