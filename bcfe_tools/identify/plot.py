"""The Fig-4-style figure: friction samples against velocity with both fitted curves, one
panel per joint, and a log-velocity inset of the low-speed (Stribeck) region."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from bcfe_tools.identify.fit_steady import lugre_curve, static_curve
from bcfe_tools.identify.pipeline import Identification


def friction_figure(ident: Identification, path: Path) -> Path:
    """Draw and save the figure to ``path`` (PNG); returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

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
        grid = np.concatenate([-np.geomspace(vmax, 1e-4, 300), np.geomspace(1e-4, vmax, 300)])
        ax.plot(grid, static_curve(ji.static.params, grid), color="tab:orange", lw=1.4, label="static (paper)")
        ax.plot(grid, lugre_curve(ji.lugre_steady.params, grid), color="tab:green", lw=1.2, ls="--",
                label="LuGre steady state")
        ax.set_title(name)
        ax.set_xlabel("joint velocity [rad/s]")
        ax.set_ylabel("friction torque [N m]")
        ax.grid(alpha=0.3)
        ins = ax.inset_axes([0.58, 0.08, 0.38, 0.36])
        pos = v > 0
        ins.semilogx(v[pos], f[pos], "o", ms=2.5, color="tab:blue")
        gp = grid[grid > 0]
        ins.semilogx(gp, static_curve(ji.static.params, gp), color="tab:orange", lw=1)
        ins.semilogx(gp, lugre_curve(ji.lugre_steady.params, gp), color="tab:green", lw=1, ls="--")
        ins.set_xlim(max(1e-3, 0.5 * np.min(np.abs(v))), vmax)
        top = np.max(np.abs(f[np.abs(v) < 0.3 * vmax])) if np.any(np.abs(v) < 0.3 * vmax) else np.max(np.abs(f))
        ins.set_ylim(0, 1.3 * top)
        ins.tick_params(labelsize=6)
        ins.set_title("q̇ > 0, log axis", fontsize=6)
    for ax in list(axes.flat)[len(names):]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7, loc="upper left")
    fig.suptitle(f"{ident.robot}: identified friction (cf. the paper's Fig. 4)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
