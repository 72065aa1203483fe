"""Checks the controller runs once (at reset, and on the first tick after it), not per tick
(the per-tick checks are compiled into the kernel: :mod:`.plausibility`)."""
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
    problem = shape_problem(task, n, q, dq, target)
    if problem is not None:
        raise ControlError(problem)


def shape_problem(task: bool, n: int, q, dq, target) -> str | None:
    """The first of q, q̇ or a target field that is not what the kernel reads, as a message."""
    kind = TaskTarget if task else JointTarget
    if not isinstance(target, kind):
        return (f"step: target is a {type(target).__name__}; this {'task' if task else 'joint'}-space "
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
            return f"step: {name} must be a float64 numpy array of shape {shape}, got {got}"
    return None


#: Sampling ratio dt·(K + 1/γ²)/m_eff that :func:`gains_for_rate` aims at (well below the
#: warning at 1: the sampled auxiliary pole 1 − ratio stays real and positive).
TARGET_SAMPLING_RATIO = 0.8


def gains_for_rate(K, gamma, m_eff, rate_hz: float, ratio: float = TARGET_SAMPLING_RATIO) -> np.ndarray:
    """NRIC K [N m s/rad] (n,) that passes :func:`check_sampling` at ``rate_hz`` [Hz].

    Each joint keeps its K where dt·(K + 1/γ²)/m_eff ≤ ``ratio`` already, else gets
    K = ratio·m_eff/dt − 1/γ² (γ is kept; it sets the ISS gain of eq. (3), not the
    sampled pole). ``m_eff`` [kg m²] (n,): the smallest 1/(M⁻¹)_ii the arm reaches
    (:func:`smallest_effective_inertia`).

    Raises:
        ConfigError: a rate so low that even K = 0 fails (1/γ² alone exceeds the ratio).
    """
    K = np.asarray(K, dtype=float)
    inv_g2 = 1.0 / np.asarray(gamma, dtype=float) ** 2
    m_eff = np.asarray(m_eff, dtype=float)
    dt = 1.0 / float(rate_hz)
    k_max = ratio * m_eff / dt - inv_g2
    if np.any(k_max <= 0):
        i = int(np.argmin(k_max))
        raise ConfigError(f"control_rate_hz = {rate_hz:g} Hz is too low for joint {i}: even K = 0 gives "
                          f"dt/(γ² m_eff) > {ratio:g}; raise the rate or γ")
    return np.minimum(K, k_max)


def default_nric_gains(m_eff, rate_hz: float, ratio: float = TARGET_SAMPLING_RATIO,
                       gamma_share: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """NRIC (K [N m s/rad], γ) (n,) for an arm without tuned gains (`bcfe init-robot`):
    1/γ² = ``gamma_share``·K and K from :func:`gains_for_rate`, so that
    dt·(K + 1/γ²)/m_eff = ``ratio`` exactly at the lightest pose (``m_eff`` [kg m²] (n,)
    from :func:`smallest_effective_inertia`, ``rate_hz`` [Hz])."""
    m_eff = np.asarray(m_eff, dtype=float)
    kc = ratio * m_eff * float(rate_hz)
    gamma = np.sqrt((1.0 + gamma_share) / (gamma_share * kc))
    return gains_for_rate(np.full_like(m_eff, np.inf), gamma, m_eff, rate_hz, ratio), gamma


def smallest_effective_inertia(body, q_lo, q_hi, samples: int = 64, seed: int = 0) -> np.ndarray:
    """Smallest m_eff = 1/(M⁻¹)_ii [kg m²] (n,) over q = 0 and ``samples`` seeded uniform poses
    in [q_lo, q_hi] [rad] of a :class:`~bcfe_tools.dynamics.RigidBody` (q = 0 clipped into
    the range; infinite or wider-than-±π limits sampled within ±π)."""
    lo = np.maximum(np.where(np.isfinite(q_lo), q_lo, -np.pi), -np.pi)
    hi = np.minimum(np.where(np.isfinite(q_hi), q_hi, np.pi), np.pi)
    rng = np.random.default_rng(seed)
    poses = np.vstack([np.clip(np.zeros_like(lo), lo, hi), rng.uniform(lo, hi, size=(samples, lo.shape[0]))])
    return np.min([1.0 / np.diag(np.linalg.inv(body.mass_matrix(q))) for q in poses], axis=0)
