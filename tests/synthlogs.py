"""Seeded synthetic logs with the properties of real robots' logs (issue 10), on the 1-DoF
test models: ``wheel.xml`` (continuous joint, no gravity torque, inertia 0.06 kg m²) and
``pendulum.xml`` (limited joint, gravity).

The friction truth is the paper's static model with :data:`TRUTH` (no Stribeck hump), so a
fit that reports one has invented it. Every generator returns a DataFrame in the log format
(``t``, ``q_<joint>``, ``dq_<joint>``, ``tau_<joint>``) and takes a seed.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from bcfe_tools.friction import static_friction

DATA = Path(__file__).parent / "data"
WHEEL = DATA / "wheel.xml"
PENDULUM = DATA / "pendulum.xml"
J_WHEEL = 0.06  # [kg m²] inertia of the wheel about its axis
TRUTH = {"Fc": 1.2, "Fv1": 1.5, "Fv2": 0.4}  # [N m], [N m], [rad/s]


def true_friction(v: np.ndarray, truth: dict | None = None) -> np.ndarray:
    """The static-model truth [N m] at velocities ``v`` [rad/s]."""
    p = TRUTH if truth is None else truth
    return static_friction(np.asarray(v, float), p["Fc"], p["Fv1"], p["Fv2"])


def _integrate(t: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])


def wheel_frame(t, v, rng, *, dq_noise=2e-4, tau_noise=0.01, offset=0.0, q0=0.0, truth=None,
                joint="spin") -> pd.DataFrame:
    """A wheel log from the true velocity ``v`` [rad/s] at times ``t`` [s]: τ = J q̈ + τ_f(q̇)
    + offset + noise; q̇ measured with noise of std ``dq_noise`` (scalar or per sample)."""
    t, v = np.asarray(t, float), np.asarray(v, float)
    q = q0 + _integrate(t, v)
    a = np.gradient(v, t)
    tau = J_WHEEL * a + true_friction(v, truth) + offset + rng.normal(0.0, tau_noise, t.size)
    dq = v + rng.normal(0.0, 1.0, t.size) * dq_noise
    return pd.DataFrame({"t": t, f"q_{joint}": q, f"dq_{joint}": dq, f"tau_{joint}": tau})


def plateau_velocity(speeds, hold_s: float = 1.5, dt: float = 1e-3, accel: float = 4.0,
                     both: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(t [s], v [rad/s]) of constant-velocity plateaus at ``speeds``, each reached with a
    ``accel`` [rad/s²] ramp from rest and followed by a stop (both directions: +v then −v)."""
    legs = []
    for s in speeds:
        for sg in ((1, -1) if both else (1,)):
            ramp = np.arange(0, s, accel * dt)
            legs += [sg * ramp, np.full(int(hold_s / dt), sg * s), sg * ramp[::-1], np.zeros(int(0.2 / dt))]
    v = np.concatenate([np.zeros(int(0.2 / dt))] + legs)
    return np.arange(v.size) * dt, v


def sweep(seed: int = 0, *, both: bool = True, speeds=None, hold_s: float = 1.5, offset: float = 0.0,
          q0: float = 0.0, truth=None) -> pd.DataFrame:
    """A clean plateau sweep of the wheel (2e-4 rad/s velocity noise, 0.01 N m torque noise)."""
    speeds = np.geomspace(0.02, 2.0, 8) if speeds is None else speeds
    t, v = plateau_velocity(speeds, hold_s, both=both)
    return wheel_frame(t, v, np.random.default_rng(seed), offset=offset, q0=q0, truth=truth)


def wrapped(seed: int = 0) -> pd.DataFrame:
    """A sweep whose q is reported in [0, 2π), as some continuous joints do (many wraps)."""
    f = sweep(seed, q0=5.0, speeds=np.geomspace(0.05, 3.0, 8), hold_s=2.5)
    f["q_spin"] = np.mod(f["q_spin"], 2 * np.pi)
    return f


def multiturn(seed: int = 0) -> pd.DataFrame:
    """The :func:`wrapped` log unwrapped: positions of many turns on a joint without limits."""
    return sweep(seed, q0=5.0, speeds=np.geomspace(0.05, 3.0, 8), hold_s=2.5)


def short_runs(seed: int = 0, mirrored: bool = False) -> pd.DataFrame:
    """Ten 3-s runs from rest at 0.03–1.5 rad/s, 1-s time gaps between them (no samples), a
    20 % start overshoot, velocity noise std 0.016 rad/s at 0.03 (> 50 %), 0.012 at 0.3
    (4 %), 0.04 at 1.5 rad/s. ``mirrored`` adds each run in the negative direction too."""
    rng = np.random.default_rng(seed)
    dt, speeds = 1e-3, np.geomspace(0.03, 1.5, 10)
    wn, zeta = 12.0, 0.45  # step response: ~20 % overshoot, settled in ~0.6 s
    ts, vs, noise = [], [], []
    t0 = 0.0
    for s in speeds:
        for sg in ((1, -1) if mirrored else (1,)):
            tt = np.arange(int(3.0 / dt)) * dt
            wd = wn * np.sqrt(1 - zeta ** 2)
            step = 1 - np.exp(-zeta * wn * tt) * (np.cos(wd * tt) + zeta / np.sqrt(1 - zeta ** 2) * np.sin(wd * tt))
            stop = np.clip((3.0 - tt) / 0.15, 0, 1)  # 0.15 s stop at the end
            ts.append(t0 + tt)
            vs.append(sg * s * step * stop)
            noise.append(np.full(tt.size, np.interp(np.log(s), np.log([0.03, 0.3, 1.5]), [0.016, 0.012, 0.04])))
            t0 = ts[-1][-1] + 1.0  # a 1-s gap
    parts = []
    q_end = 0.0
    for t, v, n in zip(ts, vs, noise):
        f = wheel_frame(t, v, rng, dq_noise=n, tau_noise=0.03, q0=q_end)
        q_end = float(f["q_spin"].iloc[-1])
        parts.append(f)
    return pd.concat(parts, ignore_index=True)


def fourier(seed: int = 0, duration: float = 30.0, f0: float = 0.1, harmonics: int = 5,
            amplitude: float = 1.0, dt: float = 1e-3) -> pd.DataFrame:
    """A Fourier excitation of the wheel: q̇ = Σ_k a_k sin(2π k f0 t) + b_k cos(…), peak
    velocity ~``amplitude`` [rad/s]; no plateaus anywhere."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(duration / dt)) * dt
    a, b = rng.normal(0, 1, harmonics), rng.normal(0, 1, harmonics)
    w = 2 * np.pi * f0 * np.arange(1, harmonics + 1)
    v = np.sin(np.outer(t, w)) @ a + np.cos(np.outer(t, w)) @ b
    v *= amplitude / np.max(np.abs(v))
    return wheel_frame(t, v, rng)


def slow_continuous(seed: int = 0, duration: float = 40.0) -> pd.DataFrame:
    """Slow continuous motion: q = 0.6 sin(2π 0.05 t) (peak 0.19 rad/s), no plateaus."""
    t = np.arange(int(duration / 1e-3)) * 1e-3
    v = 0.6 * 2 * np.pi * 0.05 * np.cos(2 * np.pi * 0.05 * t)
    return wheel_frame(t, v, np.random.default_rng(seed))


def irregular(seed: int = 0) -> pd.DataFrame:
    """The :func:`sweep` sampled at irregular intervals, uniform in 1–8 ms."""
    rng = np.random.default_rng(seed)
    tf, vf = plateau_velocity(np.geomspace(0.02, 2.0, 8), 1.5, dt=2.5e-4)
    t = np.cumsum(rng.uniform(1e-3, 8e-3, int(tf[-1] / 4e-3) + 10))
    t = t[t < tf[-1]]
    v = np.interp(t, tf, vf)
    qf = _integrate(tf, vf)
    a = np.interp(t, tf, np.gradient(vf, tf))
    tau = J_WHEEL * a + true_friction(v) + rng.normal(0, 0.01, t.size)
    return pd.DataFrame({"t": t, "q_spin": np.interp(t, tf, qf), "dq_spin": v + rng.normal(0, 2e-4, t.size),
                         "tau_spin": tau})
