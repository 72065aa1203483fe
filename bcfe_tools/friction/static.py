"""The paper's static friction model (Section IV):

    τ_f(q̇) = sign(q̇) · [Fc + Fv1 (1 − exp(−|q̇| / Fv2))]

Monotone in |q̇| (no Stribeck dip); zero at q̇ = 0.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bcfe_tools.friction._ops import ops


@dataclass(frozen=True)
class StaticParams:
    """Parameters of the static model for one joint.

    Attributes:
        Fc: Coulomb friction [N m], ≥ 0.
        Fv1: exponential-viscous amplitude [N m], ≥ 0.
        Fv2: exponential-viscous velocity scale [rad/s], > 0.
    """

    Fc: float
    Fv1: float
    Fv2: float

    def __post_init__(self) -> None:
        if not (self.Fc >= 0 and self.Fv1 >= 0 and self.Fv2 > 0):
            raise ValueError(f"static friction needs Fc ≥ 0, Fv1 ≥ 0, Fv2 > 0; got {self}")

    def evaluate(self, qd):
        """Friction torque [N m] at joint velocity ``qd`` [rad/s] (numpy or casadi)."""
        return static_friction(qd, self.Fc, self.Fv1, self.Fv2)

    def as_dict(self) -> dict[str, float]:
        return {"Fc": float(self.Fc), "Fv1": float(self.Fv1), "Fv2": float(self.Fv2)}


def static_friction(qd, Fc, Fv1, Fv2, sign=None):
    """τ_f = sign(q̇)[Fc + Fv1(1 − exp(−|q̇|/Fv2))] [N m] for velocity ``qd`` [rad/s].

    ``sign`` overrides sign(q̇) (e.g. a smooth sign inside an NLP); numpy or casadi input.
    """
    exp, fabs, _, _ = ops(qd)
    s = np.sign(qd) if sign is None else sign
    return s * (Fc + Fv1 * (1.0 - exp(-fabs(qd) / Fv2)))
