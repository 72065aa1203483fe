"""The one place the study layer calls the scenario layer: one task in, one run's numbers out.

A :class:`RunTask` is self-contained and picklable (the config travels as TOML text, so a
Ray worker on another node needs bcfe installed but no shared file system). Everything that
changes when the scenario layer's API changes (registry, seeds, robustness options) changes
here only. A run here is `bcfe run`'s run of the same scenario options, seed and variation:
the same setup, simulate call and metrics (``run_metrics``), so `bcfe run` reproduces it.
"""
from __future__ import annotations

import functools
import hashlib
import json
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from bcfe_tools.errors import RunError

#: The controller modes a candidate can be run in: its config's bound f(q̇) (``bounded``,
#: the constant α·w candidates included, as their config holds α·w), or no bound (``nric``).
MODES = ("bounded", "nric")


def study_scenarios() -> tuple[str, ...]:
    """The registered scenarios a study runs: those that measure some of its objectives
    (``Scenario.study_objectives``), in registration order."""
    from bcfe_tools.scenarios.registry import SCENARIOS

    return tuple(n for n, sc in SCENARIOS.items() if sc.study_objectives)


class StudyRun(NamedTuple):
    """One kind of run a study makes of every candidate at every seed and variation: ``scenario``
    with the study's options (``probe`` False: its ``study_objectives``), or with `bcfe run`'s
    own options for the scenario's ``study_options`` (``probe`` True: its ``study_probe_objectives``)."""

    scenario: str
    probe: bool

    @property
    def key(self) -> str:
        """Its name in the study's results: the scenario, or ``<scenario>:own-options``."""
        return f"{self.scenario}:own-options" if self.probe else self.scenario


def study_runs() -> tuple[StudyRun, ...]:
    """The runs a study makes of each candidate: every study scenario, and its probe where it declares one."""
    from bcfe_tools.scenarios.registry import SCENARIOS

    out = []
    for name in study_scenarios():
        out.append(StudyRun(name, False))
        if SCENARIOS[name].study_probe_objectives:
            out.append(StudyRun(name, True))
    return tuple(out)


def objective_sources() -> dict[str, str]:
    """Objective key (and requirement, e.g. ``return_time_s``) -> the key of the study run that
    measures it (:func:`study_runs`, the first that declares it); RunError when no registered
    scenario measures one of the study's objectives."""
    from bcfe_tools.scenarios.registry import SCENARIOS
    from bcfe_tools.studies.objectives import OBJECTIVES

    out: dict[str, str] = {}
    for run in study_runs():
        for key in SCENARIOS[run.scenario].study_measures(run.probe):
            out.setdefault(key, run.key)
    missing = [k for k in OBJECTIVES if k not in out]
    if missing:
        raise RunError(f"no registered scenario measures the study objective(s) {', '.join(missing)} "
                       "(Scenario.study_objectives)")
    return out


def study_option_specs() -> list[tuple]:
    """The options of the study's scenarios as (spec, scenarios taking it) pairs (the
    registry's :func:`~bcfe_tools.scenarios.registry.option_table`), each spec's default the
    scenarios' ``study_options`` value, else None (the scenario's own default)."""
    from bcfe_tools.scenarios.registry import SCENARIOS, option_table

    names = study_scenarios()
    out = []
    for spec, takers in option_table(names).values():
        values = [SCENARIOS[n].study_options[spec.name] for n in takers if spec.name in SCENARIOS[n].study_options]
        if values:
            spec = spec._replace(default=values[0], help=f"{spec.help} The study's runs: the default shown.")
        out.append((spec if values else spec._replace(default=None), takers))
    return out


def _plain(value):
    return tuple(value) if isinstance(value, list | tuple) else value


@dataclass(frozen=True, init=False)
class StudyScenarios:
    """The scenario options of the study's runs: `bcfe run`'s runs of the study scenarios
    (:func:`study_scenarios`) with these options.

    ``StudyScenarios(**options)``: every option of the study scenarios
    (:func:`study_option_specs`), the ones not given at the scenarios' ``study_options``
    (the contact scenario's push: a triangle rising in 2 s to (0, 80, −80) N and falling
    in 2 s, so the force at which the TCP has moved 10 mm, `push_force_10mm_n`, is read off
    a slow, nearly quasi-static ramp), else None: the scenario's own default. Every run is
    exactly `bcfe run`'s with the same options (:meth:`run_options`), so `bcfe run
    --push-force 0 80 -80 --push-duration 4 --push-ramp 2` reproduces every objective.
    """

    values: tuple = ()

    def __init__(self, **options):
        specs = [spec for spec, _ in study_option_specs()]
        unknown = sorted(set(options) - {s.name for s in specs})
        if unknown:
            raise RunError(f"unknown scenario option(s) {', '.join(unknown)} of the study's scenarios "
                           f"(expected: {', '.join(s.name for s in specs)})")
        merged = {s.name: options.get(s.name, s.default) for s in specs}
        object.__setattr__(self, "values", tuple((k, _plain(v)) for k, v in merged.items()))

    def own_options(self, scenario: str) -> "StudyScenarios":
        """These options with ``scenario``'s ``study_options`` back at the scenario's defaults
        (None): `bcfe run`'s own run of it, the study's probe (:class:`StudyRun`)."""
        from bcfe_tools.scenarios.registry import SCENARIOS

        reset = set(SCENARIOS[scenario].study_options)
        out = object.__new__(StudyScenarios)
        object.__setattr__(out, "values", tuple((k, None if k in reset else v) for k, v in self.values))
        return out

    def as_dict(self) -> dict:
        """Every option (None: the scenario's default), tuples as lists (JSON)."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in self.values}

    def scenario_options(self) -> dict:
        """The options set (not None): keyword arguments of :func:`bcfe_tools.scenarios.build_scenario`
        (each scenario takes its own part, :func:`~bcfe_tools.scenarios.registry.options_for`)."""
        return {k: v for k, v in self.values if v is not None}

    def run_options(self) -> list[str]:
        """The `bcfe run` command-line options that make the same scenarios."""
        from bcfe_tools.scenarios.registry import flag

        out: list[str] = []
        for k, v in self.scenario_options().items():
            out += [flag(k), *(f"{x:g}" for x in v)] if isinstance(v, tuple) else [flag(k), f"{v:g}"]
        return out


class Variation(NamedTuple):
    """One robustness condition of the plant and model, as `bcfe run`'s options:
    payload_kg (``--payload``, unmodelled mass at the plant's TCP [kg]), friction_scale
    (``--friction-scale``, the plant's friction × this [-]), model_error (``--model-error``,
    the controller model's link masses × (1 + this) [-])."""

    payload_kg: float = 0.0
    friction_scale: float = 1.0
    model_error: float = 0.0

    @property
    def pairs(self) -> tuple:
        """The non-nominal parts as (name, value) pairs (``()`` for the nominal plant): what a
        run's cache key holds, so a nominal run is the same cache entry with or without variations."""
        return tuple((k, float(v)) for k, v, d in zip(self._fields, self, Variation()) if float(v) != d)

    @property
    def label(self) -> str:
        """``nominal`` or e.g. ``p3.5-f1.5-e0.2`` (payload, friction scale, model error)."""
        return "nominal" if not self.pairs else f"p{self.payload_kg:g}-f{self.friction_scale:g}-e{self.model_error:g}"

    def run_options(self) -> list[str]:
        """The `bcfe run` options of this variation."""
        flags = {"payload_kg": "--payload", "friction_scale": "--friction-scale", "model_error": "--model-error"}
        return [x for k, v in self.pairs for x in (flags[k], f"{v:g}")]

    @classmethod
    def from_pairs(cls, pairs) -> "Variation":
        return cls(**{k: float(v) for k, v in pairs})


NOMINAL = Variation()


@dataclass(frozen=True)
class RunTask:
    """One run of a study: a candidate's config (TOML text), mode, scenario, seed, variation.

    variation: the non-nominal (name, value) pairs of a :class:`Variation` (empty: the nominal plant).
    probe: the scenario's probe run (its ``study_probe_objectives``; ``options`` then hold
    `bcfe run`'s own values for its ``study_options``, :meth:`StudyScenarios.own_options`).
    """

    candidate: str
    config_toml: str
    mode: str
    scenario: str
    seed: int
    options: StudyScenarios = field(default_factory=StudyScenarios)
    profile: str = "indy7_default"
    variation: tuple = ()
    probe: bool = False


def config_hash(config_toml: str) -> str:
    """sha256 of a config's content (provenance and comments left out): two files that make
    the controller behave the same hash the same."""
    import tomllib

    doc = tomllib.loads(config_toml)
    doc.pop("provenance", None)
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()


@functools.lru_cache(maxsize=32)
def _loaded(config_toml: str, profile: str, friction_scale: float = 1.0):
    """(robot, config, plant profile), the profile's friction × ``friction_scale`` as `bcfe run` does."""
    import tomllib

    from bcfe_tools.config import config_from_dict
    from bcfe_tools.plant import load_profile
    from bcfe_tools.robot import load_robot

    cfg = config_from_dict(tomllib.loads(config_toml))
    prof = load_profile(profile)
    if friction_scale != 1.0:
        prof = prof.with_drive(friction_scale=prof.drive.friction_scale * friction_scale)
    return load_robot(cfg.robot, tcp=cfg.tcp), cfg, prof


def _scenario(name: str, robot, options: StudyScenarios):
    """The registered scenario ``name`` (its :class:`~bcfe_tools.scenarios.base.Setup`) with the study's options."""
    from bcfe_tools.scenarios import build_scenario
    from bcfe_tools.scenarios.registry import options_for

    return build_scenario(name, robot, **options_for(name, options.scenario_options()))


#: Plant seed of the ideal motion (noise-free, so any seed; `bcfe run` makes it once with its first seed, 0).
IDEAL_SEED = 0


@functools.lru_cache(maxsize=8)
def _ideal(config_toml: str, profile: str, scenario: str, options: StudyScenarios, friction_scale: float):
    """The ideal motion (friction-free plant, perfect sensors) of a scenario. Does not depend
    on the bound (the ideal run is not compensated), the seed or the variation (payload and
    model error are left out of it, as in `bcfe run`), so one per worker process and gains set."""
    from bcfe_tools.scenarios.simulate import simulate
    from bcfe_tools.scenarios.trace import ideal_run

    robot, cfg, prof = _loaded(config_toml, profile, friction_scale)
    return simulate(ideal_run(scenario), _scenario(scenario, robot, options), robot, cfg, prof, IDEAL_SEED)


def _gains_only(config_toml: str) -> str:
    """The config text with the bound replaced by zeros (the ideal motion's cache key)."""
    import tomllib

    import tomli_w

    doc = tomllib.loads(config_toml)
    doc.pop("provenance", None)
    doc["bound"] = {j: {"velocity": [0.0], "value": [0.0]} for j in doc["bound"]}
    return tomli_w.dumps(doc)


def run_scenario(task: RunTask) -> dict:
    """Simulate ``task`` and its ideal motion — `bcfe run`'s run of the same scenario, options,
    seed and variation — and return the run's objectives (SI units).

    Keys: see :func:`bcfe_tools.studies.objectives.run_objectives`; plus ``peak_abs_tau_a_n_m``
    (n,) — the largest |τ_a| per joint over the run (eq. (3)), from which the study finds the
    constant α at which the bound stops binding.
    """
    from bcfe_tools.scenarios.report import run_metrics
    from bcfe_tools.scenarios.simulate import simulate
    from bcfe_tools.scenarios.trace import fitted_run, nric_run
    from bcfe_tools.studies.objectives import run_objectives

    if task.mode not in MODES:
        raise RunError(f"{task.candidate}: unknown mode '{task.mode}' (expected one of: {', '.join(MODES)})")
    try:
        v = Variation.from_pairs(task.variation)
    except TypeError:
        raise RunError(f"{task.candidate}: unknown variation {task.variation!r} (expected names: "
                       f"{', '.join(Variation._fields)})") from None
    robot, cfg, prof = _loaded(task.config_toml, task.profile, v.friction_scale)
    sc = _scenario(task.scenario, robot, task.options)
    spec = fitted_run(task.scenario) if task.mode == "bounded" else nric_run(task.scenario)
    tr = simulate(spec, sc, robot, cfg, prof, task.seed, payload_kg=v.payload_kg, model_error=v.model_error)
    ideal = _ideal(_gains_only(task.config_toml), task.profile, task.scenario, task.options, v.friction_scale)
    out = run_objectives(sc, tr, ideal, run_metrics(sc, tr, ideal), probe=task.probe)
    out["peak_abs_tau_a_n_m"] = np.abs(tr.tau_a).max(axis=0).tolist()
    out["warnings"] = list(tr.warnings)
    return out
