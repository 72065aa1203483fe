"""Shared CLI plumbing: error reporting, the rich console."""
from __future__ import annotations

import sys

from rich.console import Console
from rich.markup import escape

from bcfe_cli.scenario_options import invoked
from bcfe_tools import interrupt
from bcfe_tools.errors import BcfeError

console = Console()
err_console = Console(stderr=True)


def report(exc: BcfeError) -> int:
    """Print one clear line for a bcfe error on stderr; return its exit code (2 for bad
    input, 3 for a diverged simulation: ``exc.exit_code``)."""
    err_console.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False, soft_wrap=True)
    return exc.exit_code


def run_guarded(app, args: list[str] | None = None) -> int:
    """Run the Typer app as the console script does and return its exit code.

    Typer/click handle usage errors themselves (exit 2 with a usage message); a
    :class:`BcfeError` raised by the library becomes one line on stderr and exit code 2
    (3 for :class:`~bcfe_tools.errors.SimulationError`); an OSError the system raised (disk
    full, a file size limit) becomes one line and exit code 1.
    Tests call this with an argument list.

    Ctrl-C (:mod:`bcfe_tools.interrupt`): the first press interrupts the command, whose
    clean-up (workers stopped, temporary outputs removed) then runs to its end whatever
    else is pressed; the command prints one line and the process exits 130.
    """
    previous = interrupt.install()
    invoked(sys.argv[1:] if args is None else list(args))  # only that command reads the scenario registry
    try:
        app(args=args, prog_name="bcfe")
    except SystemExit as exc:
        if interrupt.received():
            _leave_interrupted()
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else 1)
    except KeyboardInterrupt:
        _leave_interrupted()
    except BcfeError as exc:
        return report(exc)
    except OSError as exc:  # the system refused an operation bcfe did not expect to fail (EFBIG, ENOSPC, EIO)
        where = f"{exc.filename}: " if exc.filename else ""
        err_console.print(f"[bold red]error:[/] {escape(where + (exc.strerror or str(exc)))}", highlight=False,
                          soft_wrap=True)
        return 1
    finally:
        interrupt.uninstall(previous)
        invoked(None)
    return 0


def _leave_interrupted() -> None:
    """The one line of an interrupted command, then exit 130 (never returns)."""
    interrupt.leave(interrupt.message(), stream=sys.stderr)
