"""Which runs `bcfe run` makes: each registered scenario's default runs
(:meth:`~.base.Scenario.runs`), optionally filtered by mode or replaced by constant bounds,
each scenario's set preceded by its ideal motion (friction-free plant, perfect sensors),
which the metrics compare against.
"""
from __future__ import annotations

from collections.abc import Sequence

from bcfe_tools.errors import RunError
from bcfe_tools.scenarios.registry import SCENARIOS
from bcfe_tools.scenarios.trace import MODES, RunSpec, bounded_run, ideal_run


def plan_runs(scenario: str = "all", mode: str | None = None,
              alphas: Sequence[float] | None = None) -> list[RunSpec]:
    """The runs to make, ideal motions first.

    ``scenario``: a registered name or ``all``. ``mode``: keep only that mode's runs (default
    set). ``alphas``: constant bounds to run instead of the default runs (implies mode
    bounded; the fitted f(q̇) run is then left out). RunError names a bad value.
    """
    if scenario != "all" and scenario not in SCENARIOS:
        raise RunError(f"--scenario: unknown scenario '{scenario}' (expected {', '.join(SCENARIOS)} or all)")
    if mode is not None and mode not in MODES:
        raise RunError(f"--mode: unknown mode '{mode}' (expected one of: {', '.join(MODES)})")
    if alphas:
        if mode not in (None, "bounded"):
            raise RunError(f"--alpha applies to mode 'bounded' only, not '{mode}'")
        bad = [a for a in alphas if not (a >= 0.0 and a < float("inf"))]
        if bad:
            raise RunError(f"--alpha: expected finite values >= 0 N m, got {bad[0]}")
    names = tuple(SCENARIOS) if scenario == "all" else (scenario,)
    runs: list[RunSpec] = []
    for name in names:
        if alphas:
            chosen = [bounded_run(name, a) for a in alphas]
        else:
            chosen = [r for r in SCENARIOS[name].runs() if mode is None or r.mode == mode]
        if chosen:  # a scenario without runs of the mode is left out, ideal motion included
            runs += [ideal_run(name)] + chosen
    if not runs:
        have = sorted({r.mode for n in names for r in SCENARIOS[n].runs()})
        raise RunError(f"--mode {mode}: scenario {scenario} has no such runs (its modes: {', '.join(have)})")
    return runs
