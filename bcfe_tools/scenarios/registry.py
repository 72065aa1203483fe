"""The scenario registry: ``SCENARIOS`` maps a name to its :class:`~.base.Scenario`, and
the options of the registered scenarios, which `bcfe run` and `bcfe tune` turn into
command-line options (:func:`option_table`) and hand to each scenario its own part of
(:func:`options_for`).

Scenario modules register themselves at import (``@register`` on the class, as
dm_control's suite does with its tasks); ``bcfe_tools/scenarios/__init__.py`` imports the
bundled ones, then every module other installed packages name under the entry-point group
:data:`PLUGIN_GROUP` (:func:`load_plugins`), so `bcfe run` finds their scenarios too.
"""
from __future__ import annotations

from collections.abc import Iterable

from bcfe_tools.errors import RunError
from bcfe_tools.scenarios.base import OptionSpec, Scenario, Setup, option_specs

SCENARIOS: dict[str, Scenario] = {}

#: The entry-point group of scenario modules in other packages: ``[project.entry-points."bcfe.scenarios"]``
#: ``circle = "mypackage.circle"`` in that package's pyproject.toml.
PLUGIN_GROUP = "bcfe.scenarios"


def register(cls: type[Scenario]) -> type[Scenario]:
    """Class decorator: add one instance of ``cls`` to :data:`SCENARIOS` under ``cls.name``.

    ValueError when the name is taken, or when one of its options has the name of another
    scenario's option with a different type (one command-line option serves both)."""
    if not cls.name or cls.name == "all":
        raise ValueError(f"{cls.__name__}: a scenario needs a name other than '' and 'all'")
    if cls.name in SCENARIOS:
        raise ValueError(f"scenario '{cls.name}' registered twice ({cls.__name__})")
    known = option_table()
    for spec in option_specs(cls.Options):
        if spec.name in known and known[spec.name][0].type != spec.type:
            other = known[spec.name][1][0]
            raise ValueError(f"{cls.__name__}: option '{spec.name}' is {spec.type} but {other}'s is "
                             f"{known[spec.name][0].type}")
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


def option_table(names: Iterable[str] | None = None) -> dict[str, tuple[OptionSpec, tuple[str, ...]]]:
    """Every option of the scenarios ``names`` (default: every registered one), in
    registration order: field name -> (its spec as the first scenario declares it, the
    scenarios that take it)."""
    out: dict[str, tuple[OptionSpec, tuple[str, ...]]] = {}
    for name in (SCENARIOS if names is None else names):
        for spec in option_specs(get_scenario(name).Options):
            first, takers = out.get(spec.name, (spec, ()))
            out[spec.name] = (first, (*takers, name))
    return out


def options_for(name: str, given: dict) -> dict:
    """The part of ``given`` (option name -> value) that scenario ``name`` takes."""
    own = {s.name for s in option_specs(get_scenario(name).Options)}
    return {k: v for k, v in given.items() if k in own}


def flag(name: str) -> str:
    """The command-line flag of option ``name``: ``push_ramp`` -> ``--push-ramp``."""
    return "--" + name.replace("_", "-")


def check_given(names: Iterable[str], given: dict) -> None:
    """RunError naming an option in ``given`` that none of the scenarios ``names`` takes
    (an option of another registered scenario: which ones take it)."""
    names = list(names)
    mine, every = option_table(names), option_table()
    for key in given:
        if key in mine:
            continue
        if key in every:
            raise RunError(f"{flag(key)} applies to scenario {', '.join(every[key][1])} only, not to "
                           f"{', '.join(names)}")
        raise RunError(f"unknown scenario option(s) {key} (expected one of: {', '.join(every) or 'none'})")


def load_plugins() -> list[str]:
    """Import every module named under :data:`PLUGIN_GROUP` by an installed package (each
    registers its scenarios on import) -> the entry points' names. RunError, naming the
    entry point and its module, when one fails to import or to register."""
    from importlib.metadata import entry_points

    names = []
    for ep in entry_points(group=PLUGIN_GROUP):
        try:
            ep.load()
        except Exception as exc:  # any error of someone else's module: one line naming it
            raise RunError(f"scenario plugin '{ep.name}' ({ep.value}, entry-point group {PLUGIN_GROUP}) failed to "
                           f"load: {type(exc).__name__}: {exc}") from None
        names.append(ep.name)
    return names
