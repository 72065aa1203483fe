"""`bcfe run`: the registered scenarios (the paper's tracking and compliance experiments, and
any other registered one) on the simulated robot with the bounded NRIC controller; writes
metrics.json, metrics.md, the scenarios' figures and traces. The scenarios' own options
(``--speed``, ``--push-force``, ...) come from the registry (:mod:`bcfe_cli.scenario_options`)."""
from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich import box
from rich.markup import escape
from rich.table import Table

from bcfe_cli._common import console
from bcfe_cli.scenario_options import WithScenarioOptions
from bcfe_tools.parallel import default_workers


def run(
    config: Annotated[Path | None, typer.Option(help="bcfe.toml (or a folder holding one); default: the newest "
                                                 "runs/*/fit-bound/bcfe.toml, else the bundled defaults.")] = None,
    scenario: Annotated[str, typer.Option(help="A registered scenario or all.")] = "all",
    mode: Annotated[str | None, typer.Option(help="Only this mode: none, ff, bounded or nric.")] = None,
    alpha: Annotated[list[float] | None, typer.Option(help="Constant bound alpha*w in N m (repeatable); "
                                                       "runs mode bounded with these instead of the default set.")] = None,
    duration: Annotated[float | None, typer.Option(help="Length of every run in seconds (default: the full scenario).")] = None,
    seed: Annotated[int, typer.Option(min=0, help="First plant seed: runs use seeds SEED … SEED+N-1 (drive ripple, "
                                       "encoder jitter), the same for every run, recorded.")] = 0,
    seeds: Annotated[int, typer.Option(min=1, max=100, help="Plant seeds per run (N): each metric is the median "
                                        "over them with a 95 % interval (<key>_ci in metrics.json).")] = 5,
    payload: Annotated[float, typer.Option(help="Unmodelled payload at the plant's TCP in kg (robustness).")] = 0.0,
    friction_scale: Annotated[float, typer.Option(help="The plant's friction x this against the identified "
                                                  "model (robustness; e.g. 0.7 or 1.5).")] = 1.0,
    model_error: Annotated[float, typer.Option(help="The controller model's link masses x (1 + this) "
                                               "(robustness; e.g. 0.2).")] = 0.0,
    out: Annotated[Path | None, typer.Option(help="Output folder (default: runs/<stamp>/run beside the config's run); "
                                              "new, empty, or a previous run output with --overwrite.")] = None,
    overwrite: Annotated[bool, typer.Option(help="Replace --out when it holds a previous run output.")] = False,
    workers: Annotated[int | None, typer.Option(max=64, help="Worker processes for the runs (default: "
                                                "$BCFE_WORKERS, else the CPUs this process may use, at most 8).",
                                                show_default=False)] = None,
    profile: Annotated[str | None, typer.Option(help="Plant profile: bundled name or .toml path (default: the "
                                                "config's robot's <robot>_default, else the generic profile of "
                                                "`bcfe init-robot`).")] = None,
    tcp: Annotated[str | None, typer.Option(help="TCP frame (a link or site of the model) the scenarios place, "
                                            "control and measure; default: the config's tcp, else a 'tcp' site "
                                            "or link, a link ending in 'tcp', else the last link.")] = None,
    traces: Annotated[bool, typer.Option(help="Write every run's signals (first seed) to traces/*.parquet "
                                            "(~18 MB a run at 4 kHz).")] = True,
    **scenario_options,
) -> None:
    """Run the registered scenarios (--scenario; default all) and print the metrics table."""
    from bcfe_tools.errors import RunError
    from bcfe_tools.parallel import rich_progress
    from bcfe_tools.scenarios.plan import plan_runs
    from bcfe_tools.scenarios.report import INTERACTION, TRACKING, by_scenario, table_rows
    from bcfe_tools.scenarios.runner import prepare, run_prepared

    runs = plan_runs(scenario, mode, alpha or None)
    workers = default_workers() if workers is None else workers
    if workers < 1:
        raise RunError(f"--workers must be >= 1, got {workers}")
    prep = prepare(runs, config=config, out=out, overwrite=overwrite, profile=profile, seed=seed, duration=duration, save_traces=traces,
                   seeds=seeds, payload_kg=payload, friction_scale=friction_scale, model_error=model_error,
                   tcp=tcp, **scenario_options)
    index = {r.key: i for i, r in enumerate(runs)}
    with rich_progress([r.key for r in runs], console=console, width=22) as bar:
        outcome = run_prepared(prep, workers=workers, on_progress=lambda key, k, n: bar(index[key], k, n, ""))
    for name, group in by_scenario(outcome.entries).items():
        for keys, what in ((TRACKING, "errors against the ideal motion"), (INTERACTION, "plate and push")):
            header, rows = table_rows(group, short=True, keys=keys)
            if len(header) == 1:
                continue
            table = Table(title=f"{name}: {what}", title_justify="left", box=box.SIMPLE_HEAD)
            for h in header:
                table.add_column(escape(h), justify="left" if h == "run" else "right", no_wrap=True)
            for r in rows:
                table.add_row(*r)
            console.print(table)
    for c in outcome.checks:
        mark = "[green]yes[/]" if c.holds else "[red]NO[/]"
        console.print(f"  {mark}  {c.expected}: {c.measured}", highlight=False)
    for w in outcome.warnings:
        console.print(f"[yellow]controller warning:[/] {escape(w)}", highlight=False)
    console.print(f"wrote {outcome.out}/metrics.json, metrics.md, {len(outcome.figures)} figures"
                  + (", traces/" if traces else ""))


def _scenario_help() -> dict[str, str]:
    from bcfe_tools.scenarios.registry import SCENARIOS

    listed = "; ".join(f"{n}: {sc.summary}" for n, sc in SCENARIOS.items())
    return {"scenario": f"A registered scenario ({listed}) or all."}


def _option_specs():
    from bcfe_tools.scenarios.registry import option_table

    return [(spec._replace(default=None), takers) for spec, takers in option_table().values()]


#: the command Typer registers: `run` with every registered scenario's options
command = WithScenarioOptions("run", run, _option_specs, _scenario_help)
