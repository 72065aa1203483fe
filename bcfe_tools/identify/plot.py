"""The Fig-4-style figure: friction samples against velocity with every fitted model's curve
(offset-free, like the samples), one panel per joint, and a log-velocity inset of the low-speed (Stribeck) region.

Curves are solid only over the velocity range the plateaus cover; beyond it (towards 0
and past the fastest plateau) they are drawn dashed, thin and labelled "extrapolated"."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from bcfe_tools.identify.pipeline import Identification

COLORS = {"static": "tab:orange", "lugre": "tab:green", "asymmetric": "tab:purple"}  # other models: the cycle
LABELS = {"static": "static (paper)", "lugre": "LuGre steady state"}  # other models: their name


def _curves(ji, v: np.ndarray):
    """(model, curve [N m] at ``v``, colour, label) of every fit of the joint."""
    spare = iter(("tab:red", "tab:brown", "tab:pink", "tab:olive", "tab:cyan"))
    for m, fit in ji.fits.items():
        y = fit.curve(v) - (ji.offset if fit.raw else 0.0)
        yield m, y, COLORS.get(m) or next(spare, "0.3"), LABELS.get(m, m)


def friction_figure(ident: Identification, path: Path) -> Path:
    """Draw and save the figure to ``path`` (PNG); returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    names = list(ident.joints)
    cols = min(3, len(names))
    rows = int(np.ceil(len(names) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 4.0 * rows), squeeze=False)
    for ax, name in zip(axes.flat, names):
        ji = ident.joints[name]
        s = ji.samples
        idx = np.concatenate([np.arange(p.steady, p.stop) for p in ji.plateaus])
        sub = idx[:: max(1, idx.size // 4000)]
        ax.plot(s.dq[sub], s.friction[sub], ".", ms=1.5, color="tab:blue", alpha=0.3, label="friction samples")
        v = np.array([p.velocity for p in ji.points])
        f = np.array([p.friction for p in ji.points])
        ax.plot(v, f, "o", ms=3, color="tab:blue", mec="k", mew=0.4, label="plateau means")
        vmax = 1.05 * np.max(np.abs(v))
        lo, hi = float(np.min(np.abs(v))), float(np.max(np.abs(v)))
        grid = np.concatenate([-np.geomspace(vmax, 1e-4, 300), np.geomspace(1e-4, vmax, 300)])
        inside = (np.abs(grid) >= lo) & (np.abs(grid) <= hi)
        both = np.any(v > 0) and np.any(v < 0)
        if not both:  # one direction: the other side is the symmetric model's extrapolation
            inside &= np.sign(grid) == np.sign(v[0])
        for _, y, color, label in _curves(ji, grid):
            ax.plot(grid, np.where(inside, y, np.nan), color=color, lw=1.4, label=label)
            ax.plot(grid, np.where(inside, np.nan, y), color=color, lw=0.8, ls=(0, (3, 3)), alpha=0.8)
        ax.plot([], [], color="0.4", lw=0.8, ls=(0, (3, 3)), label="extrapolated (no data)")
        ax.set_title(name)
        ax.set_xlabel("joint velocity [rad/s]")
        ax.set_ylabel("friction torque [N m]")
        ax.grid(alpha=0.3)
        ins = ax.inset_axes([0.58, 0.08, 0.38, 0.36])
        pos = v > 0 if np.any(v > 0) else v < 0
        va = np.abs(v[pos])
        ins.semilogx(va, np.abs(f[pos]), "o", ms=2.5, color="tab:blue")
        gp = np.geomspace(1e-4, vmax, 300)
        for _, y, color, _ in _curves(ji, gp):
            ok = (gp >= lo) & (gp <= hi)
            ins.semilogx(gp, np.where(ok, y, np.nan), color=color, lw=1)
            ins.semilogx(gp, np.where(ok, np.nan, y), color=color, lw=0.7, ls=(0, (3, 3)))
        ins.set_xlim(max(1e-3, 0.5 * lo), vmax)
        top = np.max(np.abs(f[np.abs(v) < 0.3 * vmax])) if np.any(np.abs(v) < 0.3 * vmax) else np.max(np.abs(f))
        ins.set_ylim(0, 1.3 * top)
        # a few decade ticks only (the default minor labels overlapped)
        ins.xaxis.set_major_locator(matplotlib.ticker.LogLocator(base=10, numticks=4))
        ins.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ins.yaxis.set_major_locator(matplotlib.ticker.MaxNLocator(3))
        ins.tick_params(labelsize=6)
        ins.set_title(f"{'q̇ > 0' if np.any(v > 0) else '|q̇|, q̇ < 0'}, log axis", fontsize=6)
    for ax in list(axes.flat)[len(names):]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7, loc="upper left")
    fig.suptitle(f"{ident.robot}: identified friction (cf. the paper's Fig. 4)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
