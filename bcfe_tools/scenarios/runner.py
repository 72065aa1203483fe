"""`bcfe run` as a library call: resolve the config, run every planned run over N plant
seeds (optionally in worker processes), compute metrics per seed and their medians and
intervals (:mod:`.stats`), write ``metrics.json``, ``metrics.md``, figures and the first
seed's traces into ``runs/<stamp>/run/`` (staged: nothing is left half-written).
"""
from __future__ import annotations

import functools
import inspect
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bcfe_tools.errors import ConfigError, ModelError, RunError, SimulationError
from bcfe_tools.jsonio import dumps
from bcfe_tools.runs import check_output, default_out, latest_stage, staged_output
from bcfe_tools.scenarios.base import Setup
from bcfe_tools.scenarios.registry import build_scenario, get_scenario
from bcfe_tools.scenarios.report import expectations, markdown, run_metrics
from bcfe_tools.scenarios.stats import aggregate, checks_across_intervals
from bcfe_tools.scenarios.trace import RunSpec, Trace

#: Default number of plant seeds per run (`bcfe run --seeds`).
DEFAULT_SEEDS = 5
#: Samples kept per seed for the figures' bands (the signals are decimated to at most this).
BAND_SAMPLES = 3000

Progress = Callable[[str, int, int], None]  # (run key, ticks done, ticks total)


@dataclass(frozen=True)
class RunContext:
    """Everything a worker needs to make one run (picklable).

    config_path: the bcfe.toml used (None: bundled defaults of ``robot``); profile: plant
    profile name or path; seed: the first plant seed, n_seeds: how many (seeds seed,
    seed + 1, …; every run uses the same seeds); duration: override [s];
    scenario_options: keyword arguments of :func:`build_scenario` as (name, value) pairs
    (speed, plate_intrusion, push_force, push_duration, push_ramp); payload_kg: unmodelled mass at
    the TCP of the plant [kg]; friction_scale: the plant's friction × this [-];
    model_error: the controller model's link masses and inertias × (1 + this) [-];
    tcp: the TCP frame (None: the model's default, :mod:`bcfe_tools.robots.tcp`).
    """

    robot: str
    config_path: str | None
    profile: str
    seed: int
    duration: float | None = None
    scenario_options: tuple = ()
    n_seeds: int = 1
    payload_kg: float = 0.0
    friction_scale: float = 1.0
    model_error: float = 0.0
    tcp: str | None = None

    @property
    def seeds(self) -> tuple[int, ...]:
        """The plant seeds every run is made with."""
        return tuple(self.seed + i for i in range(self.n_seeds))

    @property
    def robustness(self) -> dict:
        """The robustness options as metrics columns (SI units)."""
        return {"payload_kg": self.payload_kg, "friction_scale": self.friction_scale,
                "model_error": self.model_error}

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

    robot = load_robot(ctx.robot, tcp=ctx.tcp)
    cfg = default_config(ctx.robot) if ctx.config_path is None else load_config(ctx.config_path)
    profile = load_profile(ctx.profile)
    if ctx.friction_scale != 1.0:
        profile = profile.with_drive(friction_scale=profile.drive.friction_scale * ctx.friction_scale)
    return robot, cfg, profile


@dataclass(frozen=True)
class SeedResult:
    """One run at one seed as a worker returns it: its metrics entry, its trace (first seed
    only, else None), its warnings, and decimated signals for the figures' bands: t_band
    (B,) [s], err_band (B,) position error to the ideal motion [m], p_band (B, 3) [m]."""

    key: str
    seed: int
    entry: dict | None
    trace: Trace | None
    warnings: tuple
    t_band: object = None
    err_band: object = None
    p_band: object = None
    diverged: str | None = None
    fault_note: str | None = None


@functools.lru_cache(maxsize=2)
def _rigid_body(path):
    from bcfe_tools.dynamics import RigidBody
    from bcfe_tools.robot import load_robot

    return RigidBody(load_robot(path))


_IDEALS: dict = {}  # per process: (ctx, scenario) -> ideal Trace (seed-independent)


def _ideal(ctx: RunContext, name: str, robot, cfg, profile) -> Trace:
    from bcfe_tools.scenarios.simulate import simulate
    from bcfe_tools.scenarios.trace import ideal_run

    key = (ctx, name)
    if key not in _IDEALS:
        _IDEALS[key] = simulate(ideal_run(name), ctx.scenario(name, robot), robot, cfg, profile, ctx.seed)
    return _IDEALS[key]


def _one(ctx: RunContext, spec: RunSpec, seed: int, keep_trace: bool, tick=None) -> SeedResult:
    """Simulate ``spec`` at ``seed`` and compute its metrics against the ideal motion (made
    once per process); ``tick(k, n)`` reports progress."""
    import numpy as np

    from bcfe_tools.scenarios.metrics import position_error
    from bcfe_tools.scenarios.simulate import simulate

    from bcfe_tools.scenarios.divergence import divergence, fault_warning

    robot, cfg, profile = _load(ctx)
    if spec.ideal:
        tr = _ideal(ctx, spec.scenario, robot, cfg, profile)
        return SeedResult(spec.key, seed, None, tr, tr.warnings, diverged=divergence(tr), fault_note=fault_warning(tr))
    setup = ctx.scenario(spec.scenario, robot)
    tr = simulate(spec, setup, robot, cfg, profile, seed, on_tick=tick, payload_kg=ctx.payload_kg,
                  model_error=ctx.model_error)
    ideal = _ideal(ctx, spec.scenario, robot, cfg, profile)
    entry = {**run_metrics(setup, tr, ideal), **ctx.robustness, "seed": seed}
    if setup.plate is not None or setup.push is not None:
        from bcfe_tools.scenarios.passivity import port_energy, storage

        tg = cfg.task_gains
        S = storage(_rigid_body(robot.path), np.asarray(tg.K_d) / np.asarray(tg.M_d), tr.q, tr.dq, tr.p, tr.R, tr.p_des, setup.R)
        entry.update(port_energy(tr.t, tr.port_power, S)._asdict())
    n = min(len(tr.t), len(ideal.t))
    step = max(1, n // BAND_SAMPLES)
    err = position_error(tr.p[:n], ideal.p[:n])[::step]
    return SeedResult(spec.key, seed, entry, tr if keep_trace else None, tr.warnings,
                      np.asarray(tr.t[:n:step]), np.asarray(err), np.asarray(tr.p[:n:step]),
                      divergence(tr, entry), fault_warning(tr))


def _job(job: tuple[RunContext, RunSpec, int, bool]) -> SeedResult:
    """One run at one seed (a :func:`~bcfe_tools.parallel.parallel_map` job, here or in a worker)."""
    from bcfe_tools.parallel import report

    ctx, spec, seed, keep = job
    return _one(ctx, spec, seed, keep, report)


def _jobs(runs: list[RunSpec], ctx: RunContext) -> list[tuple[RunContext, RunSpec, int, bool]]:
    """(ctx, spec, seed, keep its trace): the ideal motions once (noise-free: no seed), every
    other run at every seed, the first seed's trace kept."""
    out = []
    for spec in runs:
        seeds = ctx.seeds[:1] if spec.ideal else ctx.seeds
        out += [(ctx, spec, s, i == 0) for i, s in enumerate(seeds)]
    return out


def execute(runs: list[RunSpec], ctx: RunContext, workers: int = 1,
            on_progress: Progress | None = None) -> dict[str, list[SeedResult]]:
    """Simulate ``runs`` at every seed of ``ctx``; ``workers`` > 1 spreads the (run, seed)
    jobs over that many spawned processes. → {run key: [SeedResult per seed, in seed order]}.
    ``on_progress(key, done, total)`` sums a run's progress over its seeds."""
    from bcfe_tools.parallel import parallel_map

    _load.cache_clear()
    _IDEALS.clear()
    jobs = _jobs(runs, ctx)
    share: dict[str, dict[int, float]] = {spec.key: {} for spec in runs}
    count = {spec.key: sum(1 for j in jobs if j[1].key == spec.key) for spec in runs}

    def tick(i: int, k: int, n: int, _text: str) -> None:
        key = jobs[i][1].key
        share[key][i] = k / max(n, 1)
        on_progress(key, int(1000 * sum(share[key].values())), 1000 * count[key])

    results = parallel_map(_job, jobs, workers=workers, label="run", progress=None if on_progress is None else tick)
    out: dict[str, list[SeedResult]] = {spec.key: [] for spec in runs}
    for (_, spec, _, _), res in zip(jobs, results):
        out[spec.key].append(res)
    return out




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


def write_outputs(out_dir: Path, ctx: RunContext, scenarios: dict[str, Setup],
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
    _, cfg, _ = _load(ctx)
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


def band(results: list[SeedResult]):
    """(t, err_lo, err_hi, p_lo, p_hi) over the seeds of one run: min and max of the
    decimated position error [m] and TCP position [m] at each sample."""
    import numpy as np

    n = min(len(r.t_band) for r in results)
    err = np.array([r.err_band[:n] for r in results])
    p = np.array([r.p_band[:n] for r in results])
    return results[0].t_band[:n], err.min(axis=0), err.max(axis=0), p.min(axis=0), p.max(axis=0)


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


def check_robustness(seeds: int, payload_kg: float, friction_scale: float, model_error: float) -> None:
    """The ranges `bcfe run` accepts for --seeds (1 … 100) and the robustness variations
    (payload [kg], friction scale [-], model error [-]); RunError naming the option otherwise.
    Shared with `bcfe tune` (:mod:`bcfe_tools.studies.tune`)."""
    import math

    if isinstance(seeds, bool) or not isinstance(seeds, int) or not 1 <= seeds <= 100:
        raise RunError(f"--seeds must be a whole number in 1 … 100, got {seeds!r}")
    if not (math.isfinite(payload_kg) and 0.0 <= payload_kg <= 50.0):
        raise RunError(f"--payload must be in 0 … 50 kg, got {payload_kg}")
    if not (math.isfinite(friction_scale) and 0.0 < friction_scale <= 10.0):
        raise RunError(f"--friction-scale must be in (0, 10], got {friction_scale}")
    if not (math.isfinite(model_error) and -0.9 <= model_error <= 1.0):
        raise RunError(f"--model-error must be in -0.9 … 1 (a fraction of the link masses), got {model_error}")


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
    before anything is simulated. ``scenario_options`` go to :func:`build_scenario` (None
    values are dropped); ``overwrite`` lets ``out`` replace a previous run output;
    ``seeds``: how many plant seeds (``seed``, ``seed`` + 1, …); ``payload_kg``,
    ``friction_scale``, ``model_error``: see :class:`RunContext`; ``tcp``: the TCP frame
    (default: the config's ``tcp``, else the model's default; ModelError, one line, when
    the model has no such link or site)."""
    check_robustness(seeds, float(payload_kg), float(friction_scale), float(model_error))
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
    _load.cache_clear()
    from bcfe_tools.plant.plant import plant_steps_per_period

    _, cfg_, prof_ = _load(ctx)  # fail fast on a bad profile before spawning workers
    plant_steps_per_period(prof_, cfg_.control_rate_hz)  # and on a rate the plant cannot run
    _check_controller(robot, cfg_, [sc.q0 for sc in scenarios.values()], label)
    out_path = out if out is not None else default_out("run", None if cfg_path is None else cfg_path.parent, root,
                                                       overwrite)
    out_path = check_output(out_path, "run", overwrite)
    return Prepared(list(runs), ctx, scenarios, out_path, label, save_traces, overwrite)


def run_prepared(prep: Prepared, workers: int = 1, on_progress: Progress | None = None) -> RunOutcome:
    """Simulate a :class:`Prepared` set and write its outputs (staged) → the outcome."""
    results = execute(prep.runs, prep.ctx, workers, on_progress)
    with staged_output(prep.out, "run", prep.overwrite) as tmp:
        entries, checks, figs = write_outputs(tmp, prep.ctx, prep.scenarios, results, prep.config_label,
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
