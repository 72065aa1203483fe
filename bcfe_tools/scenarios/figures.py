"""Fig-6 and Fig-7 equivalents (the paper's Section IV) as PNG files.

Fig-6: Exp1 paths of every run in the rectangle's plane (as they are, and with the
deviation from the ideal path magnified), and the TCP position error against the ideal
motion over time. Fig-7 (one per Exp2 run): (a) 3-D path with the plate,
(b) TCP position over time with the interaction windows shaded, (c)/(d) τ_a and ±f(q̇) of
the first two joints (model order; on the Indy7 ``joint0`` base yaw and ``joint1`` shoulder).
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from bcfe_tools.scenarios.metrics import position_error  # noqa: E402
from bcfe_tools.scenarios.base import Setup  # noqa: E402
from bcfe_tools.scenarios.trace import Trace  # noqa: E402

_STYLE = {"none": ("tab:green", ":"), "ff": ("tab:olive", "--"), "nric": ("black", "-"),
          "bounded-fitted": ("tab:red", "-"), "ideal": ("tab:gray", "-")}
_ALPHA_COLOURS = ["tab:blue", "tab:cyan", "tab:purple", "tab:orange", "tab:brown", "tab:pink"]


def _style(label: str, k: int) -> tuple[str, str]:
    return _STYLE.get(label, (_ALPHA_COLOURS[k % len(_ALPHA_COLOURS)], "-"))


def fig6(scenario: Setup, traces: list[Trace], ideal: Trace, out: Path, magnify: float = 20.0,
         width_axis=(0.0, 1.0, 0.0), bands: dict | None = None) -> Path:
    """Exp1 paths (top left), the same with the deviation from the ideal path magnified
    ``magnify`` times (top right), and the position error against the ideal motion (bottom;
    with ``bands`` the range over the plant seeds shaded, see ``Scenario.figures``); paths
    are drawn in the plane of ``width_axis`` (3,) (horizontal) and world z."""
    u = np.asarray(width_axis, dtype=float)
    fig = plt.figure(figsize=(12, 9))
    gs = fig.add_gridspec(2, 2, height_ratios=[1.1, 1])
    ax0, axm, ax1 = fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[0, 1]), fig.add_subplot(gs[1, :])
    des = scenario.path.sample_many(ideal.t)
    for ax in (ax0, axm):
        ax.plot(des @ u, des[:, 2], color="orange", ls="--", lw=1.5, label="desired")
        ax.plot(ideal.p @ u, ideal.p[:, 2], color="tab:gray", lw=3, alpha=0.4, label="ideal")
    for k, tr in enumerate(traces):
        c, ls = _style(tr.spec.label, k)
        n = min(len(tr.p), len(ideal.p))
        mag = ideal.p[:n] + magnify * (tr.p[:n] - ideal.p[:n])
        ax0.plot(tr.p @ u, tr.p[:, 2], color=c, ls=ls, lw=1.1, label=tr.spec.label)
        axm.plot(mag @ u, mag[:, 2], color=c, ls=ls, lw=1.0, label=tr.spec.label)
        e = position_error(tr.p[:n], ideal.p[:n]) * 1e3
        ax1.plot(tr.t[:n], np.maximum(e, 1e-3), color=c, ls=ls, lw=1.0, label=tr.spec.label)
        if bands and tr.spec.label in bands:
            tb, lo, hi = bands[tr.spec.label][:3]
            ax1.fill_between(tb, np.maximum(lo * 1e3, 1e-3), np.maximum(hi * 1e3, 1e-3), color=c, alpha=0.2, lw=0)
    for ax, title in ((ax0, "TCP path in the rectangle's plane"),
                      (axm, f"deviation from the ideal path x{magnify:g}")):
        ax.set_xlabel("y [m]")
        ax.set_ylabel("z [m]")
        ax.set_aspect("equal", adjustable="box")
        ax.set_title(f"{scenario.name}: {title}")
    ax0.legend(fontsize=7, ncol=2, loc="center")
    (ylo, yhi), (zlo, zhi) = (float(np.min(des @ u)), float(np.max(des @ u))), (float(des[:, 2].min()), float(des[:, 2].max()))
    axm.set_xlim(ylo - 0.04, yhi + 0.04)  # large deviations (none) leave the frame
    axm.set_ylim(zlo - 0.04, zhi + 0.04)
    ax1.set_yscale("log")
    ax1.set_ylim(bottom=1e-2)
    ax1.set_xlabel("t [s]")
    ax1.set_ylabel("position error to ideal [mm]" + ("\n(shaded: range over the plant seeds)" if bands else ""))
    ax1.grid(True, which="both", alpha=0.3)
    ax1.legend(fontsize=8, ncol=4)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def _plate_box(ax, scenario: Setup) -> None:
    if scenario.plate is None:
        return
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    c, h = scenario.plate.pos, scenario.plate.half_size
    x0, x1, y0, y1, z = c[0] - h[0], c[0] + h[0], c[1] - h[1], c[1] + h[1], c[2] + h[2]
    ax.add_collection3d(Poly3DCollection([[(x0, y0, z), (x1, y0, z), (x1, y1, z), (x0, y1, z)]],
                                         facecolor="tab:cyan", alpha=0.3, edgecolor="tab:blue"))


def _shade(ax, windows) -> None:
    for t0, t1, _kind in windows:
        ax.axvspan(t0, t1, color="gold", alpha=0.3, lw=0)


def fig7(scenario: Setup, tr: Trace, out: Path, band=None) -> Path:
    """Exp2 figure for one run → ``out``; ``band`` (t, err_lo, err_hi, p_lo, p_hi): the range
    of the TCP position over the plant seeds, shaded in (b)."""
    windows = scenario.interaction_windows(tr.t, tr.plate_force)
    fig = plt.figure(figsize=(12, 9))
    ax = fig.add_subplot(2, 2, 1, projection="3d")
    ax.plot(*tr.p_des.T, color="orange", ls="--", lw=1.2, label="desired")
    ax.plot(*tr.p.T, color="tab:blue", lw=1.2, label="robot")
    _plate_box(ax, scenario)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(f"(a) {scenario.name} {tr.spec.label}: TCP path and plate")
    ax.legend(fontsize=8)
    ax = fig.add_subplot(2, 2, 2)
    for k, axis in enumerate("xyz"):
        c = ("tab:red", "tab:green", "tab:blue")[k]
        ax.plot(tr.t, tr.p[:, k], color=c, lw=1.1, label=axis)
        ax.plot(tr.t, tr.p_des[:, k], color=c, lw=0.9, ls="--")
        if band is not None:
            ax.fill_between(band[0], band[3][:, k], band[4][:, k], color=c, alpha=0.25, lw=0)
    _shade(ax, windows)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("TCP position [m] (dashed: desired)")
    ax.set_title("(b) position; gold: plate contact and push" + ("; bands: range over seeds" if band is not None else ""))
    ax.legend(fontsize=8)
    for j, pos in ((0, 3), (1, 4)):
        ax = fig.add_subplot(2, 2, pos)
        name = tr.joint_names[j]
        ax.plot(tr.t, tr.tau_a[:, j], color="tab:blue", lw=1.0, label=r"$\tau_a$")
        ax.plot(tr.t, tr.to_real[:, j], color="tab:red", lw=0.8, label=r"$(I-\Lambda)\tau_a$ (to real)")
        b = np.where(np.isfinite(tr.bound[:, j]), tr.bound[:, j], np.nan)
        if np.isfinite(b).any():
            ax.plot(tr.t, b, color="black", ls="--", lw=0.8, label=r"$\pm f(\dot q)$")
            ax.plot(tr.t, -b, color="black", ls="--", lw=0.8)
        else:
            ax.plot([], [], color="black", ls="--", lw=0.8, label=r"$f = \infty$ (unbounded)")
        _shade(ax, windows)
        lim = float(np.nanmax(np.abs(tr.tau_a[:, j]))) if len(tr.t) else 1.0
        bmax = float(np.nanmax(b)) if np.isfinite(b).any() else 0.0
        top = 1.15 * max(lim, bmax, 1e-3)
        ax.set_ylim(-top, top)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("[N m]")
        ax.set_title(f"({'cd'[j]}) compensation, joint {j + 1} ({name})")
        ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
