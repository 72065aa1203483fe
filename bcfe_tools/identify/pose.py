"""The sweep pose of each joint, chosen from gravity (model only).

Joint k's friction is identified from τ − g(q) on its plateaus; what the model cannot
remove is the load-dependent part of the real friction (Coulomb grows with the link-side
load), so the sweep should run where the gravity torque on joint k is small and varies
little. For each joint, the pose minimises the RMS of g_k over joint k's sweep interval
(centre ± ``half_span``): for a joint whose axis can be made vertical (the first joint, or
a wrist joint below a pitch joint) that is g_k ≡ 0; for a pitch joint it is the arm
pointing up with the distal links folded so their centre of mass nears the axis. Every
joint stays ``margin`` inside its range; the search starts from q = 0 (clipped) and a few
seeded poses and keeps the best. ``joint_pose`` is the pose of one joint's experiment,
``SweepPose`` records the gravity torque there.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from bcfe_tools.dynamics import RigidBody

N_SAMPLES = 9  # points of the sweep interval at which g_k is evaluated


@dataclass(frozen=True)
class SweepPose:
    """Pose [rad] (n,) for sweeping joint k, and the gravity torque on joint k over its
    sweep interval there: rms, max |g_k| [N m]."""

    q: np.ndarray
    gravity_rms: float
    gravity_max: float


def _interval(robot, k: int, half_span: float, margin: float) -> tuple[float, float]:
    lo = robot.lower[k] + margin + half_span if np.isfinite(robot.lower[k]) else -np.inf
    hi = robot.upper[k] - margin - half_span if np.isfinite(robot.upper[k]) else np.inf
    if lo > hi:  # the range is shorter than the span: centre it
        mid = 0.5 * (robot.lower[k] + robot.upper[k])
        lo = hi = mid
    return lo, hi


def joint_pose(robot, k: int, rb: RigidBody | None = None, half_span: float = 1.0, margin: float = 0.3,
               seed: int = 0, starts: int = 6) -> SweepPose:
    """The gravity-chosen sweep pose of joint ``k`` (module docstring). Deterministic."""
    rb = RigidBody(robot) if rb is None else rb
    n = robot.n
    lo = np.where(np.isfinite(robot.lower), robot.lower + margin, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper - margin, np.pi)
    bad = lo > hi
    lo[bad] = hi[bad] = 0.5 * (robot.lower[bad] + robot.upper[bad])
    lo, hi = np.maximum(lo, -np.pi), np.minimum(hi, np.pi)
    clo, chi = _interval(robot, k, half_span, margin)
    lo[k], hi[k] = max(clo, -np.pi), min(chi, np.pi)
    if lo[k] > hi[k]:
        lo[k] = hi[k] = 0.5 * (lo[k] + hi[k])
    offs = np.linspace(-half_span, half_span, N_SAMPLES)
    scale = max(float(np.abs(rb.gravity(np.clip(np.zeros(n), lo, hi))).max()), 1.0)

    def g_k(q):
        x = q.copy()
        out = np.empty(N_SAMPLES)
        for i, o in enumerate(offs):
            x[k] = q[k] + o
            out[i] = rb.gravity(x)[k]
        return out

    q_home = np.clip(np.zeros(n), lo, hi)

    def cost(q):  # RMS gravity on joint k, plus a small pull toward q = 0 (a unique answer)
        return float(np.mean((g_k(q) / scale) ** 2) + 1e-4 * np.sum((q - q_home) ** 2))

    rng = np.random.default_rng([seed, k])
    x0s = [q_home] + [rng.uniform(lo, hi) for _ in range(starts - 1)]
    best = None
    for x0 in x0s:
        r = minimize(cost, x0, method="L-BFGS-B", bounds=list(zip(lo, hi)), options={"maxiter": 200})
        if best is None or r.fun < best.fun:
            best = r
    q = np.clip(best.x, lo, hi)
    g = g_k(q)
    return SweepPose(q=q, gravity_rms=float(np.sqrt(np.mean(g ** 2))), gravity_max=float(np.abs(g).max()))
