"""Which runs `bcfe run` makes (issue 5, §3).

Exp1: none, ff, bounded α ∈ {5, 10, 15, 30}, bounded with the config's fitted f(q̇), nric.
Exp2: bounded α = 15, the fitted f(q̇), nric. Each scenario also gets its ideal motion
(friction-free plant, perfect sensors), which the metrics compare against.
"""
from __future__ import annotations

from collections.abc import Sequence

from bcfe_tools.errors import RunError
from bcfe_tools.scenarios.simulate import MODES
from bcfe_tools.scenarios.spec import SCENARIOS
from bcfe_tools.scenarios.trace import RunSpec

EXP1_ALPHAS = (5.0, 10.0, 15.0, 30.0)
EXP2_ALPHAS = (15.0,)


def _default(scenario: str) -> list[RunSpec]:
    alphas = EXP1_ALPHAS if scenario == "exp1" else EXP2_ALPHAS
    runs = [RunSpec(scenario, "none"), RunSpec(scenario, "ff", 0.0)] if scenario == "exp1" else []
    runs += [RunSpec(scenario, "bounded", a) for a in alphas]
    runs += [RunSpec(scenario, "bounded", None), RunSpec(scenario, "nric")]
    return runs


def plan_runs(scenario: str = "all", mode: str | None = None,
              alphas: Sequence[float] | None = None) -> list[RunSpec]:
    """The runs to make, ideal motions first.

    ``scenario``: exp1, exp2 or all. ``mode``: keep only that mode's runs (default set).
    ``alphas``: constant bounds to run instead of the default α list (implies mode bounded;
    the fitted f(q̇) run is then left out). RunError names a bad value.
    """
    if scenario not in SCENARIOS + ("all",):
        raise RunError(f"--scenario: unknown scenario '{scenario}' (expected exp1, exp2 or all)")
    if mode is not None and mode not in MODES:
        raise RunError(f"--mode: unknown mode '{mode}' (expected one of: {', '.join(MODES)})")
    if alphas:
        if mode not in (None, "bounded"):
            raise RunError(f"--alpha applies to mode 'bounded' only, not '{mode}'")
        bad = [a for a in alphas if not (a >= 0.0 and a < float("inf"))]
        if bad:
            raise RunError(f"--alpha: expected finite values >= 0 N m, got {bad[0]}")
    names = SCENARIOS if scenario == "all" else (scenario,)
    runs: list[RunSpec] = []
    for name in names:
        if alphas:
            chosen = [RunSpec(name, "bounded", float(a)) for a in alphas]
        else:
            chosen = [r for r in _default(name) if mode is None or r.mode == mode]
        if chosen:  # a scenario without runs of the mode is left out, ideal motion included
            runs += [RunSpec(name, "none", ideal=True)] + chosen
    if not runs:
        have = sorted({r.mode for n in names for r in _default(n)})
        raise RunError(f"--mode {mode}: scenario {scenario} has no such runs (its modes: {', '.join(have)})")
    return runs
