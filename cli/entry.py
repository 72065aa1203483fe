"""The ``bcfe`` console script: the Ctrl-C policy (:mod:`bcfe_tools.interrupt`) goes in
before anything heavy is imported, so a press during the seconds of start-up (numpy,
MuJoCo, pinocchio, casadi) ends the command with its one line and exit code 130, like a
press during the work."""
from __future__ import annotations

import sys

from bcfe_tools import interrupt


def main() -> None:  # pragma: no cover - console entry
    interrupt.install()
    try:
        from bcfe_cli._common import run_guarded
        from bcfe_cli.main import app
    except KeyboardInterrupt:
        interrupt.leave(interrupt.message(), stream=sys.stderr)
    sys.exit(run_guarded(app))
