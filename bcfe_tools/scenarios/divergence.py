"""Is a closed-loop run a result at all? A run *diverged* when MuJoCo reported an
instability (NaN, Inf or huge acceleration, after which it resets the state), when the
controller's fault latch held for more than :data:`MAX_FAULT_SHARE` of the ticks, or when a
recorded signal or a metric is not finite. Its numbers are then not results: `bcfe run`
writes them for inspection, marks them, and exits with an error (docs/reliability.md).
"""
from __future__ import annotations

import math

import numpy as np

from bcfe_tools.scenarios.trace import Trace

#: More latched-fault ticks than this share of the run means the run diverged; fewer (> 0)
#: is reported as a warning (the controller held the arm for part of the run).
MAX_FAULT_SHARE = 0.01


def _non_finite_metrics(entry: dict | None) -> list[str]:
    if entry is None:
        return []
    return [k for k, v in entry.items() if isinstance(v, float) and not math.isfinite(v)]


def divergence(tr: Trace, entry: dict | None = None) -> str | None:
    """Why the run ``tr`` (with its metrics ``entry``) diverged, or None when it did not."""
    why = []
    if tr.sim_warnings:
        why.append("MuJoCo reported an unstable simulation ("
                   + ", ".join(f"{k} ×{n}" for k, n in tr.sim_warnings.items()) + ")")
    n_fault = int(np.count_nonzero(tr.fault))
    if n_fault > MAX_FAULT_SHARE * len(tr.t):
        first = float(tr.t[np.argmax(tr.fault)])
        why.append(f"controller fault latched at t = {first:g} s ({n_fault} of {len(tr.t)} ticks)")
    signals = [name for name in ("q", "dq", "tau", "p") if not np.all(np.isfinite(getattr(tr, name)))]
    if signals:
        why.append("non-finite " + ", ".join(signals))
    bad = _non_finite_metrics(entry)
    if bad:
        why.append("non-finite " + ", ".join(bad))
    return "; ".join(why) or None


def fault_warning(tr: Trace) -> str | None:
    """A note for a run whose fault latch held for a few ticks (under the divergence share)."""
    n_fault = int(np.count_nonzero(tr.fault))
    if 0 < n_fault <= MAX_FAULT_SHARE * len(tr.t):
        return (f"{tr.spec.key}: controller fault latched at t = {float(tr.t[np.argmax(tr.fault)]):g} s "
                f"({n_fault} ticks held)")
    return None
