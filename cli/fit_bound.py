"""`bcfe fit-bound`: velocity-dependent compensation bounds f_i(|q̇|) from the identification
residuals (or the paper's constant α·w), written with the gains into one ``bcfe.toml``."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from bcfe_cli._common import console
from bcfe_tools.bounds.noise import NOISE_WINDOW_S
from bcfe_tools.bounds.near_rest import DEFAULT_DEFICIT
from bcfe_tools.friction import MODELS


def _v(x: float) -> str:
    return "∞" if math.isinf(x) else f"{x:.3g}"


def fit_bound(
    folder: Annotated[Path | None, typer.Argument(help="Identification run folder (default: the newest "
                                                  "runs/*/identify holding residuals.parquet).")] = None,
    model: Annotated[str, typer.Option(help="Feed-forward model whose residuals are bounded: one of "
                                         f"{', '.join(MODELS)} (the friction models registered; asymmetric "
                                         "needs identify --asymmetric).")] = "static",
    coverage: Annotated[float, typer.Option(help="Requested fraction of samples with |residual| ≤ f, per |q̇| bin.")] = 0.99,
    margin: Annotated[float, typer.Option(help="Safety factor on the fitted envelope.")] = 1.2,
    confidence: Annotated[float, typer.Option(help="Confidence of the per-bin quantile upper bound.")] = 0.95,
    bins: Annotated[int, typer.Option(help="Initial number of log-spaced |q̇| bins (thin bins are merged).")] = 6,
    slack: Annotated[float, typer.Option(help="Merge bins until the quantile bound's rank level is ≤ coverage + "
                                         "slack·(1 − coverage); 1 = merge only where no bound exists.")] = 0.7,
    constant: Annotated[float | None, typer.Option(help="Write the paper's constant bound α·w with this α [N m] "
                                                   "instead of fitting.")] = None,
    weights: Annotated[str | None, typer.Option(help="w for --constant, one per joint (default: 1 for joints "
                                                "with at least 30 % of the largest effort limit, else 0.5; "
                                                "1,1,1,0.5,0.5,0.5 on the Indy7).")] = None,
    gains: Annotated[Path | None, typer.Option(help="bcfe.toml to take the gains and limits from (default: "
                                               "data/configs/<robot>_default.toml).")] = None,
    out: Annotated[Path | None, typer.Option(help="Output folder (default: runs/<stamp>/fit-bound beside the "
                                             "identify folder); new, empty, or a previous fit-bound output "
                                             "with --overwrite.")] = None,
    overwrite: Annotated[bool, typer.Option(help="Replace --out when it holds a previous fit-bound output.")] = False,
    plots: Annotated[bool, typer.Option(help="Write one bound_<joint>.png per joint.")] = True,
    holdout: Annotated[Path | None, typer.Option(help="Another identify folder (e.g. a sweep with another seed): "
                                                 "report the new config's coverage on its samples.")] = None,
    noise_window: Annotated[float, typer.Option(help="Bound the residual's local mean over this centred window [s]: "
                                                "the torque reading's white noise is not friction the compensation "
                                                "supplies (0: bound the raw samples).")] = NOISE_WINDOW_S,
    deficit: Annotated[str, typer.Option(help="Near rest: 'compensate' — the bound also covers what the "
                                         "feed-forward's smoothed sign withholds (up to Fc at rest) and the "
                                         "breakaway floor (1.2·Fs), sent to the real plant; 'nominal' — the bound "
                                         "covers the model's misfit only and the rest goes to the nominal plant "
                                         "(docs/bounds.md, \"Near rest\").")] = DEFAULT_DEFICIT,
    pose_term: Annotated[bool, typer.Option(help="Add the pose term to the fitted bound: the load-dependent "
                                            "Coulomb level at the joint's largest gravity load and the position "
                                            "ripple of a joint swept about one position, which the one-pose "
                                            "sweep cannot show (docs/bounds.md, \"The pose term\").")] = True,
) -> None:
    """Fit compensation bounds and write bcfe.toml for the controller."""
    from rich.markup import escape

    from bcfe_tools.bounds.pipeline import fit_bounds, parse_weights

    res = fit_bounds(folder, model=model, coverage=coverage, margin=margin, confidence=confidence, bins=bins, slack=slack,
                     constant=constant, weights=None if weights is None else parse_weights(weights), gains=gains,
                     out=out, plots=plots, holdout=holdout, overwrite=overwrite, noise_window=noise_window, deficit=deficit,
                     pose=pose_term)
    if constant is None:
        table = Table(title=f"bcfe fit-bound: achieved coverage per |q̇| bin ({model} model, requested "
                      f"{coverage:.1%} at {confidence:.0%} confidence, margin {margin:g})")
        for h in ("joint", "|q̇| bin [rad/s]", "samples", "n_eff", "quantile UCB [N m]", "bound f [N m]", "coverage"):
            table.add_column(h, justify="left" if h == "joint" else "right")
        for j, jb in res.joints.items():
            for k, b in enumerate(jb.bins):
                ucb = f"{b.quantile_ucb:.3g}" + ("" if b.certified else " (max, uncertified)")
                table.add_row(j if k == 0 else "", f"{_v(b.lo)} – {_v(b.hi)}", str(b.n), f"{b.n_eff:.0f}", ucb,
                              f"{b.f_min:.3g} – {b.f_max:.3g}", f"{b.coverage:.2%}")
        console.print(table)
        summ = Table(title="fitted bound f vs constant bounds on the same samples: mean of f over the data's "
                     "|q̇| range (uniform in |q̇| / in log |q̇| / over the samples) and its ratio to each constant "
                     "(< 1: f is lower on average)")
        for h in ("joint", "coverage", "mean f [N m]", "const., equal overall cov. [N m]", "ratio",
                  f"const., {coverage:.0%} in every bin ×margin [N m]", "ratio"):
            summ.add_column(h, justify="left" if h == "joint" else "right")
        for j, jb in res.joints.items():
            c = jb.comparison
            summ.add_row(j, f"{c.coverage:.2%}", f"{c.mean_lin:.3g} / {c.mean_log:.3g} / {c.mean_samples:.3g}",
                         f"{c.constant:.3g}", f"{c.ratio_lin:.2f} / {c.ratio_log:.2f} / {c.ratio_samples:.2f}",
                         f"{c.constant_bins:.3g}",
                         f"{c.ratio_bins_lin:.2f} / {c.ratio_bins_log:.2f} / {c.ratio_bins_samples:.2f}")
        console.print(summ)
        for j, jb in res.joints.items():
            if not jb.fit.certified:
                console.print(f"[yellow]warning:[/] {j}: too few effective samples for a {coverage:.1%} bound at "
                              f"{confidence:.0%} confidence; the sample maximum was used (longer sweeps help)")
    else:
        for j, jb in res.joints.items():
            console.print(f"{j}: constant bound {jb.table.value[0]:.4g} N m covers {jb.coverage:.2%} of the residuals")
    if res.held_out is not None:
        ht = Table(title=f"held-out coverage on {holdout} (residuals against this config's feed-forward)")
        for h in ("joint", "samples", "coverage", "worst bin (≥ 1 % of samples)", "its |q̇| range [rad/s]"):
            ht.add_column(h, justify="left" if h == "joint" else "right")
        for j, h in res.held_out.items():
            rng = "" if h.worst_edges is None else f"{_v(h.worst_edges[0])} – {_v(h.worst_edges[1])}"
            worst = "" if math.isnan(h.worst_bin) else f"{h.worst_bin:.2%}"
            ht.add_row(j, str(h.n), f"{h.coverage:.2%}", worst, rng)
        console.print(ht)
    for note in res.notes:
        console.print(f"[yellow]warning:[/] {escape(note)}")
    if res.kept_default:
        console.print(f"[yellow]note:[/] not identified, feed-forward kept from the gains file: {', '.join(res.kept_default)}")
    console.print(f"wrote {res.out / 'bcfe.toml'}", highlight=False, soft_wrap=True)
