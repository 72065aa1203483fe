"""Friction feed-forward τ̂_f (the paper's Section III-B), applied to the real plant only.

The config gives per joint one of the friction models of :data:`bcfe_tools.friction.MODELS`
(the paper's static model of Section IV, LuGre, the asymmetric static model). On the controller LuGre
is used through its steady-state curve sign(q̇) g(q̇) + σ2 q̇, not by integrating the bristle
state z: z is not measurable, an open-loop z integration driven by a differenced encoder
velocity drifts in presliding, and the compensation bound was fitted to residuals against
that same steady-state curve. sign(q̇) is smoothed as tanh(q̇ / width) so the command is
continuous through zero velocity (default width 0.01 rad/s, about 13 encoder quanta per
millisecond on an Indy7 joint; tanh(x) > 0.99 beyond 2.65 widths, i.e. 0.027 rad/s).

This module is the numpy reference; the tick uses the same laws in
:func:`bcfe_tools.friction.kernel.friction_ff`.
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from bcfe_tools.friction import N_KERNEL_PARAMS, Params
from bcfe_tools.friction.kernel import NONE

DEFAULT_SIGN_WIDTH = 0.01  # [rad/s]


def pack_friction(friction: Mapping, joint_names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Kernel form of the config's friction: model codes (n,) (each model's ``kernel_code``,
    0 for none) and parameters (N_KERNEL_PARAMS, n) (each model's ``kernel_params``)."""
    n = len(joint_names)
    codes = np.full(n, NONE, dtype=np.int64)
    par = np.ones((N_KERNEL_PARAMS, n))  # 1.0: a harmless divisor where no model
    for i, j in enumerate(joint_names):
        fp = friction[j]
        if fp is None:
            continue
        if not isinstance(fp, Params):
            raise TypeError(f"friction.{j}: expected a friction model's parameters or None, got {type(fp).__name__}")
        codes[i] = fp.model.kernel_code
        par[:, i] = fp.model.kernel_params(fp)
    return codes, par


def friction_feedforward(dq, friction: Mapping, joint_names: tuple[str, ...],
                         width: float = DEFAULT_SIGN_WIDTH) -> np.ndarray:
    """τ̂_f [N m] (n,) at joint velocities ``dq`` [rad/s] (n,), sign smoothed over ``width`` [rad/s]."""
    dq = np.asarray(dq, dtype=float)
    out = np.zeros_like(dq)
    for i, j in enumerate(joint_names):
        fp = friction[j]
        if fp is not None:
            out[i] = fp.steady_state(dq[i], sign=np.tanh(dq[i] / width))
    return out
