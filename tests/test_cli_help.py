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
    import typing

    hints = typing.get_type_hints(cmd.callback, include_extras=True)
    infos = [p.default for p in inspect.signature(cmd.callback).parameters.values()]
    infos += [x for h in hints.values() if typing.get_origin(h) is typing.Annotated for x in typing.get_args(h)[1:]]
    texts = [i.help for i in infos if getattr(i, "help", None)]
    assert texts, f"bcfe {command}: no option help found to check"
    wanted = {m for t in texts for m in re.findall(r"\[[^\]\s]+\]", t) if "\\" not in m}
    assert run_guarded(app, [command, "--help"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    missing = sorted(w for w in wanted if w not in out)
    assert not missing, f"bcfe {command} --help lost {missing}"


def test_only_the_invoked_command_reads_the_scenario_registry():
    """`bcfe identify --help` is built without importing the scenarios (and with them MuJoCo,
    pinocchio and the controller); `bcfe run --help` reads the registry for its options."""
    import subprocess
    import sys

    code = ("import sys; from bcfe_cli._common import run_guarded; from bcfe_cli.main import app; "
            "run_guarded(app, [sys.argv[1], '--help']); print('LOADED', 'bcfe_tools.scenarios' in sys.modules)")
    for command, loaded in (("identify", False), ("run", True)):
        out = subprocess.run([sys.executable, "-c", code, command], capture_output=True, text=True, check=True).stdout
        assert f"LOADED {loaded}" in out, (command, out[-200:])
