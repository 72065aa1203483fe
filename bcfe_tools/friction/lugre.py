"""LuGre friction (Canudas de Wit, Olsson, Åström, Lischinsky, IEEE TAC 1995).

    ż   = q̇ − σ0 |q̇| z / g(q̇)
    g   = Fc + (Fs − Fc) exp(−(q̇/vs)²)          (Stribeck curve)
    τ_f = σ0 z + σ1 ż + σ2 q̇

At constant velocity z → sign(q̇) g(q̇)/σ0, so the steady state is sign(q̇) g(q̇) + σ2 q̇.
The z dynamics are stiff (time constant g/(σ0|q̇|)); :func:`bristle_step` is the exact
solution for a step with q̇ frozen, stable at any step size, written once for numpy and
casadi (the plant's truth and the presliding fit both use it).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bcfe_tools.friction._ops import backend
from bcfe_tools.friction.base import FrictionModel, Parameter, Params


@dataclass(frozen=True)
class LugreParams(Params):
    """LuGre parameters for one joint.

    Attributes:
        Fc: Coulomb level [N m]; Fs: static (breakaway) level [N m], Fs ≥ Fc;
        vs: Stribeck velocity [rad/s]; sigma0: bristle stiffness [N m/rad];
        sigma1: bristle damping [N m s/rad]; sigma2: viscous coefficient [N m s/rad].
    """

    Fc: float
    Fs: float
    vs: float
    sigma0: float
    sigma1: float
    sigma2: float


def stribeck_g(qd, Fc, Fs, vs):
    """Stribeck curve g(q̇) = Fc + (Fs − Fc) exp(−(q̇/vs)²) [N m]; numpy or casadi."""
    ops = backend(qd, Fc, Fs, vs)
    return Fc + (Fs - Fc) * ops.exp(-((qd / vs) ** 2))


def _law(qd, p, s, ops):
    Fc, Fs, vs, _, _, sigma2 = p
    return s * stribeck_g(qd, Fc, Fs, vs) + sigma2 * qd


def linear_basis(v, vs: float):
    """The steady state's columns in (Fc, Fs − Fc, σ2) at velocities ``v`` [rad/s] for the
    Stribeck velocity ``vs`` [rad/s]: (N, 3) = [sign(q̇), sign(q̇) exp(−(q̇/vs)²), q̇]."""
    sg = np.sign(v)
    return np.column_stack([sg, sg * np.exp(-((v / vs) ** 2)), v])


def kernel(p, v, s):
    """The steady state on the tick's numbers: p = (Fc, Fs, vs, σ0, σ1, σ2), velocity v, sign s."""
    r = v / p[2]
    return s * (p[0] + (p[1] - p[0]) * math.exp(-r * r)) + p[5] * v


MODEL = FrictionModel(
    name="lugre",
    parameters=(Parameter("Fc", "N m", doc="Coulomb level", temperature="coulomb"),
                Parameter("Fs", "N m", lower_open=True, doc="static (breakaway) level", temperature="coulomb",
                          above="Fc"),
                Parameter("vs", "rad/s", lower_open=True, doc="Stribeck velocity", search=(0.3, 0.5)),
                Parameter("sigma0", "N m/rad", lower_open=True, doc="bristle stiffness", steady_hold=1.0),
                Parameter("sigma1", "N m s/rad", doc="bristle damping", steady_hold=0.0),
                Parameter("sigma2", "N m s/rad", doc="viscous coefficient", temperature="viscous")),
    params_type=LugreParams, law=_law, kernel_code=2, kernel=kernel, linear_basis=linear_basis,
    doc="LuGre (Canudas de Wit et al. 1995); steady state sign(q̇) g(q̇) + σ2 q̇")


def lugre_steady_state(qd, Fc, Fs, vs, sigma2, sign=None):
    """Steady-state LuGre friction sign(q̇) g(q̇) + σ2 q̇ [N m]; ``sign`` may be smoothed."""
    return MODEL.steady_state(qd, (Fc, Fs, vs, 1.0, 0.0, sigma2), sign)


def bristle_step(z, qd, h, ah):
    """Exact bristle update over a step ``h`` [s] with velocity ``qd`` [rad/s] frozen, given
    ``ah`` = a h with a = σ0|q̇|/g ≥ 0; numpy or casadi.

    ż = q̇ − a z ⇒ z(h) = z e^{−a h} + q̇ h φ(a h), φ(x) = (1 − e^{−x})/x, φ(0) = 1 (for
    x → 0 it tends to z + q̇ h). Returns (z_new [rad], zdot_mean [rad/s]), zdot_mean =
    (z_new − z)/h the step's mean bristle rate (for the σ1 ż term).
    """
    ops = backend(z, qd, ah)
    moving = ah > 0
    x = ops.where(moving, ah, 1.0)
    e = ops.exp(-x)
    z_new = ops.where(moving, z * e + qd * h * (1 - e) / x, z + qd * h)
    return z_new, (z_new - z) / h


def lugre_z_step(z, qd, h, Fc, Fs, vs, sigma0):
    """:func:`bristle_step` with a h = σ0 |q̇| h / g(q̇) from the LuGre parameters (numpy)."""
    ops = backend(z, qd)
    g = stribeck_g(qd, Fc, Fs, vs)
    return bristle_step(z, qd, h, sigma0 * ops.fabs(qd) / g * h)
