"""Plausibility of what the controller is given: measurements and targets that are finite
but absurd latch the fault exactly like non-finite ones (docs/reliability.md).

A measurement is implausible when a joint is beyond its position range by more than
:data:`Q_MARGIN` (joints without a range: beyond ±:data:`Q_UNLIMITED`) or moves faster
than :data:`DQ_FACTOR` × its velocity limit (:data:`DQ_UNLIMITED` where the model gives
none). A target is implausible when it is not finite, a task-space position lies farther
than :data:`P_REACH` from the base, a velocity exceeds :data:`V_MAX` (task) or the joint
velocity bound, an acceleration exceeds :data:`A_MAX`, or its orientation is not a
rotation (R Rᵀ = I within :data:`ROT_TOL`, det R > 0); a joint-space position target obeys
the measurement's range rule. An input whose shape is not what the kernel indexes (SHAPE) is
caught before anything reads it, every tick. Without this, a controller without compensation
(``compensate=False``) saturated every joint on such inputs and latched nothing.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

Q_MARGIN = 0.5  # [rad] beyond the joint range
Q_UNLIMITED = 1e4  # [rad] for joints without a range (multi-turn)
DQ_FACTOR = 3.0  # [-] times the velocity limit
DQ_UNLIMITED = 50.0  # [rad/s] where the model gives no velocity limit
P_REACH = 10.0  # [m] task-space target distance from the base
V_MAX = 10.0  # [m/s, rad/s] task-space target velocity
A_MAX = 1e4  # [m/s², rad/s²] target acceleration

ROT_TOL = 1e-3  # [-] largest |(R Rᵀ − I)_ij| of a task-space target's orientation (det R must be > 0)

OK, NON_FINITE, Q_RANGE, DQ_LIMIT, TARGET, SHAPE = range(6)


def limits(robot) -> np.ndarray:
    """(3, n): lowest and highest plausible q [rad], largest plausible |q̇| [rad/s]."""
    lo = np.where(np.isfinite(robot.lower), robot.lower - Q_MARGIN, -Q_UNLIMITED)
    hi = np.where(np.isfinite(robot.upper), robot.upper + Q_MARGIN, Q_UNLIMITED)
    vmax = np.where(np.isfinite(robot.velocity_limit), DQ_FACTOR * robot.velocity_limit, DQ_UNLIMITED)
    return np.ascontiguousarray(np.vstack([lo, hi, vmax]), dtype=float)


@njit(cache=True)
def measurement_code(q, dq, L):
    """OK, NON_FINITE, Q_RANGE or DQ_LIMIT for measured q [rad], q̇ [rad/s] (n,) against L = limits()."""
    for i in range(q.shape[0]):
        if not (math.isfinite(q[i]) and math.isfinite(dq[i])):
            return NON_FINITE
    for i in range(q.shape[0]):
        if q[i] < L[0, i] or q[i] > L[1, i]:
            return Q_RANGE
        if abs(dq[i]) > L[2, i]:
            return DQ_LIMIT
    return OK


@njit(cache=True)
def tick_input_code(t, q, dq, L):
    """OK or the code of an implausible tick input: time t [s] not finite (NON_FINITE), else
    :func:`measurement_code` of q [rad], q̇ [rad/s]."""
    if not math.isfinite(t):
        return NON_FINITE
    return measurement_code(q, dq, L)


@njit(cache=True)
def task_target_code(p, R, v, a):
    """OK or TARGET for a task-space target p [m] (3,), R (3, 3), v [m/s, rad/s] (6,), a (6,)."""
    s = 0.0
    for i in range(3):
        if not math.isfinite(p[i]):
            return TARGET
        s += p[i] * p[i]
        for j in range(3):  # R Rᵀ = I within ROT_TOL (also catches NaN, zeros, all ones)
            d = R[i, 0] * R[j, 0] + R[i, 1] * R[j, 1] + R[i, 2] * R[j, 2] - (1.0 if i == j else 0.0)
            if not abs(d) <= ROT_TOL:
                return TARGET
    det = (R[0, 0] * (R[1, 1] * R[2, 2] - R[1, 2] * R[2, 1]) - R[0, 1] * (R[1, 0] * R[2, 2] - R[1, 2] * R[2, 0])
           + R[0, 2] * (R[1, 0] * R[2, 1] - R[1, 1] * R[2, 0]))
    if not det > 0.0:  # a reflection is no rotation
        return TARGET
    if s > P_REACH * P_REACH:
        return TARGET
    for k in range(6):
        if not (abs(v[k]) <= V_MAX and abs(a[k]) <= A_MAX):
            return TARGET
    return OK


@njit(cache=True)
def task_shape_code(n, q, dq, p, R, v, a):
    """OK or SHAPE: q, q̇ of length n, p (3,), R (3, 3), v and a (6,) — what the task-space
    kernel indexes; checked every tick before anything reads them (memory safety)."""
    if q.shape[0] != n or dq.shape[0] != n or p.shape[0] != 3 or v.shape[0] != 6 or a.shape[0] != 6:
        return SHAPE
    if R.shape[0] != 3 or R.shape[1] != 3:
        return SHAPE
    return OK


@njit(cache=True)
def joint_shape_code(n, q, dq, qd, dqd, ddqd):
    """OK or SHAPE: every joint-space input of length n (see :func:`task_shape_code`)."""
    if q.shape[0] != n or dq.shape[0] != n or qd.shape[0] != n or dqd.shape[0] != n or ddqd.shape[0] != n:
        return SHAPE
    return OK


@njit(cache=True)
def joint_target_code(qd, dqd, ddqd, L):
    """OK or TARGET for a joint-space target q_d [rad], q̇_d [rad/s], q̈_d [rad/s²] (n,)."""
    for i in range(qd.shape[0]):
        if not (L[0, i] <= qd[i] <= L[1, i] and abs(dqd[i]) <= L[2, i] and abs(ddqd[i]) <= A_MAX):
            return TARGET
    return OK


def describe(code: int, q, dq, L, names) -> str:
    """The reason of a fault code, naming the joint (for messages; not on the 1 kHz path)."""
    if code == NON_FINITE:
        return "non-finite measurement"
    if code == Q_RANGE:
        i = int(np.argmax((q < L[0]) | (q > L[1])))
        return (f"{names[i]} measured at q = {q[i]:g} rad, beyond its plausible range "
                f"[{L[0, i]:g}, {L[1, i]:g}] rad (joint range ± {Q_MARGIN:g} rad)")
    if code == DQ_LIMIT:
        i = int(np.argmax(np.abs(dq) > L[2]))
        return f"{names[i]} measured at |q̇| = {abs(dq[i]):g} rad/s, beyond {L[2, i]:g} rad/s"
    if code == TARGET:
        return "implausible target (non-finite, out of reach, too fast, or an orientation that is not a rotation)"
    if code == SHAPE:
        return "an input of the wrong shape"
    return "non-finite controller result"
