"""The study's table in words: formatted rows for the terminal and ``table.md``."""
from __future__ import annotations


from bcfe_tools.studies.objectives import OBJECTIVES

HEADER = ["candidate", "family", "tracking RMS [mm]", "peak plate [N]", "push 10 mm [N]", "free RMS [mm]",
          "return [s]", "front", "dominated by, gives away", "marks"]


def _stat(r, key: str) -> str:
    _, scale, unit = OBJECTIVES[key]
    m, lo, hi = r[key] * scale, r[f"{key}_lo"] * scale, r[f"{key}_hi"] * scale
    digits = 3 if unit == "mm" else 1
    s = f"{m:.{digits}f}"
    if hi > lo:
        s += f" [{lo:.{digits}f}, {hi:.{digits}f}]"
    if key == "push_force_10mm_n" and r["push_force_10mm_censored"]:
        s = "> " + s
    return s


def _return(r) -> str:
    """The latest return after the push over the candidate's runs [s]; 'never' when some run stayed off."""
    x = float(r["return_time_s_worst"])
    return "never" if x == float("inf") else f"{x:.2f}"


def marks(r) -> str:
    """α = 15, fit-bound's config, chosen, nric."""
    out = []
    if r.get("paper_alpha"):
        out.append("paper α=15")
    if r.get("fit_bound"):
        out.append("fit-bound")
    if r["mode"] == "nric":
        out.append("unbounded")
    if r.get("chosen"):
        out.append("CHOSEN")
    return ", ".join(out)


def row_cells(r) -> list[str]:
    """One formatted row of :data:`HEADER`."""
    dom = ""
    if isinstance(r.get("dominated_by"), str):
        dom = f"{r['dominated_by']} +{r['d_tracking_m'] * 1e3:.3f} mm +{r['d_force_n']:.1f} N"
    front = "yes" if r.get("on_front") else ("–" if r["mode"] == "nric" else ("" if r["returns"] else "no: return"))
    return [r["candidate"], r["family"], *(_stat(r, k) for k in OBJECTIVES), _return(r), front, dom, marks(r)]


def selected_rows(table, all_rows: bool = False):
    """The rows worth printing: the front and every marked point (or all)."""
    keep = table.on_front | table.fit_bound | table.paper_alpha | table.chosen | (table["mode"] == "nric")
    return table if all_rows else table[keep]


def markdown_table(table, all_rows: bool = True) -> str:
    """A markdown table of the study (every candidate, front first)."""
    t = selected_rows(table, all_rows)
    t = t.assign(_f=~t.on_front).sort_values(["_f", "tracking_rms_m"], kind="stable")
    lines = ["| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
    lines += ["| " + " | ".join(row_cells(r)) + " |" for _, r in t.iterrows()]
    return "\n".join(lines) + "\n"


