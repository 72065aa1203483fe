"""What a scenario is: one object carrying its geometry, its options, its runs, its metrics,
its figures and its expectations (:class:`Scenario`), and what it builds for one robot
(:class:`Setup`, following a :class:`ReferencePath`).

A concrete scenario is one module that subclasses :class:`Scenario` and registers it with
:func:`bcfe_tools.scenarios.registry.register` (see ``exp1.py``, ``exp2.py`` and
docs/architecture.md, "How to add a scenario"). Its options are a frozen dataclass
(:attr:`Scenario.Options`) whose fields are made with :func:`option`: `bcfe run` and
`bcfe tune` turn every registered scenario's fields into command-line options.
"""
from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, ClassVar, NamedTuple, Protocol

import numpy as np

from bcfe_tools.errors import RunError
from bcfe_tools.scenarios.ik import StartPose
from bcfe_tools.scenarios.trace import RunSpec, Trace

if TYPE_CHECKING:
    from bcfe_tools.plant.scene import Plate, Push
    from bcfe_tools.scenarios.path import PathSample


class ReferencePath(Protocol):
    """The desired TCP motion a scenario's :class:`Setup` follows (held rotation aside).

    ``t_end`` [s]: when the motion ends (held at its last point after); ``sample(t)`` → a
    ``PathSample`` (p [m], v [m/s], a [m/s²], each (3,)) at one time [s]; ``sample_grid(t)``
    the same at every time of t (each (len(t), 3)); ``sample_many(t)`` the positions [m]
    (len(t), 3); ``describe()`` its geometry as JSON-ready data (SI-unit key suffixes),
    written into ``metrics.json`` beside the setup.
    """

    @property
    def t_end(self) -> float: ...

    def sample(self, t: float) -> PathSample: ...

    def sample_grid(self, t: np.ndarray) -> PathSample: ...

    def sample_many(self, t: np.ndarray) -> np.ndarray: ...

    def describe(self) -> dict: ...


def option(default, help: str):
    """One scenario option: a field of a scenario's :attr:`~Scenario.Options` dataclass with
    its default and its command-line help (state the unit and the default in it). The field
    ``push_ramp`` becomes `bcfe run --push-ramp`; its type (``float``, ``int``, ``bool``,
    ``str`` or a tuple of them) is the option's type."""
    return field(default=default, metadata={"help": help})


@dataclass(frozen=True)
class NoOptions:
    """The options of a scenario that has none."""


class OptionSpec(NamedTuple):
    """One scenario option as the command line shows it: field name, type, default, help."""

    name: str
    type: object
    default: object
    help: str


def option_specs(options_type: type) -> list[OptionSpec]:
    """The fields of an options dataclass as :class:`OptionSpec` (types resolved)."""
    hints = typing.get_type_hints(options_type)
    return [OptionSpec(f.name, hints[f.name], f.default, f.metadata.get("help", ""))
            for f in dataclasses.fields(options_type)]


@dataclass(frozen=True)
class Setup:
    """A scenario built for one robot: reference path, held TCP rotation R (3, 3), start
    configuration, duration [s] and the scene (the plant's :class:`Plate` and :class:`Push`,
    None when absent)."""

    name: str
    path: ReferencePath
    R: np.ndarray = field(repr=False)
    start: StartPose = field(repr=False)
    duration: float
    plate: Plate | None = None
    push: Push | None = None

    @property
    def q0(self) -> np.ndarray:
        """Start configuration [rad] (n,)."""
        return self.start.q0

    def interaction_windows(self, t: np.ndarray, plate_force: np.ndarray | None = None,
                            threshold: float = 1.0, merge_gap: float = 0.05) -> list[tuple[float, float, str]]:
        """(t0, t1, kind) windows of plate contact (force above ``threshold`` [N], gaps shorter
        than ``merge_gap`` [s] bridged) and of the push."""
        from bcfe_tools.scenarios.metrics import intervals

        out = []
        if plate_force is not None:
            out += [(a, b, "plate") for a, b in intervals(np.asarray(plate_force) > threshold, t, merge_gap)]
        if self.push is not None:
            out.append((self.push.t_start, self.push.t_release, "push"))
        return out

    def describe(self) -> dict:
        """The setup as JSON-ready data (SI units), as written into ``metrics.json``."""
        push = None if self.push is None else {"t_start": self.push.t_start, "duration": self.push.duration,
                                               "force": self.push.force.tolist(), "ramp": self.push.ramp}
        return {"duration_s": self.duration, "q0_rad": self.q0.tolist(), **self.path.describe(),
                "plate": None if self.plate is None else {"center_m": self.plate.pos.tolist(),
                                                          "half_size_m": self.plate.half_size.tolist()},
                "push": push}


class Check(NamedTuple):
    """One expected outcome: what is expected, what was measured, and whether it holds."""

    name: str
    expected: str
    measured: str
    holds: bool


#: Longest simulated run [s] (10 min at 1 kHz is 0.6 M ticks per trace).
MAX_DURATION = 600.0


class Scenario:
    """One experiment. Subclasses set ``name`` and ``summary`` and implement :meth:`setup`
    and :meth:`runs`; :meth:`metrics`, :meth:`figures` and :meth:`expectations` default to
    nothing beyond the tracking metrics every run gets (``report.run_metrics``).

    ``Options``: the scenario's options, a frozen dataclass whose fields are made with
    :func:`option` (:class:`NoOptions`: none); :meth:`check_options` checks their ranges.
    ``study_objectives``: the `bcfe tune` objectives this scenario's runs measure (objective
    key of :data:`bcfe_tools.studies.objectives.OBJECTIVES` -> this scenario's metric key);
    `bcfe tune` runs the scenarios that name some. ``study_options``: the option values of
    `bcfe tune`'s runs where they differ from the ``Options`` defaults.
    ``study_probe_objectives``: objectives (of :data:`bcfe_tools.studies.objectives.KINDS`) that
    `bcfe tune` measures on a second run of this scenario with `bcfe run`'s own options, i.e.
    ``study_options`` left at the ``Options`` defaults (Exp2: the return after its default push).
    """

    name: ClassVar[str] = ""
    summary: ClassVar[str] = ""
    Options: ClassVar[type] = NoOptions
    study_objectives: ClassVar[dict[str, str]] = {}
    study_options: ClassVar[dict[str, object]] = {}
    study_probe_objectives: ClassVar[dict[str, str]] = {}

    @classmethod
    def study_measures(cls, probe: bool = False) -> dict[str, str]:
        """The objectives (objective key -> metric key) of the study's run of this scenario, or of its probe run."""
        return cls.study_probe_objectives if probe else cls.study_objectives

    def build(self, robot, duration: float | None = None, **options) -> Setup:
        """The :class:`Setup` for ``robot``; ``duration`` [s] overrides the default length;
        ``options`` are the scenario's parameters (RunError names a bad one)."""
        sc = self.setup(robot, self.options(robot, **options))
        if duration is None and not sc.duration <= MAX_DURATION:
            raise RunError(f"{self.name} would last {sc.duration:.0f} s with these options (at most "
                           f"{MAX_DURATION:g} s); choose a higher --speed or a --duration")
        if duration is not None:
            if not 0.01 <= duration <= MAX_DURATION:
                raise RunError(f"--duration must be in [0.01, {MAX_DURATION:g}] s (at least ten control ticks), "
                               f"got {duration}")
            sc = replace(sc, duration=float(duration))
        return sc

    def options(self, robot, **given):
        """``Options`` with the ``given`` values (the others at their defaults), checked by
        :meth:`check_options`; RunError names an option this scenario does not have."""
        names = [s.name for s in option_specs(self.Options)]
        unknown = sorted(set(given) - set(names))
        if unknown:
            raise RunError(f"unknown scenario option(s) {', '.join(unknown)} of {self.name} "
                           f"(expected: {', '.join(names) or 'none'})")
        return self.check_options(robot, self.Options(**given), set(given))

    def check_options(self, robot, options, given: set[str]):
        """``options`` checked for ``robot`` (RunError naming the command-line option, e.g.
        ``--speed``), possibly completed (e.g. a default scaled to the arm; ``given``: the
        names the caller set) -> the options :meth:`setup` receives."""
        return options

    def setup(self, robot, options) -> Setup:
        """Geometry, start configuration, scene and full duration for ``robot`` with the
        checked ``options`` (an ``Options`` instance)."""
        raise NotImplementedError

    def runs(self) -> list[RunSpec]:
        """The runs ``bcfe run`` makes by default, ideal motion not included."""
        raise NotImplementedError

    def metrics(self, setup: Setup, trace: Trace, ideal: Trace) -> dict:
        """Metrics of one run beyond the tracking errors (keys with SI-unit suffixes)."""
        return {}

    def figures(self, setup: Setup, traces: list[Trace], ideal: Trace, out_dir: Path,
                bands: dict | None = None) -> list[Path]:
        """Figures of the non-ideal ``traces`` written into ``out_dir`` → their paths.
        ``bands``: run label → (t, err_lo, err_hi, p_lo, p_hi), the range over the plant
        seeds (:func:`.bands.band`) to shade around the first seed's curves."""
        return []

    def expectations(self, entries: list[dict], fitted_is_constant: bool = False) -> list[Check]:
        """Checks of the expected outcomes over this scenario's metric entries (those whose
        runs are present); ``fitted_is_constant``: the config's f(q̇) is a constant."""
        return []
