"""What one `bcfe run` is made of, resolved once: the context every worker receives
(:class:`RunContext`: robot, config file, plant profile, seeds, duration, scenario and
robustness options), where the config comes from (:func:`resolve_config`), and the robot,
config and profile it loads (:func:`loaded`, once per process).
"""
from __future__ import annotations

import functools
import os
from dataclasses import dataclass
from pathlib import Path

from bcfe_tools.errors import ConfigError, RunError
from bcfe_tools.runs import latest_stage
from bcfe_tools.scenarios.base import Setup
from bcfe_tools.scenarios.registry import build_scenario, options_for


@dataclass(frozen=True)
class RunContext:
    """Everything a worker needs to make one run (picklable).

    config_path: the bcfe.toml used (None: bundled defaults of ``robot``); profile: plant
    profile name or path; seed: the first plant seed, n_seeds: how many (seeds seed,
    seed + 1, …; every run uses the same seeds); duration: override [s];
    scenario_options: the given scenario options as (name, value) pairs, each scenario
    built with the ones it declares (:func:`~.registry.options_for`); payload_kg: unmodelled mass at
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
        return build_scenario(name, robot, self.duration, **options_for(name, dict(self.scenario_options)))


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
def loaded(ctx: RunContext):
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
