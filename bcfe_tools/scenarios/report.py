"""Per-run metrics, the issue's expected outcomes (§7) as measured checks, and the
``metrics.json`` / ``metrics.md`` contents."""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from bcfe_tools.scenarios import metrics as mt
from bcfe_tools.scenarios.spec import Scenario
from bcfe_tools.scenarios.trace import Trace

#: Samples within this long after an interaction window still count as interaction [s].
SETTLE_MARGIN_S = 0.5


def _bound_kind(tr: Trace) -> str:
    s = tr.spec
    return {"none": "none", "ff": "zero", "nric": "unbounded"}.get(
        s.mode, "config f(dq)" if s.alpha is None else "constant alpha*w")


def free_motion_mask(scenario: Scenario, t: np.ndarray, plate_force: np.ndarray) -> np.ndarray:
    """True where no interaction (plate contact, push) acts, nor did within SETTLE_MARGIN_S."""
    mask = np.ones(len(t), dtype=bool)
    for t0, t1, _ in scenario.interaction_windows(t, plate_force):
        mask &= ~((t >= t0) & (t <= t1 + SETTLE_MARGIN_S))
    return mask


def run_metrics(scenario: Scenario, tr: Trace, ideal: Trace) -> dict:
    """One ``metrics.json`` entry: identification of the run plus its metrics (SI units)."""
    T = min(len(tr.t), len(ideal.t))
    tm = mt.tracking_metrics(tr.p[:T], tr.R[:T], ideal.p[:T], ideal.R[:T])
    e = {"scenario": scenario.name, "run": tr.spec.label, "mode": tr.spec.mode,
         "alpha": tr.spec.alpha if tr.spec.mode in ("ff", "bounded") else None,
         "bound": _bound_kind(tr), **tm._asdict()}
    if scenario.name == "exp2":
        free = free_motion_mask(scenario, tr.t[:T], tr.plate_force[:T])
        e["rms_position_error_free_m"] = mt.tracking_metrics(
            tr.p[:T], tr.R[:T], ideal.p[:T], ideal.R[:T], free).rms_position_error_m
        e.update(mt.plate_metrics(tr.plate_force, tr.dt)._asdict())
        ps = scenario.push
        if ps is not None and ps.t_start < tr.t[-1]:
            e.update(mt.push_metrics(tr.t[:T], tr.p[:T], ideal.p[:T], ps.t_start, ps.t_release)._asdict())
        else:
            e.update(push_displacement_m=None, return_time_s=None, final_offset_m=None)
    e["fault_ticks"] = int(np.count_nonzero(tr.fault))
    e["duration_s"] = float(tr.t[-1])
    e["wall_time_s"] = tr.wall_time_s
    e["real_time_factor"] = float(tr.t[-1] / tr.wall_time_s) if tr.wall_time_s > 0 else None
    return e


class Check(NamedTuple):
    """One expected outcome: what the issue asks, what was measured, and whether it holds."""

    name: str
    expected: str
    measured: str
    holds: bool


def _ratio(a: float, b: float, fmt: str = ".2f") -> str:
    return f"{a / b:{fmt}}" if b else "n/a (zero reference)"


def _get(entries, scenario, run, key):
    for e in entries:
        if e["scenario"] == scenario and e["run"] == run:
            v = e.get(key)
            return None if v is None or (isinstance(v, float) and math.isnan(v)) else v
    return None


def expectations(entries: list[dict], fitted_is_constant: bool = False) -> list[Check]:
    """The issue's §7 outcomes, for those whose runs are present. ``fitted_is_constant``:
    the config's f(q̇) is a constant (bundled defaults), said in the fitted checks."""
    note = " (the config's f is constant)" if fitted_is_constant else ""
    out: list[Check] = []
    rms = {e["run"]: e["rms_position_error_m"] for e in entries if e["scenario"] == "exp1"}
    alphas = sorted((e["alpha"], e["run"]) for e in entries
                    if e["scenario"] == "exp1" and e["mode"] == "bounded" and e["alpha"] is not None)
    if len(alphas) >= 2:
        vals = [rms[r] for _, r in alphas]
        out.append(Check("exp1_rms_falls_with_alpha", "RMS error falls as alpha grows",
                         ", ".join(f"a={a:g}: {rms[r] * 1e3:.3f} mm" for a, r in alphas),
                         all(b < a for a, b in zip(vals, vals[1:]))))
    a15, nric, none = rms.get("bounded-a15"), rms.get("nric"), rms.get("none")
    if a15 is not None and nric is not None:
        out.append(Check("exp1_a15_vs_nric", "RMS(alpha=15) <= 1.5 x RMS(nric)",
                         f"ratio {_ratio(a15, nric)}", a15 <= 1.5 * nric))
    if a15 is not None and none is not None:
        out.append(Check("exp1_a15_vs_none", "RMS(alpha=15) <= 0.25 x RMS(none)",
                         f"ratio {_ratio(a15, none, '.3f')}", a15 <= 0.25 * none))
    pk15, pkn = _get(entries, "exp2", "bounded-a15", "peak_plate_force_n"), _get(entries, "exp2", "nric", "peak_plate_force_n")
    if pk15 is not None and pkn:
        out.append(Check("exp2_plate_force", "peak plate force(alpha=15) <= 0.3 x nric's",
                         f"{pk15:.1f} N vs {pkn:.1f} N, ratio {pk15 / pkn:.2f}", pk15 <= 0.3 * pkn))
    d15, dn = _get(entries, "exp2", "bounded-a15", "push_displacement_m"), _get(entries, "exp2", "nric", "push_displacement_m")
    if d15 is not None and dn:
        out.append(Check("exp2_push_yield", "push displacement(alpha=15) >= 3 x nric's",
                         f"{d15 * 1e3:.2f} mm vs {dn * 1e3:.2f} mm, ratio {d15 / dn:.1f}", d15 >= 3.0 * dn))
    if d15 is not None:
        rt = _get(entries, "exp2", "bounded-a15", "return_time_s")
        out.append(Check("exp2_a15_returns", "alpha=15 returns within 2 mm after release",
                         "never" if rt is None else f"after {rt:.2f} s", rt is not None))
    fit = rms.get("bounded-fitted")
    if fit is not None and alphas:
        best_a, best_r = min(alphas, key=lambda ar: rms[ar[1]])
        out.append(Check("fitted_tracking", "fitted f(dq) RMS <= best constant alpha's (exp1)",
                         f"{fit * 1e3:.3f} mm vs a={best_a:g}: {rms[best_r] * 1e3:.3f} mm{note}", fit <= rms[best_r]))
    pkf = _get(entries, "exp2", "bounded-fitted", "peak_plate_force_n")
    if pkf is not None and pk15 is not None:
        out.append(Check("fitted_compliance", "fitted f(dq) peak plate force <= alpha=15's (exp2)",
                         f"{pkf:.1f} N vs {pk15:.1f} N{note}", pkf <= pk15))
    return out


_COLUMNS = [("rms_position_error_m", "RMS pos [mm]", "pos rms\n[mm]", 1e3),
            ("max_position_error_m", "max pos [mm]", "pos max\n[mm]", 1e3),
            ("rms_orientation_error_rad", "RMS rot [mrad]", "rot rms\n[mrad]", 1e3),
            ("rms_position_error_free_m", "RMS pos free [mm]", "free rms\n[mm]", 1e3),
            ("peak_plate_force_n", "peak plate [N]", "plate pk\n[N]", 1.0),
            ("mean_plate_force_n", "mean plate [N]", "plate avg\n[N]", 1.0),
            ("push_displacement_m", "push disp [mm]", "push\n[mm]", 1e3),
            ("return_time_s", "return [s]", "return\n[s]", 1.0)]


def _cell(e: dict, key: str, scale: float) -> str:
    v = e.get(key)
    if v is None:
        pushed = e.get("push_displacement_m") is not None
        return "never" if key == "return_time_s" and pushed else "–"
    return f"{v * scale:.3f}" if scale != 1.0 or abs(v) < 100 else f"{v:.1f}"


TRACKING = ("rms_position_error_m", "max_position_error_m", "rms_orientation_error_rad", "rms_position_error_free_m")
INTERACTION = ("peak_plate_force_n", "mean_plate_force_n", "push_displacement_m", "return_time_s")


def table_rows(entries: list[dict], short: bool = False,
               keys: tuple[str, ...] | None = None) -> tuple[list[str], list[list[str]]]:
    """Header and formatted rows of the metrics table (the columns its entries have, or
    only ``keys``); ``short``: two-line headers for a terminal."""
    cols = [c for c in _COLUMNS if any(c[0] in e for e in entries) and (keys is None or c[0] in keys)]
    header = ["run"] + [c[2] if short else c[1] for c in cols]
    return header, [[e["run"]] + [_cell(e, c[0], c[3]) for c in cols] for e in entries]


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
        lines += ["### expected outcomes (issue 5, §7)", "", "| expected | measured | holds |", "|---|---|---|"]
        lines += [f"| {c.expected} | {c.measured} | {'yes' if c.holds else 'NO'} |" for c in checks]
    return "\n".join(lines) + "\n"
