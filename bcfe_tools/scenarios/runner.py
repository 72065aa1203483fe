"""`bcfe run` as a library call: resolve the config, run every planned run (optionally in
worker processes), compute metrics, write ``metrics.json``, ``metrics.md``, figures and
per-run traces into ``runs/<stamp>/run/`` (staged: nothing is left half-written).
"""
from __future__ import annotations

import functools
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from bcfe_tools.errors import ConfigError, RunError, SimulationError
from bcfe_tools.jsonio import dumps
from bcfe_tools.runs import check_output, default_out, latest_stage, staged_output
from bcfe_tools.scenarios.base import Setup
from bcfe_tools.scenarios.registry import build_scenario, get_scenario
from bcfe_tools.scenarios.report import expectations, markdown, run_metrics
from bcfe_tools.scenarios.trace import RunSpec, Trace

Progress = Callable[[str, int, int], None]  # (run key, ticks done, ticks total)


@dataclass(frozen=True)
class RunContext:
    """Everything a worker needs to make one run (picklable).

    config_path: the bcfe.toml used (None: bundled defaults of ``robot``); profile: plant
    profile name or path; seed: plant seed (same for every run); duration: override [s];
    scenario_options: keyword arguments of :func:`build_scenario` as (name, value) pairs
    (speed, plate_intrusion, push_force, push_duration).
    """

    robot: str
    config_path: str | None
    profile: str
    seed: int
    duration: float | None = None
    scenario_options: tuple = ()

    def scenario(self, name: str, robot) -> Setup:
        """The scenario ``name`` built for ``robot`` with this context's duration and options."""
        return build_scenario(name, robot, self.duration, **dict(self.scenario_options))


def resolve_config(config: str | os.PathLike | None, root=None) -> tuple[object, Path | None]:
    """(config, path) from ``--config`` (file or folder holding bcfe.toml), else the newest
    ``runs/*/fit-bound/bcfe.toml``, else the bundled defaults (path None)."""
    from bcfe_tools.config import default_config, load_config

    if config is not None:
        p = Path(config).expanduser()
        if p.is_dir():
            p = p / "bcfe.toml"
        if not p.is_file():
            raise ConfigError(f"{p}: controller config not found (expected a bcfe.toml file or a folder holding one)")
        return load_config(p), p
    try:
        p = latest_stage("fit-bound", root=root, required_file="bcfe.toml") / "bcfe.toml"
    except RunError:
        return default_config("indy7"), None
    return load_config(p), p


@functools.lru_cache(maxsize=2)
def _load(ctx: RunContext):
    """(robot, config, profile) of ``ctx``, loaded once per process and set of runs
    (:func:`execute` and :func:`prepare` clear the cache, so an edited file is reread)."""
    from bcfe_tools.config import default_config, load_config
    from bcfe_tools.plant import load_profile
    from bcfe_tools.robot import load_robot

    robot = load_robot(ctx.robot)
    cfg = default_config(ctx.robot) if ctx.config_path is None else load_config(ctx.config_path)
    return robot, cfg, load_profile(ctx.profile)


def _one(job: tuple[RunContext, RunSpec]) -> Trace:
    """One run (a :func:`~bcfe_tools.parallel.parallel_map` job, here or in a worker)."""
    from bcfe_tools.parallel import report
    from bcfe_tools.scenarios.simulate import simulate

    ctx, spec = job
    robot, cfg, profile = _load(ctx)
    return simulate(spec, ctx.scenario(spec.scenario, robot), robot, cfg, profile, ctx.seed, on_tick=report)


def execute(runs: list[RunSpec], ctx: RunContext, workers: int = 1,
            on_progress: Progress | None = None) -> dict[str, Trace]:
    """Simulate ``runs``; ``workers`` > 1 uses that many spawned processes. → {key: Trace}."""
    from bcfe_tools.parallel import parallel_map

    _load.cache_clear()
    tick = None if on_progress is None else (lambda i, k, n, _text: on_progress(runs[i].key, k, n))
    traces = parallel_map(_one, [(ctx, spec) for spec in runs], workers=workers, label="run", progress=tick)
    return {spec.key: tr for spec, tr in zip(runs, traces)}


@dataclass(frozen=True)
class RunOutcome:
    """Where the outputs went, the metric entries, the checks and the figures written."""

    out: Path
    entries: list
    checks: list
    figures: list
    warnings: tuple = ()
    diverged: dict = field(default_factory=dict)


def diverged_runs(traces: dict[str, Trace], entries: list[dict]) -> dict[str, str]:
    """{run key: why} for every run, the ideal ones included, that diverged (:mod:`.divergence`)."""
    from bcfe_tools.scenarios.divergence import divergence

    by_key = {f"{e['scenario']}/{e['run']}": e for e in entries}
    out = {k: divergence(tr, by_key.get(k)) for k, tr in traces.items()}
    return {k: why for k, why in out.items() if why is not None}


def write_outputs(out_dir: Path, ctx: RunContext, scenarios: dict[str, Setup],
                  traces: dict[str, Trace], config_label: str, save_traces: bool = True) -> tuple[list, list, list]:
    """Metrics, table, figures and (``save_traces``) traces into ``out_dir`` (an already-staged folder)."""
    entries, figs = [], []
    for name, sc in scenarios.items():
        ideal = traces[f"{name}/ideal"]
        runs = [tr for k, tr in traces.items() if k.startswith(f"{name}/") and not tr.spec.ideal]
        entries += [run_metrics(sc, tr, ideal) for tr in runs]
        figs += get_scenario(name).figures(sc, runs, ideal, out_dir)
    _, cfg, _ = _load(ctx)
    bounds = {j: {"velocity_rad_s": cfg.bound[j].velocity.tolist(), "value_n_m": cfg.bound[j].value.tolist()}
              for j in cfg.joint_names}
    checks = expectations(entries, fitted_is_constant=all(len(b["value_n_m"]) == 1 for b in bounds.values()))
    diverged = diverged_runs(traces, entries)
    for e in entries:
        e["diverged"] = diverged.get(f"{e['scenario']}/{e['run']}")
    if save_traces:  # about 4.5 MB per run
        (out_dir / "traces").mkdir()
        for tr in traces.values():
            tr.to_frame().to_parquet(out_dir / "traces" / f"{tr.spec.scenario}_{tr.spec.label}.parquet")
    doc = {"robot": ctx.robot, "config": config_label, "plant_profile": ctx.profile, "seed": ctx.seed,
           "scenario_options": dict(ctx.scenario_options), "config_bound": bounds,
           "scenarios": {n: sc.describe() for n, sc in scenarios.items()},
           "runs": entries, "expectations": [c._asdict() for c in checks],
           "warnings": collect_warnings(traces), "diverged": diverged}
    (out_dir / "metrics.json").write_text(dumps(doc, default=_json_default) + "\n")
    (out_dir / "metrics.md").write_text(markdown(entries, checks))
    return entries, checks, [out_dir / f.name for f in figs]


def collect_warnings(traces: dict[str, Trace]) -> list[str]:
    """Distinct controller warnings over all runs, each once, in order of appearance, then
    the runs whose fault latch held for a few ticks."""
    from bcfe_tools.scenarios.divergence import fault_warning

    held = [fault_warning(tr) for tr in traces.values()]
    return list(dict.fromkeys(w for tr in traces.values() for w in tr.warnings)) + [w for w in held if w]


def _json_default(o):
    import numpy as np

    if isinstance(o, np.ndarray | np.generic):
        return o.tolist()
    if isinstance(o, tuple):
        return list(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


@dataclass(frozen=True)
class Prepared:
    """A checked set of runs, ready to simulate: nothing of it has run yet."""

    runs: list
    ctx: RunContext
    scenarios: dict
    out: Path
    config_label: str
    save_traces: bool = True
    overwrite: bool = False


def prepare(runs: list[RunSpec], config=None, out=None, profile: str | None = None, seed: int = 0,
            duration: float | None = None, root=None, save_traces: bool = True, overwrite: bool = False,
            **scenario_options) -> Prepared:
    """Resolve the config and output folder and build the scenarios, raising any BcfeError
    (bad config, profile, option, output folder: :func:`~bcfe_tools.runs.check_output`)
    before anything is simulated. ``scenario_options`` go to :func:`build_scenario` (None
    values are dropped); ``overwrite`` lets ``out`` replace a previous run output."""
    cfg, cfg_path = resolve_config(config, root)
    if profile is None:  # the robot's bundled profile, else the generic one (docs/robots.md)
        from bcfe_tools.robots.defaults import profile_for

        profile = profile_for(cfg.robot, None)
    ctx = RunContext(robot=cfg.robot, config_path=None if cfg_path is None else str(cfg_path.resolve()),
                     profile=profile, seed=int(seed), duration=duration,
                     scenario_options=tuple((k, tuple(v) if isinstance(v, list) else v)
                                            for k, v in scenario_options.items() if v is not None))
    from bcfe_tools.robot import load_robot

    robot = load_robot(ctx.robot)
    scenarios = {n: ctx.scenario(n, robot) for n in dict.fromkeys(r.scenario for r in runs)}
    _load.cache_clear()
    from bcfe_tools.plant.plant import plant_steps_per_period

    _, cfg_, prof_ = _load(ctx)  # fail fast on a bad profile before spawning workers
    plant_steps_per_period(prof_, cfg_.control_rate_hz)  # and on a rate the plant cannot run (issue 9 D5)
    out_path = out if out is not None else default_out("run", None if cfg_path is None else cfg_path.parent, root,
                                                       overwrite)
    out_path = check_output(out_path, "run", overwrite)
    label = "bundled defaults" if cfg_path is None else str(cfg_path)
    return Prepared(list(runs), ctx, scenarios, out_path, label, save_traces, overwrite)


def run_prepared(prep: Prepared, workers: int = 1, on_progress: Progress | None = None) -> RunOutcome:
    """Simulate a :class:`Prepared` set and write its outputs (staged) → the outcome."""
    traces = execute(prep.runs, prep.ctx, workers, on_progress)
    with staged_output(prep.out, "run", prep.overwrite) as tmp:
        entries, checks, figs = write_outputs(tmp, prep.ctx, prep.scenarios, traces, prep.config_label,
                                             prep.save_traces)
    outcome = RunOutcome(prep.out, entries, checks, [prep.out / f.name for f in figs],
                         tuple(collect_warnings(traces)), diverged_runs(traces, entries))
    if outcome.diverged:  # written for inspection, but these numbers are not results
        raise SimulationError(f"{len(outcome.diverged)} of {len(traces)} runs diverged: "
                              + "; ".join(f"{k}: {why}" for k, why in outcome.diverged.items())
                              + f" (outputs written to {prep.out} for inspection, marked 'diverged' in metrics.json)")
    return outcome


def run_experiments(runs: list[RunSpec], config=None, out=None, profile: str | None = None, seed: int = 0,
                    duration: float | None = None, workers: int = 1, on_progress: Progress | None = None,
                    root=None, overwrite: bool = False, **scenario_options) -> RunOutcome:
    """:func:`prepare` then :func:`run_prepared`: what `bcfe run` does."""
    if workers < 1:
        raise RunError(f"--workers must be >= 1, got {workers}")
    prep = prepare(runs, config, out, profile, seed, duration, root, overwrite=overwrite, **scenario_options)
    return run_prepared(prep, workers, on_progress)
