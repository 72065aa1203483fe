"""The scenario registry: ``SCENARIOS`` maps a name to its :class:`~.base.Scenario`.

Scenario modules register themselves at import (``@register`` on the class, as
dm_control's suite does with its tasks); ``bcfe_tools/scenarios/__init__.py`` imports them.
"""
from __future__ import annotations

from bcfe_tools.errors import RunError
from bcfe_tools.scenarios.base import Scenario, Setup

SCENARIOS: dict[str, Scenario] = {}


def register(cls: type[Scenario]) -> type[Scenario]:
    """Class decorator: add one instance of ``cls`` to :data:`SCENARIOS` under ``cls.name``."""
    if not cls.name or cls.name == "all":
        raise ValueError(f"{cls.__name__}: a scenario needs a name other than '' and 'all'")
    if cls.name in SCENARIOS:
        raise ValueError(f"scenario '{cls.name}' registered twice ({cls.__name__})")
    SCENARIOS[cls.name] = cls()
    return cls


def get_scenario(name: str) -> Scenario:
    """The registered scenario ``name``; RunError names the choices."""
    try:
        return SCENARIOS[name]
    except KeyError:
        raise RunError(f"unknown scenario '{name}' (expected one of: {', '.join(SCENARIOS)})") from None


def build_scenario(name: str, robot, duration: float | None = None, **options) -> Setup:
    """``SCENARIOS[name].build(robot, duration, **options)`` (the scenario's :class:`Setup`)."""
    return get_scenario(name).build(robot, duration, **options)
