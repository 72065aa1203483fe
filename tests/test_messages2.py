"""Messages that said the wrong thing (docs/reliability.md: every error names what the user
gave — option, file, key — and what was expected)."""
from __future__ import annotations

import pytest
import tomli_w
import tomllib

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app
from bcfe_tools.bounds.synthetic import write_identify_folder
from bcfe_tools.config import default_config_path, load_config
from bcfe_tools.errors import ConfigError
from cli_checks import one_line_error

RUN_SHORT = ["run", "--scenario", "exp1", "--mode", "none", "--duration", "0.1", "--no-traces"]





def _config(tmp_path, edit) -> str:
    doc = tomllib.loads(default_config_path("indy7").read_text())
    edit(doc)
    p = tmp_path / "cfg" / "bcfe.toml"
    p.parent.mkdir(exist_ok=True)
    p.write_text(tomli_w.dumps(doc))
    return str(p)


@pytest.mark.parametrize("joints", [",", " , ,"])
def test_identify_joints_without_a_name(joints, runs, tmp_path, capsys):
    """--joints ',' was answered 'no logs to join'."""
    assert run_guarded(app, ["identify", "--joints", joints, "--out", str(tmp_path / "o")]) == 2
    one_line_error(capsys, "--joints", "no joint name", absent=("no logs to join",))


def test_config_tcp_is_named_as_the_config_key(runs, tmp_path, capsys):
    """A bad `tcp` in bcfe.toml was reported as `--tcp 'x'`."""
    cfg = _config(tmp_path, lambda d: d.__setitem__("tcp", "no_such_frame"))
    assert run_guarded(app, [*RUN_SHORT, "--config", cfg, "--out", str(tmp_path / "o")]) == 2
    one_line_error(capsys, cfg, "key 'tcp'", "no_such_frame", absent=("--tcp",))


@pytest.mark.parametrize("gamma", [1e-300, 1e-9])
def test_tiny_gamma_is_refused_without_nan(tmp_path, gamma):
    """A tiny γ gave NaN in the sampled-loop message (1/γ² overflowed)."""
    cfg = _config(tmp_path, lambda d: d["nric"]["gamma"].__setitem__(0, gamma))
    with pytest.raises(ConfigError, match=r"nric\.gamma\[0\]") as e:
        load_config(cfg)
    assert "nan" not in str(e.value).lower()


def test_config_the_loop_cannot_run_is_refused_naming_the_file_before_any_run(runs, tmp_path, monkeypatch, capsys):
    """A 100 Hz config was refused without naming the file, after the ideal run had started."""
    from bcfe_tools.scenarios import runner

    monkeypatch.setattr(runner, "execute", lambda *a, **k: (_ for _ in ()).throw(AssertionError("ran")))
    cfg = _config(tmp_path, lambda d: d.__setitem__("control_rate_hz", 100.0))
    assert run_guarded(app, ["run", "--scenario", "exp1", "--mode", "bounded", "--duration", "0.1", "--config", cfg,
                             "--out", str(tmp_path / "o")]) == 2
    one_line_error(capsys, cfg, "nric.K")


def test_weights_without_constant_are_refused(runs, tmp_path, capsys):
    """--weights without --constant was silently ignored."""
    ident = write_identify_folder(tmp_path / "ident")
    assert run_guarded(app, ["fit-bound", str(ident), "--no-plots", "--weights", "1,1,1,1,1,1",
                             "--out", str(tmp_path / "fb")]) == 2
    one_line_error(capsys, "--weights", "--constant")


@pytest.mark.parametrize("value", ["true", '"10"', "null"])
def test_identification_parameter_that_is_not_a_number(runs, tmp_path, capsys, value):
    """`"Fc": true` was accepted as 1.0."""
    ident = write_identify_folder(tmp_path / "ident")
    p = ident / "identification.json"
    p.write_text(p.read_text().replace('"Fc": 10.0', f'"Fc": {value}', 1))
    assert run_guarded(app, ["fit-bound", str(ident), "--no-plots", "--out", str(tmp_path / "fb")]) == 2
    one_line_error(capsys, "identification.json", "Fc")
