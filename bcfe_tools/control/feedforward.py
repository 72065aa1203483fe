"""Friction feed-forward τ̂_f (the paper's Section III-B), applied to the real plant only.

The config gives per joint the static model (Section IV) or LuGre. On the controller LuGre
is used through its steady-state curve sign(q̇) g(q̇) + σ2 q̇, not by integrating the bristle
state z: z is not measurable, an open-loop z integration driven by a differenced encoder
velocity drifts in presliding, and the compensation bound was fitted to residuals against
that same steady-state curve. sign(q̇) is smoothed as tanh(q̇ / width) so the command is
continuous through zero velocity (default width 0.01 rad/s, about 13 encoder quanta per
millisecond on an Indy7 joint; tanh(x) > 0.99 beyond 2.65 widths, i.e. 0.027 rad/s).

This module is the numpy reference; the tick uses the same law in ``_kernels.friction_ff``.
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from bcfe_tools.friction import LugreParams, StaticParams, lugre_steady_state, static_friction

DEFAULT_SIGN_WIDTH = 0.01  # [rad/s]


def pack_friction(friction: Mapping, joint_names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Kernel form of the config's friction: model codes (n,) and parameters (4, n).

    Codes: 0 none, 1 static (Fc, Fv1, Fv2, 0), 2 LuGre steady state (Fc, Fs, vs, σ2).
    """
    n = len(joint_names)
    codes = np.zeros(n, dtype=np.int64)
    par = np.zeros((4, n))
    par[2] = 1.0  # harmless divisor where no model
    for i, j in enumerate(joint_names):
        fp = friction[j]
        if isinstance(fp, StaticParams):
            codes[i] = 1
            par[:3, i] = fp.Fc, fp.Fv1, fp.Fv2
        elif isinstance(fp, LugreParams):
            codes[i] = 2
            par[:, i] = fp.Fc, fp.Fs, fp.vs, fp.sigma2
        elif fp is not None:
            raise TypeError(f"friction.{j}: expected StaticParams, LugreParams or None, got {type(fp).__name__}")
    return codes, par


def friction_feedforward(dq, friction: Mapping, joint_names: tuple[str, ...],
                         width: float = DEFAULT_SIGN_WIDTH) -> np.ndarray:
    """τ̂_f [N m] (n,) at joint velocities ``dq`` [rad/s] (n,), sign smoothed over ``width`` [rad/s]."""
    dq = np.asarray(dq, dtype=float)
    out = np.zeros_like(dq)
    for i, j in enumerate(joint_names):
        fp = friction[j]
        s = np.tanh(dq[i] / width)
        if isinstance(fp, StaticParams):
            out[i] = static_friction(dq[i], fp.Fc, fp.Fv1, fp.Fv2, sign=s)
        elif isinstance(fp, LugreParams):
            out[i] = lugre_steady_state(dq[i], fp.Fc, fp.Fs, fp.vs, fp.sigma2, sign=s)
    return out
