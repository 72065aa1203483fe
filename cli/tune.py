"""`bcfe tune`: choose the compensation bound on the tracking–compliance Pareto front from
families of bounds (constant α·w, fitted f(q̇) at several settings, f(q̇) scaled per joint
group), evaluated over seeds on the registered scenarios that measure the study's objectives
(tracking, compliance), locally or on a Ray cluster; their options come from the registry."""
from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich import box
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from bcfe_cli._common import console
from bcfe_cli.scenario_options import WithScenarioOptions
from bcfe_tools.parallel import default_workers


def tune(
    folder: Annotated[Path | None, typer.Argument(help="fit-bound run folder (or its bcfe.toml); default: the newest "
                                                  "runs/*/fit-bound.")] = None,
    seeds: Annotated[int, typer.Option(help="Plant seeds per candidate and scenario (0..N-1).")] = 3,
    out: Annotated[Path | None, typer.Option(help="Output folder (default: runs/<stamp>/tune beside the fit-bound "
                                             "folder).")] = None,
    workers: Annotated[int | None, typer.Option(help="Parallel runs: local processes, or CPUs of a new local Ray "
                                               "instance (default: $BCFE_WORKERS, else the CPUs this process may "
                                               "use, at most 8).", show_default=False)] = None,
    engine: Annotated[str, typer.Option(help="local (processes on this machine) or ray (pip install 'bcfe[ray]').")] = "local",
    address: Annotated[str | None, typer.Option(help="--engine ray: address of a running Ray cluster, e.g. "
                                                "HEAD:6379 or 'auto' (default: start a local instance).")] = None,
    max_force: Annotated[float | None, typer.Option(help="Requirement: peak plate force at most this, in N; "
                                                    "chooses the best tracking that meets it.")] = None,
    max_tracking_error: Annotated[float | None, typer.Option(
        help="Requirement: tracking RMS error at most this, in mm; chooses the lowest force that meets it.")] = None,
    max_return_time: Annotated[float | None, typer.Option(
        help="Requirement: after the push's release the TCP is back within 2 mm of the ideal motion within this "
             "many seconds, in every seed and variation; a candidate that is not is neither on the front nor "
             "chosen (default: 0.3 s, the return `bcfe run` expects of the fitted bound; inf: no requirement).",
        show_default=False)] = None,
    n_alpha: Annotated[int, typer.Option(help="Coarse grid size of the constant bound α (plus 5, 10, 15, 30).")] = 8,
    refine: Annotated[int, typer.Option(help="Rounds of α refinement next to the front points.")] = 2,
    families: Annotated[str, typer.Option(help="Candidate families, comma-separated: alpha, fitted, scaled.")] =
        "alpha,fitted,scaled",
    fit_settings: Annotated[str, typer.Option(help="Fitted family: coverage:margin pairs, comma-separated.")] =
        "0.95:1,0.99:1,0.99:1.2,0.999:1.5",
    profile: Annotated[str | None, typer.Option(help="Plant profile: bundled name or .toml path (default: the "
                                                "config's robot's <robot>_default, else the generic profile of "
                                                "`bcfe init-robot`, as `bcfe run`).")] = None,
    payload: Annotated[str, typer.Option(help="Variations: unmodelled payloads at the TCP in kg, comma-separated "
                                         "(as `bcfe run --payload`), e.g. 0,3.5,7.")] = "0",
    friction_scale: Annotated[str, typer.Option(help="Variations: the plant's friction x these, comma-separated "
                                                "(as `bcfe run --friction-scale`), e.g. 0.7,1,1.5.")] = "1",
    model_error: Annotated[str, typer.Option(help="Variations: the model's link masses x (1 + these), "
                                             "comma-separated (as `bcfe run --model-error`), e.g. 0,0.2. Every "
                                             "candidate runs every combination at every seed.")] = "0",
    cache: Annotated[bool, typer.Option(help="Reuse finished runs from the run cache (and store new ones).")] = True,
    cache_dir: Annotated[Path | None, typer.Option(help="Run cache folder (default: runs/cache/tune).")] = None,
    overwrite: Annotated[bool, typer.Option(help="Replace --out when it holds a previous `bcfe tune` output (never "
                                            "a folder bcfe did not write).")] = False,
    all_rows: Annotated[bool, typer.Option("--all", help="Print every candidate, not only the front and the marked "
                                           "points.")] = False,
    **scenario_options,
) -> None:
    """Evaluate bound candidates, find the Pareto front, write pareto.parquet, pareto.png and the chosen bcfe.toml."""
    from bcfe_tools.studies.adapter import StudyScenarios
    from bcfe_tools.studies.report import HEADER, row_cells, selected_rows
    from bcfe_tools.studies.parsing import parse_fit_settings, parse_list, variation_grid
    from bcfe_tools.studies.objectives import MAX_RETURN_S
    from bcfe_tools.studies.settings import StudySettings
    from bcfe_tools.studies.tune import run_study
    from bcfe_tools.studies.writing import reproduce_commands, seeds_note

    variations = variation_grid(parse_list(payload, "--payload"), parse_list(friction_scale, "--friction-scale"),
                                parse_list(model_error, "--model-error"))
    settings = StudySettings(seeds=seeds, n_alpha=n_alpha, refine=refine, fit_settings=parse_fit_settings(fit_settings),
                             families=tuple(f.strip() for f in families.split(",") if f.strip()),
                             options=StudyScenarios(**scenario_options),
                             profile=profile, variations=variations,
                             max_return_s=MAX_RETURN_S if max_return_time is None else max_return_time)
    workers = default_workers() if workers is None else workers
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[note]}"),
                  TimeElapsedColumn(), console=console, transient=False) as bar:
        task = bar.add_task("runs", total=None, note="")

        def progress(done: int, total: int, cached: int) -> None:
            bar.update(task, completed=done, total=total, note=f"({cached} from the cache)")

        study = run_study(folder, out, settings, workers=workers, engine=engine, address=address,
                          max_force=max_force, max_tracking=None if max_tracking_error is None else max_tracking_error / 1e3,
                          cache=(cache_dir if cache_dir is not None else True) if cache else None, on_progress=progress, overwrite=overwrite)
    t = study.table
    table = Table(title=f"bcfe tune: {len(t)} candidates, {int(t.on_front.sum())} on the front "
                  f"({study.n_runs} runs, {study.n_cached} from the cache)", title_justify="left", box=box.SIMPLE_HEAD)
    for h in HEADER:
        table.add_column(escape(h), justify="left" if h in ("candidate", "family", "marks") else "right")
    rows = selected_rows(t, all_rows)
    for _, r in rows.assign(_f=~rows.on_front).sort_values(["_f", "tracking_rms_m"], kind="stable").iterrows():
        table.add_row(*map(escape, row_cells(r)))
    console.print(table)
    chosen = t.iloc[study.choice.index]
    for note in study.notes:
        console.print(f"note: {escape(note)}", highlight=False, soft_wrap=True)
    console.print(f"note: {seeds_note(study)}", highlight=False)
    console.print(f"constant α·w stops binding in the tracking runs above α = {study.alpha_free:.1f} N m (unbounded NRIC's "
                  "largest |τ_a,i|/w_i)", highlight=False)
    console.print(f"[bold]chosen:[/] {escape(chosen.candidate)} — {chosen.tracking_rms_m * 1e3:.3f} mm, "
                  f"{chosen.peak_plate_force_n:.1f} N: {escape(study.choice.reason)}", highlight=False)
    for cmd in reproduce_commands(study, study.out):
        console.print(f"reproduce: {escape(cmd)}", highlight=False, soft_wrap=True)
    console.print(f"wrote {study.out}/bcfe.toml, pareto.parquet, pareto.png, table.md, study.json, candidates/",
                  highlight=False, soft_wrap=True)


def _option_specs():
    from bcfe_tools.studies.adapter import study_option_specs

    return study_option_specs()


#: the command Typer registers: `tune` with the study scenarios' options (their study defaults)
command = WithScenarioOptions("tune", tune, _option_specs)
