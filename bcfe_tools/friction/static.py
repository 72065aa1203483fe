"""The paper's static friction model (Section IV):

    τ_f(q̇) = sign(q̇) · [Fc + Fv1 (1 − exp(−|q̇| / Fv2))]

Monotone in |q̇| (no Stribeck dip); zero at q̇ = 0.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bcfe_tools.friction.base import FrictionModel, Parameter, Params


@dataclass(frozen=True)
class StaticParams(Params):
    """Parameters of the static model for one joint.

    Attributes:
        Fc: Coulomb friction [N m], ≥ 0.
        Fv1: exponential-viscous amplitude [N m], ≥ 0.
        Fv2: exponential-viscous velocity scale [rad/s], > 0.
    """

    Fc: float
    Fv1: float
    Fv2: float


def _law(qd, p, s, ops):
    Fc, Fv1, Fv2 = p
    return s * (Fc + Fv1 * (1.0 - ops.exp(-ops.fabs(qd) / Fv2)))


def linear_basis(v: np.ndarray, Fv2: float) -> np.ndarray:
    """The law's columns in (Fc, Fv1) at velocities ``v`` [rad/s] for the velocity scale
    ``Fv2`` [rad/s]: (N, 2) = [sign(q̇), sign(q̇)(1 − exp(−|q̇|/Fv2))], so τ_f = basis @ (Fc, Fv1)
    (the law is linear in Fc and Fv1; fits search Fv2 on a grid and solve for the rest)."""
    sg = np.sign(v)
    return np.column_stack([sg, sg * -np.expm1(-np.abs(v) / Fv2)])


def jacobian(v: np.ndarray, params) -> np.ndarray:
    """∂τ_f/∂(Fc, Fv1, Fv2) (N, 3) at velocities ``v`` [rad/s] (``params``: StaticParams, a
    mapping or a vector): [sign(q̇), sign(q̇)(1 − e), −sign(q̇) Fv1 e |q̇| / Fv2²], e = exp(−|q̇|/Fv2)
    (the first two are :func:`linear_basis`'s columns, here from the e the third needs)."""
    _, Fv1, Fv2 = MODEL.values(params)
    sg, av = np.sign(v), np.abs(v)
    e = np.exp(-av / Fv2)
    return np.column_stack([sg, sg * (1 - e), -sg * Fv1 * e * av / Fv2 ** 2])


def kernel(p, v, s):
    """The law on the tick's numbers: p = (Fc, Fv1, Fv2), velocity v [rad/s], sign s."""
    return s * (p[0] + p[1] * (1.0 - math.exp(-abs(v) / p[2])))


MODEL = FrictionModel(
    name="static",
    parameters=(Parameter("Fc", "N m", doc="Coulomb level", temperature="coulomb"),
                Parameter("Fv1", "N m", doc="exponential-viscous amplitude", temperature="viscous", search=(0.0, 50.0)),
                Parameter("Fv2", "rad/s", lower_open=True, doc="exponential-viscous velocity scale")),
    params_type=StaticParams, law=_law, kernel_code=1, kernel=kernel, linear_basis=linear_basis,
    doc="the paper's static model (Sec. IV): sign(q̇)[Fc + Fv1(1 − exp(−|q̇|/Fv2))]")


def static_friction(qd, Fc, Fv1, Fv2, sign=None):
    """τ_f = sign(q̇)[Fc + Fv1(1 − exp(−|q̇|/Fv2))] [N m] for velocity ``qd`` [rad/s].

    ``sign`` overrides sign(q̇) (e.g. a smooth sign inside an NLP); numpy or casadi input.
    """
    return MODEL.steady_state(qd, (Fc, Fv1, Fv2), sign)
