"""`bcfe identify --explain`: the log drawn with every candidate segment coloured, so a user
sees what the fits used (docs/your-robot-log.md, "Reading --explain").

One panel per joint: the logged velocity q̇(t) in grey; accepted plateaus (their steady
parts) shaded green; rejected candidates shaded red, numbered, with the reasons listed
under the panel; presliding segments shaded blue; time gaps marked by dotted lines.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from bcfe_tools.identify.pipeline import Identification
from bcfe_tools.identify.segments import gap_pieces

MAX_REASONS = 8  # reasons listed under a panel (the rest are in identification.json)


def explain_figure(ident: Identification, path: Path) -> Path:
    """Draw and save the figure to ``path`` (PNG); returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    names = list(ident.joints)
    fig, axes = plt.subplots(len(names), 1, figsize=(11, 3.4 * len(names)), squeeze=False)
    for ax, name in zip(axes[:, 0], names):
        ji = ident.joints[name]
        s = ji.samples
        step = max(1, s.t.size // 20000)
        ax.plot(s.t[::step], s.dq[::step], color="0.45", lw=0.6)
        cands = ji.scan.candidates if ji.scan is not None else []
        lines = []
        k = 0
        for c in cands:
            if c.accepted:
                ax.axvspan(c.t0, c.t1, color="tab:green", alpha=0.25, lw=0)
            else:
                k += 1
                ax.axvspan(c.t0, max(c.t1, c.t0 + 1e-3), color="tab:red", alpha=0.2, lw=0)
                if k <= MAX_REASONS:
                    ax.text(0.5 * (c.t0 + c.t1), 1.0, str(k), transform=ax.get_xaxis_transform(), fontsize=6,
                            ha="center", va="bottom", color="tab:red")
                    lines.append(f"{k}: {c.t0:.2f}-{c.t1:.2f} s, {c.velocity:.3g} rad/s: {c.reason}")
        for seg in ji.presliding_segments:
            ax.axvspan(s.t[seg.start], s.t[seg.stop - 1], color="tab:blue", alpha=0.2, lw=0)
        for a, _ in gap_pieces(s.t)[1:]:
            ax.axvline(s.t[a], color="k", ls=":", lw=0.8)
        n_acc = sum(c.accepted for c in cands)
        ax.set_title(f"{name}: {n_acc} plateau(s) used, {len(cands) - n_acc} candidate(s) rejected, "
                     f"{len(ji.presliding_segments)} presliding segment(s); method {ji.method}", fontsize=9)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("q̇ [rad/s]")
        ax.grid(alpha=0.3)
        if len(cands) - n_acc > MAX_REASONS:
            lines.append(f"... {len(cands) - n_acc - MAX_REASONS} more in identification.json 'segments'")
        if lines:
            ax.text(0.0, -0.3, "\n".join(lines), transform=ax.transAxes, fontsize=6, va="top", family="monospace")
    handles = [Patch(color="tab:green", alpha=0.4, label="plateau used"),
               Patch(color="tab:red", alpha=0.3, label="candidate rejected (numbered)"),
               Patch(color="tab:blue", alpha=0.3, label="presliding segment"),
               plt.Line2D([], [], color="k", ls=":", label="time gap")]
    axes[0, 0].legend(handles=handles, fontsize=7, loc="upper right")
    fig.suptitle(f"{ident.robot}: what identification used (bcfe identify --explain)")
    fig.tight_layout(h_pad=2 + 0.9 * MAX_REASONS * 0.3)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return Path(path)
