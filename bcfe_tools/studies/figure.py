"""The study's figure: tracking (RMS error) against compliance (peak plate force),
every candidate with its interval over seeds, the front, α = 15, the fit-bound bound, the choice,
and a cross on the candidates that do not return after the push."""
from __future__ import annotations

from pathlib import Path


_FAMILY_STYLE = {"alpha": ("o", "tab:blue", "constant α·w"), "fitted": ("s", "tab:green", "fitted f(q̇)"),
                 "scaled": ("^", "tab:olive", "f(q̇) scaled per group"), "nric": ("X", "tab:red", "unbounded NRIC")}


def _clip_outliers(ax, table) -> None:
    """Unbounded NRIC presses far harder than any bound: keep the axis on the bounded
    candidates and say where the clipped points are."""
    bounded = table[table["mode"] == "bounded"]
    if bounded.empty:
        return
    lo, hi = bounded.peak_plate_force_n_lo.min(), bounded.peak_plate_force_n_hi.max()
    far = table[table.peak_plate_force_n > hi + 0.5 * (hi - lo) + 1.0]
    if far.empty:
        return
    right = hi + 0.12 * (hi - lo) + 1.0
    ax.set_xlim(lo - 0.05 * (hi - lo) - 1.0, right)
    text = "; ".join(f"{r.candidate}: {r.tracking_rms_m * 1e3:.3f} mm at {r.peak_plate_force_n:.0f} N"
                     for _, r in far.iterrows())
    ax.text(0.99, 0.02, f"off the axis →  {text}", transform=ax.transAxes, ha="right", va="bottom", fontsize=7,
            color="tab:red")


def front_figure(table, path: Path, note: str = "") -> Path:
    """Write the tracking-vs-compliance figure to ``path`` (PNG) and return it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 5.5))
    for fam, (mk, col, label) in _FAMILY_STYLE.items():
        t = table[table.family == fam]
        if t.empty:
            continue
        x, y = t.peak_plate_force_n.to_numpy(), t.tracking_rms_m.to_numpy() * 1e3
        xerr = [x - t.peak_plate_force_n_lo.to_numpy(), t.peak_plate_force_n_hi.to_numpy() - x]
        yerr = [y - t.tracking_rms_m_lo.to_numpy() * 1e3, t.tracking_rms_m_hi.to_numpy() * 1e3 - y]
        ax.errorbar(x, y, xerr=xerr, yerr=yerr, fmt=mk, color=col, label=label, ms=5, capsize=2, lw=0.8, alpha=0.85)
        if fam == "alpha":
            for _, r in t.iterrows():
                ax.annotate(f"{r.alpha:g}", (r.peak_plate_force_n, r.tracking_rms_m * 1e3), fontsize=6,
                            xytext=(3, 3), textcoords="offset points", color=col)
    late = table[(table["mode"] == "bounded") & ~table.returns]
    if not late.empty:
        ax.plot(late.peak_plate_force_n, late.tracking_rms_m * 1e3, "x", color="tab:red", ms=9, mew=1.4,
                label="not back after the push (not choosable)")
    f = table[table.on_front].sort_values("peak_plate_force_n")
    ax.step(f.peak_plate_force_n, f.tracking_rms_m * 1e3, where="post", color="k", lw=1.0, label="Pareto front")
    for sel, mk, label in ((table.paper_alpha, "o", "paper α = 15"), (table.fit_bound, "s", "fit-bound f(q̇)"),
                           (table.chosen, "*", "chosen")):
        t = table[sel]
        if not t.empty:
            ax.plot(t.peak_plate_force_n, t.tracking_rms_m * 1e3, mk, ms=14 if mk == "*" else 11, mfc="none",
                    mec="k" if mk != "*" else "tab:purple", mew=1.6, label=label)
    _clip_outliers(ax, table)
    ax.set_xlabel("peak plate force [N] (compliance: lower is better)")
    ax.set_ylabel("tracking RMS error to the ideal motion [mm] (lower is better)")
    ax.set_title("bcfe tune: tracking vs compliance", fontsize=10)
    if note:
        fig.text(0.01, 0.005, note, fontsize=6, wrap=True, va="bottom")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)
