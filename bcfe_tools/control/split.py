"""The λ law of eq. (10): split the auxiliary input between the real and the nominal plant.

    λ_i = 0                      if |τ_a,i| ≤ f_i
    λ_i = 1 − f_i / |τ_a,i|      if |τ_a,i| > f_i

    to_real    = (I − Λ) τ_a     (compensation the real plant receives, |to_real_i| ≤ f_i)
    to_nominal = Λ τ_a           (the excess, fed to the nominal plant; Remark 1)

(I − Λ) τ_a is τ_a clipped to [−f_i, f_i], which is how it is computed here (no division,
exact at f_i = 0 and f_i = ∞). f = 0 gives the estimator (Λ = I, the ``ff`` mode); f = ∞
gives plain NRIC (Λ = 0).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from bcfe_tools.config.controller import paper_weights


class Split(NamedTuple):
    """Result of :func:`split_compensation`; unpacks as ``(to_real, to_nominal)``.

    Attributes:
        to_real: (I − Λ) τ_a [N m], shape (n,).
        to_nominal: Λ τ_a [N m], shape (n,).
    """

    to_real: np.ndarray
    to_nominal: np.ndarray

    @property
    def lam(self) -> np.ndarray:
        """λ_i of eq. (10) [-], shape (n,): to_nominal / τ_a, 0 where τ_a = 0."""
        tau_a = self.to_real + self.to_nominal
        out = np.zeros_like(tau_a)
        np.divide(self.to_nominal, tau_a, out=out, where=tau_a != 0)
        return out


def split_compensation(tau_a, bound) -> Split:
    """Split τ_a [N m] by the bound f [N m] (both shape (n,), or broadcastable) per eq. (10).

    Raises:
        ValueError: ``bound`` has a negative or NaN entry, or ``tau_a`` is not finite.
    """
    tau_a = np.asarray(tau_a, dtype=float)
    bound = np.asarray(bound, dtype=float)
    if np.any(~(bound >= 0)):
        raise ValueError(f"compensation bound must be ≥ 0 [N m] (∞ allowed), got {bound}")
    if not np.all(np.isfinite(tau_a)):
        raise ValueError(f"auxiliary input τ_a must be finite [N m], got {tau_a}")
    to_real = np.clip(tau_a, -bound, bound)
    return Split(to_real, tau_a - to_real)


def alpha_bound(alpha: float, n: int) -> np.ndarray:
    """The paper's constant bound α·w [N m] (:func:`~bcfe_tools.config.controller.paper_weights`:
    1 on the first three joints, 0.5 on the rest).

    Raises ConfigError unless α ≥ 0 (∞ allowed: plain NRIC); NaN or a negative α would
    make the clip of eq. (10) undefined or flip its sign.
    """
    from bcfe_tools.errors import ConfigError

    a = float(alpha)
    if not a >= 0:
        raise ConfigError(f"alpha must be ≥ 0 [N m] (∞ allowed), got {alpha}")
    return a * paper_weights(n)
