"""Friction feed-forward τ̂_f (the paper's Section III-B), applied to the real plant only.

The config gives per joint one of the friction models of :data:`bcfe_tools.friction.MODELS`
(the paper's static model of Section IV, LuGre, the asymmetric static model). On the controller LuGre
is used through its steady-state curve sign(q̇) g(q̇) + σ2 q̇, not by integrating the bristle
state z: z is not measurable, an open-loop z integration driven by a differenced encoder
velocity drifts in presliding, and the compensation bound was fitted to residuals against
that same steady-state curve. sign(q̇) is smoothed as tanh(q̇ / width) so the command is
continuous through zero velocity (default width 0.01 rad/s, about 13 encoder quanta per
millisecond on an Indy7 joint; tanh(x) > 0.99 beyond 2.65 widths, i.e. 0.027 rad/s).

Temperature: where the config has ``[temperature.<joint>]`` coefficients, the parameters are
taken at the measured motor temperature T (:func:`friction_at_temperature`: Coulomb-like
parameters × (1 + a_c (T − T_ref)), viscous-like × (1 + a_v (T − T_ref))); without a measured
temperature they hold as written, i.e. at T_ref.

This module is the numpy reference; the tick uses the same laws in
:func:`bcfe_tools.friction.kernel.friction_ff` (on parameters re-packed by
:meth:`~bcfe_tools.control.nric.BoundedNric.set_temperature`).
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


def friction_at_temperature(friction: Mapping, temperature: Mapping, temp, joint_names: tuple[str, ...]) -> dict:
    """joint → parameters at the measured motor temperatures ``temp`` [°C] (n,) for the joints
    with coefficients in ``temperature`` (joint → :class:`~bcfe_tools.config.TemperatureCoeffs`);
    the others, and every joint when ``temp`` is None (no measurement: the nominal T_ref), as given."""
    out = dict(friction)
    if temp is None:
        return out
    temp = np.asarray(temp, dtype=float)
    for i, j in enumerate(joint_names):
        c, fp = temperature.get(j), friction[j]
        if c is None or fp is None or not np.isfinite(temp[i]):
            continue
        out[j] = fp.model.at_temperature(fp, c.a_coulomb, c.a_viscous, float(temp[i]) - c.t_ref)
    return out


def friction_feedforward(dq, friction: Mapping, joint_names: tuple[str, ...],
                         width: float = DEFAULT_SIGN_WIDTH, temperature: Mapping | None = None,
                         temp=None) -> np.ndarray:
    """τ̂_f [N m] (n,) at joint velocities ``dq`` [rad/s] (n,), sign smoothed over ``width`` [rad/s];
    with ``temperature`` (the config's coefficients) and the measured ``temp`` [°C] (n,), at
    that temperature (:func:`friction_at_temperature`)."""
    if temperature:
        friction = friction_at_temperature(friction, temperature, temp, joint_names)
    dq = np.asarray(dq, dtype=float)
    out = np.zeros_like(dq)
    for i, j in enumerate(joint_names):
        fp = friction[j]
        if fp is not None:
            out[i] = fp.steady_state(dq[i], sign=np.tanh(dq[i] / width))
    return out
