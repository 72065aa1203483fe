"""Entry point of the ``bcfe`` command: registers the sub-commands and turns every
:class:`bcfe_tools.errors.BcfeError` into one red line on stderr and exit code 2."""
from __future__ import annotations

import sys

import typer

from bcfe_cli import export, fit_bound, identify, init_robot, plant_demo, run, tune
from bcfe_cli._common import run_guarded

app = typer.Typer(
    name="bcfe",
    help="Bounded compensation with friction estimation: identify joint friction, fit "
    "velocity-dependent compensation bounds, and run the bounded NRIC controller on a "
    "simulated robot arm.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    # help texts are plain text: units in brackets ([rad/s], [s]) and extras ('bcfe[ray]')
    # must show as written, not be taken for Rich markup tags and deleted
    rich_markup_mode=None,
)
app.command("identify")(identify.identify)
app.command("fit-bound")(fit_bound.fit_bound)
app.command("run")(run.command)
app.command("plant-demo")(plant_demo.plant_demo)
app.command("tune")(tune.command)
app.command("init-robot")(init_robot.init_robot)
app.command("export")(export.export)


def main() -> None:  # pragma: no cover - console entry
    """The console script's body (:mod:`bcfe_cli.entry` sets the Ctrl-C policy first)."""
    sys.exit(run_guarded(app))


if __name__ == "__main__":  # pragma: no cover
    main()
