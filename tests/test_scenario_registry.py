"""The scenario registry: every scenario is one registered object that `bcfe run` finds."""
from __future__ import annotations

import json

import pytest

from bcfe_tools.errors import RunError
from bcfe_tools.scenarios import SCENARIOS, Check, Scenario, Setup, build_scenario, plan_runs, register
from bcfe_tools.scenarios.exp1 import Exp1
from bcfe_tools.scenarios.runner import run_experiments
from bcfe_tools.scenarios.trace import nric_run


def test_bundled_scenarios_are_registered():
    """exp1 and exp2 are in SCENARIOS, each a Scenario under its own name."""
    assert list(SCENARIOS)[:2] == ["exp1", "exp2"]
    assert all(isinstance(s, Scenario) and s.name == n for n, s in SCENARIOS.items())


def test_registering_a_name_twice_is_refused():
    """A second scenario under an existing name raises instead of replacing the first."""
    with pytest.raises(ValueError, match="twice"):
        register(type("Again", (Exp1,), {}))


def test_build_scenario_refuses_an_unknown_option(robot):
    """An option no scenario knows is a RunError naming it."""
    with pytest.raises(RunError, match="wobble"):
        build_scenario("exp1", robot, wobble=1.0)


class _Short(Exp1):
    """Exp1's geometry, one nric run, one metric and one expectation of its own."""

    name = "short"

    def runs(self):
        return [nric_run(self.name)]

    def metrics(self, setup, trace, ideal):
        return {"final_time_s": float(trace.t[-1])}

    def figures(self, setup, traces, ideal, out_dir):
        return []

    def expectations(self, entries, fitted_is_constant=False):
        return [Check("short_ran", "the run reached 0.1 s", f"{entries[0]['final_time_s']:.3f} s",
                      entries[0]["final_time_s"] >= 0.1)]


@pytest.fixture
def short_registered():
    register(_Short)
    yield SCENARIOS["short"]
    SCENARIOS.pop("short")


def test_a_new_scenario_is_one_registered_class(short_registered, robot, tmp_path, monkeypatch):
    """A scenario registered from outside the package is planned, run, measured and checked
    by the unchanged runner."""
    monkeypatch.setenv("BCFE_RUNS", str(tmp_path / "runs"))
    assert isinstance(build_scenario("short", robot), Setup)
    runs = plan_runs("short")
    assert [r.key for r in runs] == ["short/ideal", "short/nric"]
    out = run_experiments(runs, out=tmp_path / "out", duration=0.1, save_traces=False)
    doc = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert [e["run"] for e in doc["runs"]] == ["nric"]
    assert doc["runs"][0]["final_time_s"] == pytest.approx(0.1)
    assert [c.name for c in out.checks] == ["short_ran"] and out.checks[0].holds
