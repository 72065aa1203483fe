"""`bcfe run` as a library call: resolve the config, run every planned run over N plant
seeds (optionally in worker processes), compute metrics per seed and their medians and
intervals (:mod:`.stats`), write ``metrics.json``, ``metrics.md``, figures and the first
seed's traces into ``runs/<stamp>/run/`` (staged: nothing is left half-written).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bcfe_tools.errors import ConfigError, ModelError, RunError, SimulationError
from bcfe_tools.runs import check_output, default_out, staged_output
from bcfe_tools.scenarios.execution import Progress, execute
from bcfe_tools.scenarios.outputs import RunOutcome, collect_warnings, diverged_runs, write_run_outputs
from bcfe_tools.scenarios.registry import check_given
from bcfe_tools.scenarios.robustness import check_robustness
from bcfe_tools.scenarios.run_context import RunContext, loaded, resolve_config
from bcfe_tools.scenarios.trace import RunSpec

__all__ = ["DEFAULT_SEEDS", "Prepared", "RunOutcome", "check_robustness", "prepare", "run_experiments",
           "run_prepared"]

#: Default number of plant seeds per run (`bcfe run --seeds`).
DEFAULT_SEEDS = 5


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


def _check_controller(robot, cfg, starts, label: str) -> None:
    """The controller's own checks of ``cfg`` on ``robot`` (magnitudes against the model, the
    sampled loop at each scenario's start pose), before any run: a ConfigError naming the
    config file, not one from inside the first (ideal) run."""
    import warnings

    from bcfe_tools.control import BoundedNric, FittedBound

    try:
        ctrl = BoundedNric(robot, cfg, FittedBound(), space="joint")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # the runs themselves report it
            for q0 in starts:
                ctrl.reset(np.asarray(q0, dtype=float))
    except ConfigError as exc:
        raise ConfigError(f"{label}: {exc}") from None


def prepare(runs: list[RunSpec], config=None, out=None, profile: str | None = None, seed: int = 0,
            duration: float | None = None, root=None, save_traces: bool = True, overwrite: bool = False,
            seeds: int = 1, payload_kg: float = 0.0, friction_scale: float = 1.0, model_error: float = 0.0,
            tcp: str | None = None, **scenario_options) -> Prepared:
    """Resolve the config and output folder and build the scenarios, raising any BcfeError
    (bad config, profile, option, output folder: :func:`~bcfe_tools.runs.check_output`)
    before anything is simulated. ``scenario_options``: each scenario gets the ones it
    declares (None values are dropped; RunError for one no planned scenario takes); ``overwrite`` lets ``out`` replace a previous run output;
    ``seeds``: how many plant seeds (``seed``, ``seed`` + 1, …); ``payload_kg``,
    ``friction_scale``, ``model_error``: see :class:`RunContext`; ``tcp``: the TCP frame
    (default: the config's ``tcp``, else the model's default; ModelError, one line, when
    the model has no such link or site)."""
    check_robustness(seeds, float(payload_kg), float(friction_scale), float(model_error))
    check_given(dict.fromkeys(r.scenario for r in runs), {k: v for k, v in scenario_options.items() if v is not None})
    cfg, cfg_path = resolve_config(config, root)
    if profile is None:  # the robot's bundled profile, else the generic one (docs/robots.md)
        from bcfe_tools.arm_defaults import profile_for

        profile = profile_for(cfg.robot, None)
    ctx = RunContext(robot=cfg.robot, config_path=None if cfg_path is None else str(cfg_path.resolve()),
                     profile=profile, seed=int(seed), duration=duration,
                     scenario_options=tuple((k, tuple(v) if isinstance(v, list) else v)
                                            for k, v in scenario_options.items() if v is not None),
                     n_seeds=int(seeds), payload_kg=float(payload_kg), friction_scale=float(friction_scale),
                     model_error=float(model_error), tcp=tcp if tcp is not None else cfg.tcp)
    from bcfe_tools.robot import load_robot

    label = "bundled defaults" if cfg_path is None else str(cfg_path)
    try:
        robot = load_robot(ctx.robot, tcp=ctx.tcp)
    except ModelError as exc:
        if tcp is None and cfg.tcp is not None:  # the frame came from the config, not from --tcp
            raise ConfigError(f"{label}: key 'tcp': " + str(exc).replace(f"--tcp '{cfg.tcp}'", f"'{cfg.tcp}'")) from None
        raise
    scenarios = {n: ctx.scenario(n, robot) for n in dict.fromkeys(r.scenario for r in runs)}
    loaded.cache_clear()
    from bcfe_tools.plant.plant import check_profile_fits

    _, cfg_, prof_ = loaded(ctx)  # fail fast on a bad profile before spawning workers:
    check_profile_fits(robot, prof_, cfg_.control_rate_hz)  # another arm's, or a rate the plant cannot run
    _check_controller(robot, cfg_, [sc.q0 for sc in scenarios.values()], label)
    out_path = out if out is not None else default_out("run", None if cfg_path is None else cfg_path.parent, root,
                                                       overwrite)
    out_path = check_output(out_path, "run", overwrite)
    return Prepared(list(runs), ctx, scenarios, out_path, label, save_traces, overwrite)


def run_prepared(prep: Prepared, workers: int = 1, on_progress: Progress | None = None) -> RunOutcome:
    """Simulate a :class:`Prepared` set and write its outputs (staged) → the outcome."""
    results = execute(prep.runs, prep.ctx, workers, on_progress)
    with staged_output(prep.out, "run", prep.overwrite) as tmp:
        entries, checks, figs = write_run_outputs(tmp, prep.ctx, prep.scenarios, results, prep.config_label,
                                             prep.save_traces)
    outcome = RunOutcome(prep.out, entries, checks, [prep.out / f.name for f in figs],
                         tuple(collect_warnings(results)), diverged_runs(results))
    if outcome.diverged:  # written for inspection, but these numbers are not results
        raise SimulationError(f"{len(outcome.diverged)} of {len(results)} runs diverged: "
                              + "; ".join(f"{k}: {why}" for k, why in outcome.diverged.items())
                              + f" (outputs written to {prep.out} for inspection, marked 'diverged' in metrics.json)")
    return outcome


def run_experiments(runs: list[RunSpec], config=None, out=None, profile: str | None = None, seed: int = 0,
                    duration: float | None = None, workers: int = 1, on_progress: Progress | None = None,
                    root=None, overwrite: bool = False, seeds: int = 1, **options) -> RunOutcome:
    """:func:`prepare` then :func:`run_prepared`: what `bcfe run` does (``options``: the
    robustness options and the scenario options of :func:`prepare`)."""
    if workers < 1:
        raise RunError(f"--workers must be >= 1, got {workers}")
    prep = prepare(runs, config, out, profile, seed, duration, root, overwrite=overwrite, seeds=seeds, **options)
    return run_prepared(prep, workers, on_progress)
