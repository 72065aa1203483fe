"""Adaptive refinement: new candidates between a front point and its neighbours, per family.

Each family has parameter axes; a candidate on the front gets, along each axis, the
midpoint to the nearest value below and above it that the family has evaluated on that
axis (its other parameters held), unless the two are closer than the axis's smallest gap. Midpoints are taken in a
coordinate where equal steps mean comparable changes of the bound:

| family | axis | coordinate | smallest gap |
|---|---|---|---|
| alpha | α [N m] | α | 0.5 N m |
| fitted | coverage | −log10(1 − coverage) (0.95 → 1.3, 0.99 → 2, 0.999 → 3) | 0.1 |
| fitted | margin | margin | 0.05 |
| scaled | base scale, wrist scale | log2(scale) | 0.2 (15 %) |

The fit-bound config's own bound is the (1, 1) point of the ``scaled`` family. Only
midpoints are added (the range stays that of ``--n-alpha``, ``--fit-settings`` and the
scales), so refinement sharpens the front where it is, and a front point at the edge of
a range is not extended past it. Pure functions of the table (:mod:`.tune` runs them).
"""
from __future__ import annotations

import math
from collections.abc import Callable

#: Smallest gaps, in each axis's coordinate (see the module table).
MIN_ALPHA_GAP = 0.5
MIN_COVERAGE_GAP = 0.1
MIN_MARGIN_GAP = 0.05
MIN_LOG2_SCALE_GAP = 0.2


def _same(a: float) -> float:
    return a


def _tail(c: float) -> float:
    return -math.log10(1.0 - c)


def _untail(u: float) -> float:
    return 1.0 - 10.0 ** (-u)


def _pow2(u: float) -> float:
    return 2.0 ** u


def midpoints(values, x: float, min_gap: float, to: Callable[[float], float] = _same,
              back: Callable[[float], float] = _same, digits: int = 3) -> list[float]:
    """The midpoints, in the coordinate ``to``, between ``x`` and its nearest neighbours
    below and above among ``values`` that are more than ``min_gap`` away (rounded to ``digits``)."""
    ux = to(float(x))
    u = sorted({to(float(v)) for v in values})
    below = [a for a in u if a < ux - 1e-12]
    above = [a for a in u if a > ux + 1e-12]
    nbrs = ([below[-1]] if below else []) + ([above[0]] if above else [])
    return [round(back((ux + n) / 2.0), digits) for n in nbrs if abs(n - ux) > min_gap]


def _on_front(table, family: str):
    sub = table[table.family == family]
    return sub, sub[sub.on_front.astype(bool)]


def refine_alpha(table) -> list[float]:
    """New α values [N m]: midpoints next to every constant bound on the front."""
    sub, on = _on_front(table, "alpha")
    have = set(sub.alpha.astype(float))
    new = {m for a in on.alpha for m in midpoints(sub.alpha, a, MIN_ALPHA_GAP, digits=2)}
    return sorted(new - have)


def refine_fitted(table) -> list[tuple[float, float]]:
    """New (coverage, margin) settings: next to every fitted bound on the front, along coverage
    (margin held) and along margin (coverage held), between the evaluated settings."""
    sub, on = _on_front(table, "fitted")
    sub = sub.dropna(subset=["coverage", "margin"])
    have = {(float(c), float(m)) for c, m in zip(sub.coverage, sub.margin)}
    new = set()
    for c, m in zip(on.coverage, on.margin):
        if c is None or m is None or (isinstance(c, float) and math.isnan(c)):
            continue
        new |= {(cc, float(m)) for cc in midpoints(sub.coverage, c, MIN_COVERAGE_GAP, _tail, _untail, digits=4)}
        new |= {(float(c), mm) for mm in midpoints(sub.margin, m, MIN_MARGIN_GAP, digits=3)}
    return sorted(new - have)


def refine_scaled(table, fitted_name: str) -> list[tuple[float, float]]:
    """New (base scale, wrist scale) pairs of the scaled family: next to every front point
    among the scaled bounds and the fitted bound they scale (``fitted_name``, the (1, 1) point),
    along each group's scale (the other held), in log2."""
    sub = table[(table.family == "scaled") | (table.candidate == fitted_name)]
    b = [1.0 if n == fitted_name else float(x) for n, x in zip(sub.candidate, sub.scale_base)]
    w = [1.0 if n == fitted_name else float(x) for n, x in zip(sub.candidate, sub.scale_wrist)]
    have = set(zip(b, w))
    new = set()
    for bi, wi, front in zip(b, w, sub.on_front.astype(bool)):
        if not front:
            continue
        new |= {(x, wi) for x in midpoints(b, bi, MIN_LOG2_SCALE_GAP, math.log2, _pow2)}
        new |= {(bi, x) for x in midpoints(w, wi, MIN_LOG2_SCALE_GAP, math.log2, _pow2)}
    return sorted(new - have - {(1.0, 1.0)})
