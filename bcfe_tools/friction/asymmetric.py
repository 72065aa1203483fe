"""Direction-dependent static friction: the paper's static model (Section IV) with its own
parameters for each direction of motion,

    τ_f(q̇) = sign(q̇) · [Fc⁺ + Fv1⁺ (1 − exp(−|q̇| / Fv2⁺))]   for q̇ > 0,
    τ_f(q̇) = sign(q̇) · [Fc⁻ + Fv1⁻ (1 − exp(−|q̇| / Fv2⁻))]   for q̇ ≤ 0.

Real harmonic drives often show a few per cent more friction in one direction; with equal
parameters both ways this is the static model. A constant torque offset (gravity-model or
sensor bias) is not part of the friction model: it belongs to identification. Zero at q̇ = 0;
with a smoothed sign (the feed-forward's tanh) it stays continuous through zero.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from bcfe_tools.friction.base import FrictionModel, Parameter, Params


@dataclass(frozen=True)
class AsymmetricParams(Params):
    """Per-direction static-model parameters of one joint (SI units).

    Attributes:
        Fc_pos, Fv1_pos [N m], Fv2_pos [rad/s]: for q̇ > 0;
        Fc_neg, Fv1_neg [N m], Fv2_neg [rad/s]: for q̇ < 0 (magnitudes, ≥ 0; Fv2 > 0).
    """

    Fc_pos: float
    Fv1_pos: float
    Fv2_pos: float
    Fc_neg: float
    Fv1_neg: float
    Fv2_neg: float


def _law(qd, p, s, ops):
    Fc_p, Fv1_p, Fv2_p, Fc_n, Fv1_n, Fv2_n = p
    a = ops.fabs(qd)
    g_pos = Fc_p + Fv1_p * (1.0 - ops.exp(-a / Fv2_p))
    g_neg = Fc_n + Fv1_n * (1.0 - ops.exp(-a / Fv2_n))
    return s * ops.where(qd > 0, g_pos, g_neg)


def kernel(p, v, s):
    """The law on the tick's numbers: p = (Fc⁺, Fv1⁺, Fv2⁺, Fc⁻, Fv1⁻, Fv2⁻), velocity v, sign s."""
    if v > 0.0:
        return s * (p[0] + p[1] * (1.0 - math.exp(-v / p[2])))
    return s * (p[3] + p[4] * (1.0 - math.exp(v / p[5])))


MODEL = FrictionModel(
    name="asymmetric",
    parameters=(Parameter("Fc_pos", "N m", doc="Coulomb level, q̇ > 0", temperature="coulomb"),
                Parameter("Fv1_pos", "N m", doc="exponential-viscous amplitude, q̇ > 0", temperature="viscous"),
                Parameter("Fv2_pos", "rad/s", lower_open=True, doc="exponential-viscous velocity scale, q̇ > 0"),
                Parameter("Fc_neg", "N m", doc="Coulomb level, q̇ < 0", temperature="coulomb"),
                Parameter("Fv1_neg", "N m", doc="exponential-viscous amplitude, q̇ < 0", temperature="viscous"),
                Parameter("Fv2_neg", "rad/s", lower_open=True, doc="exponential-viscous velocity scale, q̇ < 0")),
    params_type=AsymmetricParams, law=_law, kernel_code=3, kernel=kernel,
    doc="the static model with per-direction Fc, Fv1, Fv2")
