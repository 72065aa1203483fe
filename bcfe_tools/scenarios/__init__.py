"""The paper's experiments on the simulated robot: Exp1 (rectangle tracking in free space)
and Exp2 (the same against an acrylic-like plate, then a push), their metrics and figures.

    from bcfe_tools.scenarios import build_scenario, plan_runs, run_experiments
    outcome = run_experiments(plan_runs("all"))      # what `bcfe run` does

Modules: :mod:`.path` (rectangle reference), :mod:`.ik` (start configuration),
:mod:`.spec` (Exp1/Exp2 as data), :mod:`.simulate` (one closed-loop run), :mod:`.plan`
(which runs), :mod:`.metrics` and :mod:`.report` (numbers, checks, table), :mod:`.figures`
(Fig-6/Fig-7), :mod:`.runner` (orchestration, workers, output folder). See docs/scenarios.md.
"""
from bcfe_tools.scenarios.plan import plan_runs
from bcfe_tools.scenarios.runner import RunOutcome, run_experiments
from bcfe_tools.scenarios.spec import SCENARIOS, Scenario, build_scenario
from bcfe_tools.scenarios.trace import RunSpec, Trace

__all__ = ["SCENARIOS", "RunOutcome", "RunSpec", "Scenario", "Trace", "build_scenario", "plan_runs",
           "run_experiments"]
