"""Per-bin coverage rows and the per-joint bound plot (docs/bounds.md)."""
from __future__ import annotations

import math
from pathlib import Path
from typing import NamedTuple

import numpy as np

from bcfe_tools.bounds.fit import VelocityBound
from bcfe_tools.config import BoundTable


class BinCoverage(NamedTuple):
    """Achieved coverage in one |q̇| bin.

    Attributes:
        lo, hi: bin edges [rad/s]; n: samples; n_eff: effective samples;
        quantile_ucb: the bin's upper confidence bound on the coverage quantile [N m]
            (the sample maximum when not certified); f_min, f_max: the bound over the bin's
            samples [N m]; coverage: fraction of the bin's samples with |r| ≤ f.
    """

    lo: float
    hi: float
    n: int
    n_eff: float
    quantile_ucb: float
    certified: bool
    f_min: float
    f_max: float
    coverage: float


def bin_coverage(vb: VelocityBound, table: BoundTable, abs_dq: np.ndarray, abs_r: np.ndarray) -> list[BinCoverage]:
    """Coverage of ``table`` on the samples of each of ``vb``'s bins."""
    rows = []
    for b in vb.bins:
        m = (abs_dq >= b.lo) & (abs_dq < b.hi)
        f = table.evaluate(abs_dq[m])
        s = b.stats
        cov = float(np.mean(abs_r[m] <= f)) if m.any() else math.nan
        rows.append(BinCoverage(b.lo, b.hi, int(m.sum()), s.n_eff, s.upper if s.certified else s.fallback,
                                s.certified, float(f.min()) if m.any() else math.nan,
                                float(f.max()) if m.any() else math.nan, cov))
    return rows


def plot_joint(path: Path, joint: str, abs_dq: np.ndarray, abs_r: np.ndarray, table: BoundTable,
               equal_constant: float | None, coverage_label: str, per_bin_constant: float | None = None,
               per_bin_label: str | None = None, v_floor: float | None = None, max_points: int = 40000,
               seed: int = 0, excluded: tuple[np.ndarray, np.ndarray] | None = None,
               pose_term: float | None = None) -> Path:
    """The demand |d| = |friction − τ̂_f| (:mod:`.demand`) against |q̇| (log axis) with the
    bound and the constant bounds of equal overall coverage (``equal_constant``) and of the
    requested coverage in every bin; ``excluded`` (|q̇|, |d|) of the plateaus' settling
    samples, left out of the bound, in grey; ``pose_term`` [N m] (:mod:`.pose`) the part of the
    table the sweep cannot show: the table without it is drawn dashed.

    |q̇| below ``v_floor`` [rad/s] (default: the smallest positive |q̇|) is drawn at ``v_floor``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pos = abs_dq[abs_dq > 0]
    v_min = float(pos.min()) if pos.size else 1e-4
    v_min = max(v_min, v_floor) if v_floor is not None else v_min
    shown = np.maximum(abs_dq, v_min)
    idx = np.arange(len(abs_r))
    if len(idx) > max_points:  # thin for a readable, small figure (seeded, so reproducible)
        idx = np.sort(np.random.default_rng(seed).choice(len(idx), max_points, replace=False))
    inside = abs_r[idx] <= table.evaluate(abs_dq[idx])
    fig, ax = plt.subplots(figsize=(7.0, 4.2), dpi=110)
    if excluded is not None and len(excluded[0]):
        ea, ex = excluded
        k = np.arange(len(ea))
        if len(k) > max_points // 4:
            k = np.sort(np.random.default_rng(seed + 1).choice(len(k), max_points // 4, replace=False))
        ax.scatter(np.maximum(ea[k], v_min), ex[k], s=2, alpha=0.25, color="0.6", lw=0,
                   label="settling samples (q̈-estimation transient, not bounded)")
    ax.scatter(shown[idx][inside], abs_r[idx][inside], s=2, alpha=0.25, color="tab:blue", lw=0,
               label="|residual| (covered)")
    ax.scatter(shown[idx][~inside], abs_r[idx][~inside], s=5, alpha=0.8, color="tab:red", lw=0,
               label="|residual| above the bound")
    grid = np.geomspace(v_min, max(float(abs_dq.max()), v_min * 10), 500)
    ax.plot(grid, table.evaluate(grid), color="k", lw=2, label=f"bound f(|q̇|) ({coverage_label})")
    if pose_term:
        ax.plot(grid, table.evaluate(grid) - pose_term, color="k", lw=1, ls="--",
                label=f"without the pose term p = {pose_term:.2f} N m (load, ripple)")
    if equal_constant is not None:
        ax.axhline(equal_constant, color="tab:orange", lw=1.5, ls="--", label="constant bound, equal overall coverage")
    if per_bin_constant is not None:
        ax.axhline(per_bin_constant, color="tab:green", lw=1.5, ls=":", label=f"constant bound, {per_bin_label}")
    ax.set_xscale("log")
    ax.set_xlabel(f"|q̇| [rad/s] (measured; |q̇| < {v_min:.2g} drawn at {v_min:.2g})")
    ax.set_ylabel("|friction − feed-forward| [N m]")
    ax.set_title(f"{joint}: residual friction and compensation bound")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="best", framealpha=0.85)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
