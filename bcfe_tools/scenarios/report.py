"""Per-run metrics (the tracking errors every run gets plus its scenario's own), the
expected outcomes as measured checks (each scenario's :meth:`~.base.Scenario.expectations`),
and the ``metrics.json`` / ``metrics.md`` contents."""
from __future__ import annotations

import numpy as np

from bcfe_tools.scenarios import metrics as mt
from bcfe_tools.scenarios.base import Check, Setup
from bcfe_tools.scenarios.trace import Trace

__all__ = ["Check", "INTERACTION", "SETTLE_MARGIN_S", "TRACKING", "by_scenario", "expectations",
           "free_motion_mask", "interaction_metrics", "markdown", "run_metrics", "table_rows"]

#: Samples within this long after an interaction window still count as interaction [s].
SETTLE_MARGIN_S = 0.5


def free_motion_mask(setup: Setup, t: np.ndarray, plate_force: np.ndarray) -> np.ndarray:
    """True where no interaction (plate contact, push) acts, nor did within SETTLE_MARGIN_S."""
    mask = np.ones(len(t), dtype=bool)
    for t0, t1, _ in setup.interaction_windows(t, plate_force):
        mask &= ~((t >= t0) & (t <= t1 + SETTLE_MARGIN_S))
    return mask


def interaction_metrics(setup: Setup, tr: Trace, ideal: Trace) -> dict:
    """Free-motion RMS error [m] (outside plate contact and push), plate-force metrics and
    push metrics, the push-yield force included (:func:`.metrics.push_yield`; None when the
    run ends before the push or the setup has none)."""
    T = min(len(tr.t), len(ideal.t))
    free = free_motion_mask(setup, tr.t[:T], tr.plate_force[:T])
    e = {"rms_position_error_free_m": mt.tracking_metrics(
        tr.p[:T], tr.R[:T], ideal.p[:T], ideal.R[:T], free).rms_position_error_m}
    e.update(mt.plate_metrics(tr.plate_force, tr.dt)._asdict())
    ps = setup.push
    if ps is not None and ps.t_start < tr.t[-1]:
        e.update(mt.push_metrics(tr.t[:T], tr.p[:T], ideal.p[:T], ps.t_start, ps.t_release)._asdict())
        e.update(mt.push_yield(tr.t[:T], tr.p[:T], ideal.p[:T], ps.t_start, ps.ramp,
                               float(np.linalg.norm(ps.force)))._asdict())
    else:
        e.update(push_displacement_m=None, return_time_s=None, final_offset_m=None, push_force_10mm_n=None,
                 push_force_10mm_censored=None)
    return e


def run_metrics(setup: Setup, tr: Trace, ideal: Trace) -> dict:
    """One ``metrics.json`` entry: identification of the run, its tracking errors against
    the ideal motion, the scenario's own metrics, faults and timing (SI units)."""
    from bcfe_tools.scenarios.registry import get_scenario

    T = min(len(tr.t), len(ideal.t))
    tm = mt.tracking_metrics(tr.p[:T], tr.R[:T], ideal.p[:T], ideal.R[:T])
    e = {"scenario": setup.name, "run": tr.spec.label, "mode": tr.spec.mode, "alpha": tr.spec.alpha,
         "bound": tr.spec.bound_kind, **tm._asdict()}
    e.update(get_scenario(setup.name).metrics(setup, tr, ideal))
    e["fault_ticks"] = int(np.count_nonzero(tr.fault))
    e["duration_s"] = float(tr.t[-1])
    e["wall_time_s"] = tr.wall_time_s
    e["real_time_factor"] = float(tr.t[-1] / tr.wall_time_s) if tr.wall_time_s > 0 else None
    return e


def expectations(entries: list[dict], fitted_is_constant: bool = False) -> list[Check]:
    """Every scenario's expected outcomes over its own entries, scenarios in order of
    appearance. ``fitted_is_constant``: the config's f(q̇) is a constant (bundled defaults),
    said in the fitted checks."""
    from bcfe_tools.scenarios.registry import get_scenario

    return [c for name, group in by_scenario(entries).items()
            for c in get_scenario(name).expectations(group, fitted_is_constant)]


_COLUMNS = [("rms_position_error_m", "RMS pos [mm]", "pos rms\n[mm]", 1e3),
            ("max_position_error_m", "max pos [mm]", "pos max\n[mm]", 1e3),
            ("rms_orientation_error_rad", "RMS rot [mrad]", "rot rms\n[mrad]", 1e3),
            ("rms_position_error_free_m", "RMS pos free [mm]", "free rms\n[mm]", 1e3),
            ("peak_plate_force_n", "peak plate [N]", "plate pk\n[N]", 1.0),
            ("mean_plate_force_n", "mean plate [N]", "plate avg\n[N]", 1.0),
            ("push_displacement_m", "push disp [mm]", "push\n[mm]", 1e3),
            ("return_time_s", "return [s]", "return\n[s]", 1.0)]


def _cell(e: dict, key: str, scale: float, with_ci: bool = True) -> str:
    v = e.get(key)
    if v is None:
        pushed = e.get("push_displacement_m") is not None
        return "never" if key == "return_time_s" and pushed else "–"
    fmt = (lambda x: f"{x * scale:.3f}") if scale != 1.0 or abs(v) < 100 else (lambda x: f"{x:.1f}")
    ci = e.get(f"{key}_ci")
    return fmt(v) if not (ci and with_ci) else f"{fmt(v)} [{fmt(ci[0])}, {fmt(ci[1])}]"


TRACKING = ("rms_position_error_m", "max_position_error_m", "rms_orientation_error_rad", "rms_position_error_free_m")
INTERACTION = ("peak_plate_force_n", "mean_plate_force_n", "push_displacement_m", "return_time_s")


def table_rows(entries: list[dict], short: bool = False,
               keys: tuple[str, ...] | None = None) -> tuple[list[str], list[list[str]]]:
    """Header and formatted rows of the metrics table (the columns its entries have, or
    only ``keys``); ``short``: two-line headers for a terminal."""
    cols = [c for c in _COLUMNS if any(c[0] in e for e in entries) and (keys is None or c[0] in keys)]
    header = ["run"] + [c[2] if short else c[1] for c in cols]
    return header, [[e["run"]] + [_cell(e, c[0], c[3], not short) for c in cols] for e in entries]


def by_scenario(entries: list[dict]) -> dict[str, list[dict]]:
    """Entries grouped by scenario, in order of appearance."""
    out: dict[str, list[dict]] = {}
    for e in entries:
        out.setdefault(e["scenario"], []).append(e)
    return out


def markdown(entries: list[dict], checks: list[Check]) -> str:
    """``metrics.md``: one metrics table per scenario and the expected-outcome checks."""
    lines: list[str] = []
    for name, group in by_scenario(entries).items():
        header, rows = table_rows(group)
        lines += [f"### {name}", "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        lines += ["| " + " | ".join(r) + " |" for r in rows] + [""]
    if checks:
        lines += ["### expected outcomes", "", "| expected | measured | holds |", "|---|---|---|"]
        lines += [f"| {c.expected} | {c.measured} | {'yes' if c.holds else 'NO'} |" for c in checks]
    return "\n".join(lines) + "\n"
