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


def test_an_option_of_another_type_under_a_taken_name_is_refused():
    """One command-line option serves every scenario declaring its name: a second scenario
    declaring `speed` as a string is refused at registration, naming both."""
    from dataclasses import dataclass

    from bcfe_tools.scenarios import option

    @dataclass(frozen=True)
    class Wordy:
        speed: str = option("fast", "How fast.")

    with pytest.raises(ValueError, match="speed.*exp1"):
        register(type("Wordy", (Exp1,), {"name": "wordy", "Options": Wordy}))
    assert "wordy" not in SCENARIOS


def test_each_scenario_gets_its_own_options_and_a_foreign_one_is_named():
    """The runner hands a scenario only the options it declares; an option none of the planned
    scenarios takes names the scenarios that do; an unknown one lists every option."""
    from bcfe_tools.scenarios.registry import check_given, option_table, options_for

    given = {"speed": 0.06, "push_ramp": 1.0}
    assert options_for("exp1", given) == {"speed": 0.06} and options_for("exp2", given) == given
    assert option_table()["speed"][1] == ("exp1", "exp2") and option_table()["push_ramp"][1] == ("exp2",)
    check_given(["exp1", "exp2"], given)
    with pytest.raises(RunError, match="--push-ramp applies to scenario exp2 only, not to exp1"):
        check_given(["exp1"], given)
    with pytest.raises(RunError, match="unknown scenario option.*wobble.*speed"):
        check_given(["exp1"], {"wobble": 1})


def test_no_code_outside_the_bundled_scenarios_names_them():
    """No string in the code of bcfe_tools or the CLI (docstrings aside) names a bundled
    scenario, except in the scenarios' own modules (exp1.py, exp2.py and the rectangle they
    share): the runner, `bcfe run` and `bcfe tune` take everything from the registry."""
    import ast
    import re
    from pathlib import Path

    import bcfe_cli
    import bcfe_tools

    own = {"exp1.py", "exp2.py", "rectangle.py"}
    pattern = re.compile(r"\bexp[12]\b", re.IGNORECASE)
    found = []
    for root in (Path(bcfe_tools.__file__).parent, Path(bcfe_cli.__file__).parent):
        for p in sorted(root.rglob("*.py")):
            if p.parent.name == "scenarios" and p.name in own:
                continue
            tree = ast.parse(p.read_text())
            docs = {id(n.body[0].value) for n in ast.walk(tree)
                    if isinstance(n, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef)
                    and n.body and isinstance(n.body[0], ast.Expr) and isinstance(n.body[0].value, ast.Constant)}
            found += [f"{p.name}:{n.lineno}: {n.value!r}" for n in ast.walk(tree)
                      if isinstance(n, ast.Constant) and isinstance(n.value, str) and id(n) not in docs
                      and pattern.search(n.value)]
    assert not found, found
