"""The one place the study layer calls the scenario layer: one task in, one run's numbers out.

A :class:`RunTask` is self-contained and picklable (the config travels as TOML text, so a
Ray worker on another node needs bcfe installed but no shared file system). Everything that
changes when the scenario layer's API changes (registry, seeds, robustness options) changes
here only.
"""
from __future__ import annotations

import functools
import hashlib
import json
from dataclasses import dataclass, replace

import numpy as np

from bcfe_tools.errors import RunError

#: The controller modes a candidate can be run in: its config's bound f(q̇) (``bounded``,
#: the constant α·w candidates included, as their config holds α·w), or no bound (``nric``).
MODES = ("bounded", "nric")


@dataclass(frozen=True)
class StudyScenarios:
    """How the study's scenarios differ from `bcfe run`'s defaults.

    speed: mean TCP edge speed [m/s] (both experiments; None: the scenarios' default); push_peak: peak push force at the
    TCP, world x y z [N]; push_ramp: rise time of the push [s] — the study's push is a
    triangle (rise ``push_ramp``, fall ``push_ramp``) so the force at which the TCP has moved
    10 mm is read off a slow, nearly quasi-static ramp; recovery: time [s] after the push.
    Exp1 and the plate part of Exp2 are exactly `bcfe run`'s at the same speed.
    """

    speed: float | None = None
    push_peak: tuple[float, float, float] = (0.0, 80.0, -80.0)
    push_ramp: float = 2.0
    recovery: float = 1.0

    def as_dict(self) -> dict:
        return {"speed": self.speed, "push_peak": list(self.push_peak), "push_ramp": self.push_ramp,
                "recovery": self.recovery}


@dataclass(frozen=True)
class RunTask:
    """One run of a study: a candidate's config (TOML text), mode, scenario, seed, variation.

    variation: (name, value) pairs of a robustness variation (empty: the nominal plant; the
    plant options that would carry them are not in bcfe yet, see docs/tune.md).
    """

    candidate: str
    config_toml: str
    mode: str
    scenario: str
    seed: int
    options: StudyScenarios = StudyScenarios()
    profile: str = "indy7_default"
    variation: tuple = ()


def config_hash(config_toml: str) -> str:
    """sha256 of a config's content (provenance and comments left out): two files that make
    the controller behave the same hash the same."""
    import tomllib

    doc = tomllib.loads(config_toml)
    doc.pop("provenance", None)
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()


@functools.lru_cache(maxsize=32)
def _loaded(config_toml: str, profile: str):
    import tomllib

    from bcfe_tools.config import config_from_dict
    from bcfe_tools.plant import load_profile
    from bcfe_tools.robot import load_robot

    cfg = config_from_dict(tomllib.loads(config_toml))
    return load_robot(cfg.robot), cfg, load_profile(profile)


def _scenario(name: str, robot, options: StudyScenarios):
    """The registered scenario ``name`` (its :class:`~bcfe_tools.scenarios.base.Setup`), with
    the study's push in place of the scenario's own when it has one."""
    from bcfe_tools.plant.scene import Push
    from bcfe_tools.scenarios import build_scenario

    sc = build_scenario(name, robot, **({} if options.speed is None else {"speed": options.speed}))
    if sc.push is None:
        return sc
    push = Push(t_start=sc.push.t_start, duration=2.0 * options.push_ramp,
                force=np.array(options.push_peak, dtype=float), ramp=options.push_ramp)
    return replace(sc, push=push, duration=push.t_release + options.recovery)


@functools.lru_cache(maxsize=8)
def _ideal(config_toml: str, profile: str, scenario: str, options: StudyScenarios, seed: int):
    """The ideal motion (friction-free plant, perfect sensors) of a scenario. Does not depend
    on the bound (the ideal run is not compensated), so one per worker process and gains set."""
    from bcfe_tools.scenarios.simulate import simulate
    from bcfe_tools.scenarios.trace import ideal_run

    robot, cfg, prof = _loaded(config_toml, profile)
    return simulate(ideal_run(scenario), _scenario(scenario, robot, options), robot, cfg, prof, seed)


def _gains_only(config_toml: str) -> str:
    """The config text with the bound replaced by zeros (the ideal motion's cache key)."""
    import tomllib

    import tomli_w

    doc = tomllib.loads(config_toml)
    doc.pop("provenance", None)
    doc["bound"] = {j: {"velocity": [0.0], "value": [0.0]} for j in doc["bound"]}
    return tomli_w.dumps(doc)


def run_scenario(task: RunTask) -> dict:
    """Simulate ``task`` and its ideal motion and return the run's objectives (SI units).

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
    if task.variation:
        raise RunError(f"{task.candidate}: variations {dict(task.variation)} need plant options bcfe does not "
                       "have yet; only the nominal plant can be run")
    robot, cfg, prof = _loaded(task.config_toml, task.profile)
    sc = _scenario(task.scenario, robot, task.options)
    spec = fitted_run(task.scenario) if task.mode == "bounded" else nric_run(task.scenario)
    tr = simulate(spec, sc, robot, cfg, prof, task.seed)
    ideal = _ideal(_gains_only(task.config_toml), task.profile, task.scenario, task.options, task.seed)
    out = run_objectives(sc, tr, ideal, run_metrics(sc, tr, ideal))
    out["peak_abs_tau_a_n_m"] = np.abs(tr.tau_a).max(axis=0).tolist()
    out["warnings"] = list(tr.warnings)
    return out
