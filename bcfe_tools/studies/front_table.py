"""The study table's front: which bounded candidates that return after the push are on the
tracking–compliance front (:func:`front_points`) and, for the others, by whom and how far they
are dominated (:func:`annotate_front`). A candidate that leaves the arm displaced after the push
(``returns`` False, the study's ``max_return_s``) is neither on the front nor choosable."""
from __future__ import annotations

import numpy as np

from bcfe_tools.studies.pareto import dominated_by, front_mask


def front_points(table):
    """(medians (k, 2), upper ends of their intervals (k, 2), on-front mask (k,), choosable (k,)):
    tracking [m] and peak plate force [N]; choosable: bounded and back after the push."""
    P = table[["tracking_rms_m", "peak_plate_force_n"]].to_numpy(dtype=float)
    U = table[["tracking_rms_m_hi", "peak_plate_force_n_hi"]].to_numpy(dtype=float)
    choosable = ((table["mode"] == "bounded") & table["returns"]).to_numpy(dtype=bool)
    full = np.zeros(len(P), dtype=bool)
    if choosable.any():
        full[np.flatnonzero(choosable)[front_mask(P[choosable])]] = True
    return P, U, full, choosable


def annotate_front(table) -> None:
    P, _, mask, choosable = front_points(table)
    table["on_front"] = mask
    names = table.candidate.tolist()
    by, dt, df = [], [], []
    idx = np.flatnonzero(choosable)
    for k in range(len(table)):
        if not choosable[k] or mask[k]:
            by.append(None), dt.append(np.nan), df.append(np.nan)
            continue
        d = dominated_by(P[idx], mask[idx], int(np.flatnonzero(idx == k)[0]))
        by.append(names[idx[d.by]]), dt.append(d.d_tracking), df.append(d.d_force)
    table["dominated_by"], table["d_tracking_m"], table["d_force_n"] = by, dt, df
