"""Scenarios on the simulated robot, as a registry: ``SCENARIOS`` maps a name to a
:class:`~.base.Scenario`, one object carrying its geometry (:meth:`~.base.Scenario.setup`),
its runs, its metrics, its figures and its expectations. Bundled: the paper's Exp1
(rectangle tracking in free space) and Exp2 (the same against a plate, then a push).

    from bcfe_tools.scenarios import SCENARIOS, plan_runs, run_experiments
    setup = SCENARIOS["exp1"].build(robot, duration=5.0)
    outcome = run_experiments(plan_runs("all"))      # what `bcfe run` does

Modules: :mod:`.base` (Scenario, Setup, ReferencePath, option, Check), :mod:`.registry`
(SCENARIOS, register, the registered options), one module per scenario (:mod:`.exp1`,
:mod:`.exp2`, sharing :mod:`.rectangle`, :mod:`.path` and :mod:`.ik`), :mod:`.simulate` (one
closed-loop run), :mod:`.plan` (which runs), :mod:`.metrics` and :mod:`.report` (numbers,
checks, table), :mod:`.figures` (Fig-6/Fig-7), :mod:`.runner` (prepare and run),
:mod:`.run_context` (config resolution), :mod:`.execution` (the (run, seed) jobs, workers),
:mod:`.outputs` (metrics.json, table, figures, traces), :mod:`.bands` (the seeds' bands),
:mod:`.robustness` (the robustness options' ranges). Adding a scenario: one module
registering it, its options and its path, imported from anywhere (inside the package: its
import line below; in another package: its entry point in the group ``bcfe.scenarios``);
docs/architecture.md. See docs/scenarios.md.
"""
from bcfe_tools.scenarios.base import Check, ReferencePath, Scenario, Setup, option
from bcfe_tools.scenarios.registry import SCENARIOS, build_scenario, get_scenario, register

# The bundled scenarios register themselves on import; a new bundled scenario adds its line
# here. Other packages' scenarios come through their entry points (registry.PLUGIN_GROUP).
from bcfe_tools.scenarios import exp1, exp2  # noqa: E402,F401  isort: skip
from bcfe_tools.scenarios.registry import load_plugins  # noqa: E402

load_plugins()

from bcfe_tools.scenarios.plan import plan_runs  # noqa: E402
from bcfe_tools.scenarios.runner import RunOutcome, run_experiments  # noqa: E402
from bcfe_tools.scenarios.trace import RunSpec, Trace  # noqa: E402

__all__ = ["SCENARIOS", "Check", "ReferencePath", "RunOutcome", "RunSpec", "Scenario", "Setup", "Trace",
           "build_scenario", "get_scenario", "option", "plan_runs", "register", "run_experiments"]
