"""Friction samples from a log: τ_f = τ − RNEA(q, q̇, q̈), eq. (1) of the paper solved for τ_f
with τ_ext = 0:  M(q) q̈ + C(q, q̇) q̇ + g(q) = τ_m − τ_f.

q and q̇ are the logged (measured) signals; q̈ is the log's ``ddq_`` column when present,
otherwise a Savitzky–Golay derivative of the measured q̇. Joints of the model that the log
does not hold are taken as still at the user's pose (``--pose``, default 0).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bcfe_tools.control._rigid import inverse_dynamics_rows
from bcfe_tools.dynamics import RigidBody
from bcfe_tools.errors import LogError
from bcfe_tools.identify.log import Log

DDQ_WINDOW_S = 0.031  # [s] Savitzky–Golay window for q̈ from q̇


@dataclass(frozen=True)
class FrictionSamples:
    """Measured friction of one joint at every log sample, arrays (T,).

    Attributes: t [s], q [rad], dq [rad/s], friction [N m] (τ − RNEA), temp [°C] or None.
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    friction: np.ndarray
    temp: np.ndarray | None


def filtered_ddq(t: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """q̈ [rad/s²]: Savitzky–Golay derivative of the measured q̇ [rad/s] — the slope at each
    sample of the least-squares quadratic over ±``DDQ_WINDOW_S``/2 around it (zero phase).

    Uniform sampling: one convolution (np.gradient within half a window of the ends).
    Irregular sampling: the quadratic is fitted with every sample's own time, centred on
    the sample (so the slope is the derivative there, not at the window's mean time)."""
    t = np.asarray(t, float)
    dq = np.asarray(dq, float)
    steps = np.diff(t)
    dt = float(np.median(steps))
    if steps.max() - steps.min() > 1e-3 * dt:
        return _irregular_derivative(t, dq, DDQ_WINDOW_S / 2)
    m = max(int(round(DDQ_WINDOW_S / dt)) // 2, 2)
    out = np.gradient(dq, t)
    if dq.shape[0] <= 2 * m + 1:
        return out
    i = np.arange(-m, m + 1, dtype=float)
    kernel = i / (i @ i) / dt  # least-squares slope; the quadratic term does not change it
    out[m:-m] = np.convolve(dq, kernel[::-1], mode="valid")
    return out


def _irregular_derivative(t: np.ndarray, x: np.ndarray, half: float, chunk: int = 20000) -> np.ndarray:
    """Slope at each t_i of the least-squares quadratic in (t − t_i) over |t − t_i| ≤ ``half``
    (at least 2 neighbours each side where they exist); [x]/s."""
    n = t.shape[0]
    lo = np.searchsorted(t, t - half, side="left")
    hi = np.searchsorted(t, t + half, side="right")
    idx = np.arange(n)
    lo = np.minimum(lo, np.maximum(idx - 2, 0))
    hi = np.maximum(hi, np.minimum(idx + 3, n))
    width = int(np.max(hi - lo))
    out = np.empty(n)
    for a in range(0, n, chunk):
        b = min(a + chunk, n)
        cols = lo[a:b, None] + np.arange(width)[None, :]
        valid = cols < hi[a:b, None]
        cols = np.minimum(cols, n - 1)
        u = np.where(valid, t[cols] - t[a:b, None], 0.0)
        y = np.where(valid, x[cols], 0.0)
        w = valid.astype(float)
        # normal equations of y ≈ c0 + c1 u + c2 u², per row
        S = [np.sum(w * u ** k, axis=1) for k in range(5)]
        Y = [np.sum(w * y * u ** k, axis=1) for k in range(3)]
        M = np.stack([np.stack([S[0], S[1], S[2]], -1), np.stack([S[1], S[2], S[3]], -1),
                      np.stack([S[2], S[3], S[4]], -1)], -2)
        rhs = np.stack(Y, -1)
        det_ok = np.abs(np.linalg.det(M)) > 1e-300
        c = np.zeros((b - a, 3))
        c[det_ok] = np.linalg.solve(M[det_ok], rhs[det_ok][..., None])[..., 0]
        out[a:b] = c[:, 1]
    return out


def full_state(log: Log, robot, pose: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q, q̇, q̈) of every model joint, shape (T, n): logged joints from the log, others
    still at ``pose`` [rad] (n,) (zeros by default)."""
    n, T = robot.n, len(log)
    pose = np.zeros(n) if pose is None else np.asarray(pose, dtype=float)
    if pose.shape != (n,):
        raise LogError(f"--pose needs {n} values (one per joint of {robot.name}), got {pose.size}")
    q = np.tile(pose, (T, 1))
    dq = np.zeros((T, n))
    ddq = np.zeros((T, n))
    for name, j in log.joints.items():
        k = robot.joint_index(name)
        q[:, k], dq[:, k] = j.q, j.dq
        ddq[:, k] = j.ddq if j.ddq is not None else filtered_ddq(log.t, j.dq)
    return q, dq, ddq


def friction_samples(log: Log, robot, pose: np.ndarray | None = None,
                     rigid_body: RigidBody | None = None) -> dict[str, FrictionSamples]:
    """Measured friction τ − RNEA [N m] of every logged joint at every sample."""
    rb = rigid_body if rigid_body is not None else RigidBody(robot)
    q, dq, ddq = full_state(log, robot, pose)
    rnea = inverse_dynamics_rows(rb, q, dq, ddq)  # [N m] (T, n)
    out = {}
    for name, j in log.joints.items():
        k = robot.joint_index(name)
        out[name] = FrictionSamples(t=log.t, q=j.q, dq=j.dq, friction=np.asarray(j.tau) - rnea[:, k], temp=j.temp)
    return out


@dataclass(frozen=True)
class PlateauPoint:
    """One point of the friction–velocity curve: a plateau's mean.

    Attributes: velocity [rad/s]; friction: mean over the steady part [N m]; stderr: its
    standard error from batch means [N m]; n: steady samples.
    """

    velocity: float
    friction: float
    stderr: float
    n: int


def plateau_point(friction: np.ndarray, velocity: float, n_batches: int = 10) -> PlateauPoint:
    """Mean friction of a plateau's steady samples and its batch-means standard error."""
    f = np.asarray(friction, dtype=float)
    nb = min(n_batches, max(f.shape[0] // 20, 2))
    means = np.array([b.mean() for b in np.array_split(f, nb)])
    se = float(means.std(ddof=1) / np.sqrt(nb))
    return PlateauPoint(velocity=float(velocity), friction=float(f.mean()), stderr=se, n=int(f.shape[0]))
