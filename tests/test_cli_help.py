"""Every command's --help shows its units and install hints as written (no markup eaten)."""
from __future__ import annotations

import re

import pytest

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app

COMMANDS = [c.name for c in app.registered_commands]


@pytest.mark.parametrize("command", COMMANDS)
def test_help_keeps_every_bracketed_unit(command, capsys):
    """`bcfe <command> --help` exits 0 and every bracketed unit or extra of the command's option
    help texts ([rad/s], [s], bcfe[ray] …) appears in the printed help."""
    cmd = next(c for c in app.registered_commands if c.name == command)
    import inspect

    texts = [p.default.help for p in inspect.signature(cmd.callback).parameters.values()
             if getattr(p.default, "help", None)]
    wanted = {m for t in texts for m in re.findall(r"\[[^\]\s]+\]", t) if "\\" not in m}
    assert run_guarded(app, [command, "--help"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    missing = sorted(w for w in wanted if w not in out)
    assert not missing, f"bcfe {command} --help lost {missing}"
