"""Commands whose options include the registered scenarios' options (`bcfe run`, `bcfe tune`).

:class:`WithScenarioOptions` wraps a command ``fn(own options..., **scenario_options)``: the
parameters Typer sees are the command's own plus one ``--<option>`` per scenario option,
read from the registry each time the command line is built (so a scenario registered after
import, from outside the package, brings its options along). The help of each generated
option is the scenario's own help, followed by the scenarios that take it.

Reading the registry imports every scenario module (and with them MuJoCo, pinocchio and the
controller: about 1.5 s). :func:`invoked` tells the wrappers which subcommand the command
line runs (:func:`bcfe_cli._common.run_guarded` sets it), and the other commands are then
built without the registry, so `bcfe identify` does not pay for `bcfe run`'s options.
"""
from __future__ import annotations

import copy
import inspect
import typing
from collections.abc import Callable
from typing import Annotated

import typer

if typing.TYPE_CHECKING:
    from bcfe_tools.scenarios.base import OptionSpec

#: the subcommand the command line runs ('' for none, e.g. `bcfe --help`); None: not known
#: (the app called directly), so every wrapper reads the registry
_INVOKED: list[str | None] = [None]


def invoked(args: list[str] | None) -> None:
    """Note the subcommand of the command line ``args`` (its first word that is not an
    option); None forgets it."""
    words = None if args is None else [a for a in args if not a.startswith("-")]
    _INVOKED[0] = None if words is None else (words[0] if words else "")


class WithScenarioOptions:
    """``fn``, the subcommand ``name``, with the options ``specs()`` lists ((spec, scenarios taking it) pairs; each
    default None: the scenario's own default, unless the spec carries one) as keyword
    parameters; ``helps()`` may replace the help of the command's own options (name -> text).
    Typer reads :attr:`__signature__` and :attr:`__annotations__` when it builds the command."""

    def __init__(self, name: str, fn: Callable, specs: Callable[[], list[tuple[OptionSpec, tuple[str, ...]]]],
                 helps: Callable[[], dict[str, str]] | None = None):
        self.command, self.fn, self.specs, self.helps = name, fn, specs, helps
        self.__name__, self.__qualname__, self.__module__ = fn.__name__, fn.__qualname__, fn.__module__
        self.__doc__ = fn.__doc__

    @property
    def _needed(self) -> bool:
        """Whether this command is (or may be) the one run: only then is the registry read."""
        return _INVOKED[0] is None or _INVOKED[0] == self.command

    def _own(self) -> list[inspect.Parameter]:
        hints = typing.get_type_hints(self.fn, include_extras=True)
        helps = self.helps() if self.helps is not None and self._needed else {}
        out = []
        for p in inspect.signature(self.fn).parameters.values():
            if p.kind is inspect.Parameter.VAR_KEYWORD:
                continue
            ann = hints[p.name]
            if p.name in helps:
                base, info, *_ = typing.get_args(ann)
                info = copy.copy(info)
                info.help = helps[p.name]
                ann = Annotated[base, info]
            out.append(p.replace(annotation=ann))
        return out

    def _generated(self, own: set[str]) -> list[inspect.Parameter]:
        out = []
        for spec, takers in self.specs():
            if spec.name in own:
                raise ValueError(f"scenario option '{spec.name}' ({', '.join(takers)}) has the name of one of "
                                 f"the command's own options")
            kind = spec.type if spec.default is not None else spec.type | None
            info = typer.Option(help=f"{spec.help} Scenario{'s' if len(takers) > 1 else ''}: {', '.join(takers)}.")
            out.append(inspect.Parameter(spec.name, inspect.Parameter.KEYWORD_ONLY, default=spec.default,
                                         annotation=Annotated[kind, info]))
        return out

    @property
    def __signature__(self) -> inspect.Signature:
        own = self._own()
        return inspect.Signature([*own, *(self._generated({p.name for p in own}) if self._needed else [])])

    @property
    def __annotations__(self) -> dict:
        return {p.name: p.annotation for p in self.__signature__.parameters.values()}

    def __call__(self, **kwargs):
        return self.fn(**kwargs)
