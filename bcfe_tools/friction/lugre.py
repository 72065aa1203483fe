"""LuGre friction (Canudas de Wit, Olsson, Åström, Lischinsky, IEEE TAC 1995).

    ż   = q̇ − σ0 |q̇| z / g(q̇)
    g   = Fc + (Fs − Fc) exp(−(q̇/vs)²)          (Stribeck curve)
    τ_f = σ0 z + σ1 ż + σ2 q̇

At constant velocity z → sign(q̇) g(q̇)/σ0, so the steady state is sign(q̇) g(q̇) + σ2 q̇.
The z dynamics are stiff (time constant g/(σ0|q̇|)); :func:`lugre_z_step` uses the exact
solution for a step with q̇ frozen, stable at any step size.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bcfe_tools.friction._ops import ops


@dataclass(frozen=True)
class LugreParams:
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

    def __post_init__(self) -> None:
        ok = self.Fc >= 0 and self.Fs > 0 and self.vs > 0 and self.sigma0 > 0 and self.sigma1 >= 0 and self.sigma2 >= 0
        if not ok:
            raise ValueError(f"LuGre needs Fc ≥ 0, Fs > 0, vs > 0, σ0 > 0, σ1 ≥ 0, σ2 ≥ 0; got {self}")

    def steady_state(self, qd):
        """Steady-state friction [N m] at constant velocity ``qd`` [rad/s]."""
        return lugre_steady_state(qd, self.Fc, self.Fs, self.vs, self.sigma2)

    def as_dict(self) -> dict[str, float]:
        return {k: float(getattr(self, k)) for k in ("Fc", "Fs", "vs", "sigma0", "sigma1", "sigma2")}


def stribeck_g(qd, Fc, Fs, vs):
    """Stribeck curve g(q̇) = Fc + (Fs − Fc) exp(−(q̇/vs)²) [N m]; numpy or casadi."""
    exp, _, _, _ = ops(qd)
    return Fc + (Fs - Fc) * exp(-((qd / vs) ** 2))


def lugre_steady_state(qd, Fc, Fs, vs, sigma2, sign=None):
    """Steady-state LuGre friction sign(q̇) g(q̇) + σ2 q̇ [N m]; ``sign`` may be smoothed."""
    s = np.sign(qd) if sign is None else sign
    return s * stribeck_g(qd, Fc, Fs, vs) + sigma2 * qd


def lugre_z_step(z, qd, h, Fc, Fs, vs, sigma0):
    """Exact bristle update over a step ``h`` [s] with velocity ``qd`` [rad/s] frozen.

    ż = q̇ − a z with a = σ0|q̇|/g ≥ 0 ⇒ z(h) = z_ss + (z − z_ss) e^{−a h}, z_ss = q̇/a;
    for q̇ → 0 it tends to z + q̇ h. Returns (z_new [rad], zdot_mean [rad/s]) where
    zdot_mean = (z_new − z)/h is the step's mean bristle rate (for the σ1 ż term).
    numpy arrays only (the plant and the presliding fit's simulator use it).
    """
    g = stribeck_g(qd, Fc, Fs, vs)
    a = sigma0 * np.abs(qd) / g
    ah = a * h
    # (1 - e^{-ah})/a written stably: h * phi(ah) with phi(x) = (1 - e^{-x})/x, phi(0) = 1
    phi = np.where(ah > 1e-8, -np.expm1(-ah) / np.where(ah > 1e-8, ah, 1.0), 1.0 - ah / 2)
    z_new = z * np.exp(-ah) + qd * h * phi
    return z_new, (z_new - z) / h
