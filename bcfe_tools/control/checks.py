"""Checks the controller runs once (at reset, and on the first tick after it), not per tick."""
from __future__ import annotations

import warnings

import numpy as np

from bcfe_tools.control.targets import JointTarget, TaskTarget
from bcfe_tools.errors import BcfeError, ConfigError


class ControlError(BcfeError):
    """The controller was used wrongly (state shape, non-finite reset state, step before reset)."""


def check_sampling(ratio: np.ndarray, kc: np.ndarray, dt: float, joint_names: tuple[str, ...]) -> None:
    """ConfigError if dt·Kc/m_eff ≥ 2 on some joint (unstable sampled loop); RuntimeWarning above 1.

    ``ratio`` from :meth:`BoundedNric.sampling_ratio`, ``kc`` = K + 1/γ² [N m s/rad], dt [s].
    """
    i = int(np.argmax(ratio))
    name, k, r = joint_names[i], float(kc[i]), float(ratio[i])
    m_eff = k * dt / r
    if r >= 2.0:
        raise ConfigError(
            f"nric.K: joint '{name}' has K + 1/γ² = {k:g} N m s/rad on an effective inertia of "
            f"{m_eff:.3g} kg m² at this pose; sampled at dt = {dt:g} s that loop is unstable "
            f"(dt·Kc/m = {r:.2f} ≥ 2). Lower K below {2 * m_eff / dt:.3g} or control at "
            f"≥ {k / (2 * m_eff):.0f} Hz")
    if r > 1.0:
        warnings.warn(
            f"joint '{name}': dt·(K + 1/γ²)/m_eff = {r:.2f} > 1 at dt = {dt:g} s, so the "
            f"auxiliary loop of eq. (3) rings at the Nyquist frequency and sensor lag can destabilise "
            f"it; K ≤ {m_eff / dt:.3g} N m s/rad or a rate ≥ {k / m_eff:.0f} Hz keeps it monotone",
            RuntimeWarning, stacklevel=3)


def check_inputs(task: bool, n: int, q, dq, target) -> None:
    """ControlError naming the first of q, q̇ or a target field that is not what the kernel reads."""
    kind = TaskTarget if task else JointTarget
    if not isinstance(target, kind):
        raise ControlError(f"step: target is a {type(target).__name__}; this {'task' if task else 'joint'}-space "
                           f"controller expects a {kind.__name__}")
    fields = {"q": (q, (n,)), "dq": (dq, (n,))}
    if task:
        fields.update({"TaskTarget.p": (target.p, (3,)), "TaskTarget.R": (target.R, (3, 3)),
                       "TaskTarget.v": (target.v, (6,)), "TaskTarget.a": (target.a, (6,))})
    else:
        fields.update({"JointTarget.q": (target.q, (n,)), "JointTarget.dq": (target.dq, (n,)),
                       "JointTarget.ddq": (target.ddq, (n,))})
    optional = ("TaskTarget.v", "TaskTarget.a", "JointTarget.dq", "JointTarget.ddq")
    for name, (x, shape) in fields.items():
        if x is None and name in optional:
            continue
        if not (isinstance(x, np.ndarray) and x.dtype == np.float64 and x.shape == shape):
            got = f"{type(x).__name__} {getattr(x, 'dtype', '')} {getattr(x, 'shape', '')}".strip()
            raise ControlError(f"step: {name} must be a float64 numpy array of shape {shape}, got {got}")
