"""The compensation bound f_i(|q̇|) the controller gives the λ law of eq. (10), as a value.

    FittedBound()            the config's tables f_i(|q̇|) (``bcfe fit-bound``)
    ConstantBound(alpha, w)  the paper's constant f_i = α w_i (Sec. V; w = 1, 1, 1, .5, .5, .5)
    ZeroBound()              f = 0: Λ = I, every correction goes to the nominal plant (estimator)
    NoBound()                f = ∞: Λ = 0, plain NRIC

``BoundedNric(robot, cfg, bound=..., compensate=...)`` takes one of these. Each resolves,
for a config and joint order, to one table (breakpoints [rad/s], values [N m]) per joint,
piecewise linear in |q̇| and flat outside (a one-row table is a constant).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from bcfe_tools.control.split import alpha_bound
from bcfe_tools.errors import ConfigError

Table = tuple[np.ndarray, np.ndarray]  # (|q̇| breakpoints [rad/s] (m,), values [N m] (m,))


def _constant(values) -> list[Table]:
    return [(np.array([0.0]), np.array([float(v)])) for v in values]


class Bound:
    """Base of the bound types; ``kind`` names it in metrics and tables."""

    kind: ClassVar[str] = ""

    def tables(self, cfg, joint_names) -> list[Table]:
        """One (velocity [rad/s], value [N m]) table per joint of ``joint_names``."""
        raise NotImplementedError


@dataclass(frozen=True)
class FittedBound(Bound):
    """The config's bound tables ``cfg.bound[joint]`` (velocity, value)."""

    kind: ClassVar[str] = "config f(dq)"

    def tables(self, cfg, joint_names) -> list[Table]:
        return [(np.asarray(cfg.bound[j].velocity, float), np.asarray(cfg.bound[j].value, float))
                for j in joint_names]


@dataclass(frozen=True)
class ConstantBound(Bound):
    """f_i = α w_i [N m]: ``alpha`` ≥ 0 [N m] (∞ allowed), ``weights`` w (n,) ≥ 0, None for
    the paper's (1 on the first three joints, 0.5 on the rest)."""

    alpha: float
    weights: tuple[float, ...] | None = None
    kind: ClassVar[str] = "constant alpha*w"

    def __post_init__(self) -> None:
        if not (float(self.alpha) >= 0):
            raise ConfigError(f"bound alpha must be ≥ 0 [N m] (∞ allowed), got {self.alpha}")
        if self.weights is not None:
            w = tuple(float(x) for x in self.weights)
            if not all(x >= 0 and math.isfinite(x) for x in w):
                raise ConfigError(f"bound weights must be finite and ≥ 0, got {self.weights}")
            object.__setattr__(self, "weights", w)

    def tables(self, cfg, joint_names) -> list[Table]:
        n = len(joint_names)
        if self.weights is None:
            return _constant(alpha_bound(self.alpha, n))
        if len(self.weights) != n:
            raise ConfigError(f"bound weights: {len(self.weights)} values for {n} joints ({', '.join(joint_names)})")
        return _constant(float(self.alpha) * np.array(self.weights))


@dataclass(frozen=True)
class ZeroBound(Bound):
    """f = 0: nothing of τ_a reaches the real plant (Λ = I); with the feed-forward on, the ``ff`` run."""

    kind: ClassVar[str] = "zero"

    def tables(self, cfg, joint_names) -> list[Table]:
        return _constant(np.zeros(len(joint_names)))


@dataclass(frozen=True)
class NoBound(Bound):
    """f = ∞: all of τ_a reaches the real plant (Λ = 0), plain NRIC."""

    kind: ClassVar[str] = "unbounded"

    def tables(self, cfg, joint_names) -> list[Table]:
        return _constant(np.full(len(joint_names), np.inf))
