"""A scenario added from outside the package with an option of its own (tests/circle_scenario.py,
the only file it takes besides this test): registered, it is planned, run, measured and checked
by `bcfe run`, whose --help and option checks now include its --radius and --period."""
from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app
from bcfe_tools.scenarios import SCENARIOS
from cli_checks import one_line_error

SCENARIO_FILE = Path(__file__).with_name("circle_scenario.py")


@pytest.fixture
def circle(tmp_path, monkeypatch):
    """The circle module imported (which registers it), unregistered afterwards."""
    monkeypatch.setenv("BCFE_RUNS", str(tmp_path / "runs"))
    monkeypatch.setenv("COLUMNS", "200")
    spec = importlib.util.spec_from_file_location("circle_scenario", SCENARIO_FILE)
    mod = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, "circle_scenario", mod)
    spec.loader.exec_module(mod)
    yield mod
    SCENARIOS.pop("circle")


def _help(capsys) -> str:
    assert run_guarded(app, ["run", "--help"]) == 0
    return " ".join(capsys.readouterr().out.split())


def test_run_help_lists_the_scenario_and_its_options(circle, capsys):
    """--scenario names the circle with its summary, and --radius and --period appear with
    their help and the scenario that takes them; --speed stays the rectangle scenarios'."""
    text = _help(capsys)
    assert "circle: tracking: a circle in free space" in text
    assert "--radius FLOAT Radius of the circle in m (default 0.05). Scenario: circle." in text.replace("<float>", "FLOAT")
    assert "--period" in text
    speed = text[text.index("--speed"):text.index("--speed") + 200]
    assert "circle" not in speed


def test_without_the_scenario_its_options_are_gone(capsys):
    """The options come from the registry: without the circle there is no --radius."""
    assert "circle" not in SCENARIOS
    assert "--radius" not in _help(capsys)


def test_the_scenario_runs_with_its_option(circle, tmp_path):
    """`bcfe run --scenario circle --radius 0.03` runs its two runs after the ideal motion,
    with the circle built at that radius (metrics.json's scenario description), its option
    recorded, and its expectation checked."""
    out = tmp_path / "out"
    assert run_guarded(app, ["run", "--scenario", "circle", "--radius", "0.03", "--duration", "0.3", "--seeds", "1",
                             "--no-traces", "--out", str(out)]) == 0
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["scenario_options"] == {"radius": 0.03}
    assert doc["scenarios"]["circle"]["radius_m"] == 0.03 and doc["scenarios"]["circle"]["period_s"] == 8.0
    assert [e["run"] for e in doc["runs"]] == ["nric", "bounded-a15"]
    assert [c["name"] for c in doc["expectations"]] == ["circle_nric_tracks"]


@pytest.mark.parametrize("args, needles", [
    (["--scenario", "circle", "--radius", "0.5"], ("--radius", "0.5")),
    (["--scenario", "circle", "--period", "0"], ("--period",)),
    (["--scenario", "exp1", "--radius", "0.03"], ("--radius", "circle", "exp1")),
    (["--scenario", "circle", "--speed", "0.06"], ("--speed", "exp1, exp2", "circle")),
])
def test_an_option_out_of_range_or_of_another_scenario_is_refused(circle, tmp_path, capsys, args, needles):
    """Its option out of range, or an option the planned scenarios do not take: one line
    naming the option, exit 2, nothing written."""
    out = tmp_path / "out"
    assert run_guarded(app, ["run", *args, "--duration", "0.1", "--no-traces", "--out", str(out)]) == 2
    one_line_error(capsys, *needles)
    assert not out.exists()


def test_the_circle_path_follows_the_reference_path_protocol(circle):
    """v and a are the derivatives of p (central differences), the start and end are at rest
    at the top, and every point is on the circle."""
    path = circle.CirclePath(np.array(circle.CENTRE), 0.04, 3.0)
    t = np.linspace(0.3, path.t_end + 0.2, 61)
    h = 1e-5
    g, gp, gm = path.sample_grid(t), path.sample_grid(t + h), path.sample_grid(t - h)
    np.testing.assert_allclose(g.v, (gp.p - gm.p) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(g.a, (gp.v - gm.v) / (2 * h), atol=1e-5)
    np.testing.assert_allclose(np.linalg.norm(g.p - circle.CENTRE, axis=1), 0.04, atol=1e-12)
    for tk in (0.0, path.t_end + 1.0):
        s = path.sample(tk)
        np.testing.assert_allclose(s.p, np.array(circle.CENTRE) + [0.0, 0.0, 0.04], atol=1e-12)
        assert not s.v.any() and not s.a.any()


def _with_plugin(tmp_path, module: str) -> dict:
    """The environment of a `bcfe` process in which an installed package (a dist-info folder on
    the path) names ``module`` as a scenario plugin."""
    import os

    info = tmp_path / "site" / "circle_plugin-0.1.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: circle-plugin\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[bcfe.scenarios]\ncircle = {module}\n")
    path = os.pathsep.join([str(tmp_path / "site"), str(SCENARIO_FILE.parent), os.environ.get("PYTHONPATH", "")])
    return {**os.environ, "PYTHONPATH": path, "COLUMNS": "200", "BCFE_RUNS": str(tmp_path / "runs")}


def _bcfe(args: list[str], env: dict):
    import subprocess

    code = "import sys; from bcfe_cli._common import run_guarded; from bcfe_cli.main import app; " \
           "sys.exit(run_guarded(app, sys.argv[1:]))"
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, env=env)


def test_an_installed_package_brings_its_scenario_through_an_entry_point(tmp_path):
    """A package naming the circle's module under the entry-point group bcfe.scenarios: the
    `bcfe` command (nothing imports the module by hand) lists the circle and its --radius."""
    done = _bcfe(["run", "--help"], _with_plugin(tmp_path, "circle_scenario"))
    assert done.returncode == 0, done.stderr
    text = " ".join(done.stdout.split())
    assert "circle: tracking: a circle in free space" in text and "--radius" in text


def test_a_plugin_that_fails_to_load_is_one_line_naming_it(tmp_path):
    """An entry point whose module does not import: exit 2, one line naming the plugin and its module."""
    done = _bcfe(["run", "--help"], _with_plugin(tmp_path, "no_such_circle_module"))
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
    err = " ".join(done.stderr.split())
    assert err.count("error:") == 1 and "scenario plugin 'circle'" in err and "no_such_circle_module" in err, err
