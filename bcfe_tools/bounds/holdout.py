"""Coverage of a config's bounds on held-out samples (another identification run).

The held-out residual is the demand against the config's own feed-forward as the tick
computes it (:func:`~bcfe_tools.bounds.demand.compensation_demand`: ``cfg.friction``, its sign
smoothed), not against the held-out run's fit: that is the friction the compensator would
face with this config. Like the fit, it is taken over the steady samples (the plateaus'
settling parts carry the sweep's acceleration-estimation error).
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import NamedTuple

import numpy as np

from bcfe_tools.bounds.demand import compensation_demand
from bcfe_tools.bounds.noise import NOISE_WINDOW_S, local_mean
from bcfe_tools.bounds.residuals import read_residuals
from bcfe_tools.config import ControllerConfig
from bcfe_tools.errors import RunError


class HeldOut(NamedTuple):
    """Held-out coverage of one joint.

    Attributes:
        joint: name; n: samples; coverage: fraction with |r| ≤ f(|q̇|);
        worst_bin: lowest coverage over the fit's |q̇| bins that hold ≥ 1 % of the samples, with
        its (lo, hi) edges [rad/s] (NaN / None without bins).
    """

    joint: str
    n: int
    coverage: float
    worst_bin: float
    worst_edges: tuple[float, float] | None


def held_out_coverage(cfg: ControllerConfig, folder: str | os.PathLike,
                      bins: dict[str, list[tuple[float, float]]] | None = None,
                      noise_window: float = NOISE_WINDOW_S, with_deficit: bool = True) -> dict[str, HeldOut]:
    """Coverage of ``cfg.bound`` on the steady samples of ``folder``'s residuals.parquet, per
    joint, of the local mean over ``noise_window`` [s] (as fit-bound bounds it,
    :func:`~bcfe_tools.bounds.demand.joint_demand`) of the demand against ``cfg``'s tick
    feed-forward (``with_deficit``: a table that compensates the sign deficit), else of the
    residual against ``cfg``'s model with the exact sign (the deficit goes to the nominal
    plant, :mod:`~bcfe_tools.bounds.near_rest`).

    ``bins``: per joint the (lo, hi) |q̇| bins of the fit, for the worst-bin figure.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise RunError(f"{folder}: held-out identification folder not found")
    res = read_residuals(folder, "static")  # uses its 'friction' and 'dq' columns
    out = {}
    for j, jr in res.items():
        if j not in cfg.bound:
            raise RunError(f"{folder}/residuals.parquet: joint '{j}' is not in the config's robot")
        jr = jr.steady()
        p = cfg.friction[j]
        raw = compensation_demand(jr.friction, jr.dq, p) if with_deficit or p is None else \
            jr.friction - np.asarray(p.steady_state(jr.dq), float)
        r = local_mean(raw, jr.t, jr.plateau, noise_window)
        a, x = np.abs(jr.dq), np.abs(r)
        inside = x <= cfg.bound[j].evaluate(a)
        worst, edges = np.nan, None
        for lo, hi in (bins or {}).get(j, []):
            m = (a >= lo) & (a < hi)
            if m.sum() >= 0.01 * len(a):
                c = float(np.mean(inside[m]))
                if not (c >= worst):
                    worst, edges = c, (lo, hi)
        out[j] = HeldOut(j, len(x), float(np.mean(inside)), worst, edges)
    return out

