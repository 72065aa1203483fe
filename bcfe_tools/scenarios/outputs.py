"""The outputs of a `bcfe run`: metrics over the seeds (medians and intervals), the table,
the figures with the seeds' bands, the first seed's traces, and what diverged or warned
(:class:`RunOutcome`), written into an already-staged folder.
"""
from __future__ import annotations

import inspect
from dataclasses import dataclass, field
from pathlib import Path

from bcfe_tools.jsonio import dumps
from bcfe_tools.scenarios.bands import band
from bcfe_tools.scenarios.base import Setup
from bcfe_tools.scenarios.execution import SeedResult
from bcfe_tools.scenarios.registry import get_scenario
from bcfe_tools.scenarios.report import expectations, markdown
from bcfe_tools.scenarios.run_context import RunContext, loaded
from bcfe_tools.scenarios.stats import aggregate, checks_across_intervals


@dataclass(frozen=True)
class RunOutcome:
    """Where the outputs went, the metric entries, the checks and the figures written."""

    out: Path
    entries: list
    checks: list
    figures: list
    warnings: tuple = ()
    diverged: dict = field(default_factory=dict)


def diverged_runs(results: dict[str, list[SeedResult]]) -> dict[str, str]:
    """{run key: why} for every run, the ideal ones included, that diverged at some seed
    (:mod:`.divergence`, judged in the worker on each seed's full trace)."""
    out: dict[str, str] = {}
    for key, res in results.items():
        bad = [f"seed {r.seed}: {r.diverged}" for r in res if r.diverged]
        if bad:
            out[key] = "; ".join(bad)
    return out


def write_run_outputs(out_dir: Path, ctx: RunContext, scenarios: dict[str, Setup],
                  results: dict[str, list[SeedResult]], config_label: str,
                  save_traces: bool = True) -> tuple[list, list, list]:
    """Metrics (medians and intervals over the seeds), table, figures (first seed's runs with
    the seeds' bands) and (``save_traces``) the first seed's traces into ``out_dir`` (an
    already-staged folder)."""
    entries, figs = [], []
    for name, sc in scenarios.items():
        ideal = results[f"{name}/ideal"][0].trace
        keys = [k for k in results if k.startswith(f"{name}/") and not results[k][0].trace.spec.ideal]
        per_seed = [[results[k][i].entry for k in keys] for i in range(ctx.n_seeds)]
        entries += aggregate(per_seed, list(ctx.seeds)) if keys else []
        firsts = [results[k][0].trace for k in keys]
        bands = {results[k][0].trace.spec.label: band(results[k]) for k in keys}
        draw = get_scenario(name).figures
        takes_bands = "bands" in inspect.signature(draw).parameters  # scenarios may ignore the bands
        figs += draw(sc, firsts, ideal, out_dir, bands=bands) if takes_bands else draw(sc, firsts, ideal, out_dir)
    _, cfg, _ = loaded(ctx)
    bounds = {j: {"velocity_rad_s": cfg.bound[j].velocity.tolist(), "value_n_m": cfg.bound[j].value.tolist()}
              for j in cfg.joint_names}
    constant = all(len(b["value_n_m"]) == 1 for b in bounds.values())
    checks = checks_across_intervals(entries, lambda group: expectations(group, fitted_is_constant=constant))
    diverged = diverged_runs(results)
    for e in entries:
        e["diverged"] = diverged.get(f"{e['scenario']}/{e['run']}")
    if save_traces:  # about 18 MB per run at 4 kHz
        (out_dir / "traces").mkdir()
        for res in results.values():
            tr = res[0].trace
            tr.to_frame().to_parquet(out_dir / "traces" / f"{tr.spec.scenario}_{tr.spec.label}.parquet")
    doc = {"robot": ctx.robot, **({"tcp": ctx.tcp} if ctx.tcp is not None else {}), "config": config_label, "control_rate_hz": float(cfg.control_rate_hz),
           "plant_profile": ctx.profile, "seed": ctx.seed, "seeds": list(ctx.seeds), "n_seeds": ctx.n_seeds,
           "interval": "95 % order-statistic interval of the median over the seeds "
                       "(exact coverage in each run's ci_coverage; [min, max] below 6 seeds)",
           **ctx.robustness,
           "scenario_options": dict(ctx.scenario_options), "config_bound": bounds,
           "scenarios": {n: sc.describe() for n, sc in scenarios.items()},
           "runs": entries, "expectations": [c._asdict() for c in checks],
           "warnings": collect_warnings(results), "diverged": diverged}
    (out_dir / "metrics.json").write_text(dumps(doc, default=_json_default) + "\n")
    (out_dir / "metrics.md").write_text(markdown(entries, checks))
    return entries, checks, [out_dir / f.name for f in figs]


def collect_warnings(results: dict[str, list[SeedResult]]) -> list[str]:
    """Distinct controller warnings over all runs and seeds, each once, in order of
    appearance, then the runs whose fault latch held for a few ticks (with their seed)."""
    warned = [w for res in results.values() for r in res for w in r.warnings]
    held = [f"{r.fault_note} (seed {r.seed})" for res in results.values() for r in res if r.fault_note]
    return list(dict.fromkeys(warned)) + held


def _json_default(o):
    import numpy as np

    if isinstance(o, np.ndarray | np.generic):
        return o.tolist()
    if isinstance(o, tuple):
        return list(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")
