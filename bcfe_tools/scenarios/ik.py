"""Inverse kinematics for the scenarios' start configuration (pinocchio, damped least squares).

Only used offline, before a run: it picks a start configuration q0 whose TCP sits at the
rectangle's first corner with the requested orientation, and checks that the whole
rectangle is reachable well away from singularities and joint limits.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from bcfe_tools.dynamics import RigidBody
from bcfe_tools.errors import RunError


class IkResult(NamedTuple):
    """q [rad] (n,), residual norm of the 6-D pose error [m, rad], converged flag."""

    q: np.ndarray
    residual: float
    converged: bool


class UnreachablePath(RunError):
    """The path cannot be followed from the seed: ``point`` is the index of the first point
    that fails (the points before it pass), ``residual`` the IK residual there [m, rad] (0
    when the pose is reached but too close to a singularity or a joint limit)."""

    def __init__(self, message: str, point: int, residual: float = 0.0):
        super().__init__(message)
        self.point, self.residual = point, residual


class StartPose(NamedTuple):
    """A checked start configuration.

    q0 [rad] (n,); min_singular: smallest singular value of the TCP Jacobian over the
    rectangle's corners and edge midpoints [m or 1]; limit_margin: smallest distance to a
    joint limit over the same points [rad].
    """

    q0: np.ndarray
    min_singular: float
    limit_margin: float


def solve_ik(body: RigidBody, p: np.ndarray, R: np.ndarray, q_seed: np.ndarray,
             tol: float = 1e-9, iters: int = 200, damping: float = 1e-6) -> IkResult:
    """Damped least-squares IK for the TCP pose (p [m], R) from ``q_seed`` [rad].

    The error is the SE(3) log of the desired pose relative to the current one, expressed
    in the world-aligned TCP frame (matching :meth:`RigidBody.tcp_jacobian`).
    """
    q = np.array(q_seed, dtype=float)
    lo, hi = body.robot.lower, body.robot.upper
    err = np.inf
    for _ in range(iters):
        pc, Rc = body.tcp_pose(q)
        e = np.concatenate([p - pc, pin.log3(R @ Rc.T)])
        err = float(np.linalg.norm(e))
        if err < tol:
            return IkResult(q, err, True)
        J = body.tcp_jacobian(q)
        dq = J.T @ np.linalg.solve(J @ J.T + damping * np.eye(6), e)
        q = np.clip(q + dq, lo, hi)
    return IkResult(q, err, err < 1e-6)


def start_configuration(body: RigidBody, points: np.ndarray, R: np.ndarray,
                        q_seed: np.ndarray, min_singular: float = 0.1,
                        min_margin: float = 0.3) -> StartPose:
    """q0 with the TCP at ``points[0]`` [m] and rotation R; checked along ``points``.

    Walks IK from ``q_seed`` through every point (so the check follows the branch the
    controller will follow) and raises RunError naming the point when the pose cannot be
    reached, the Jacobian's smallest singular value drops below ``min_singular`` or a joint
    comes within ``min_margin`` [rad] of its limit (:class:`UnreachablePath`, a RunError).
    """
    q = np.asarray(q_seed, dtype=float)
    q0 = None
    sig, margin = np.inf, np.inf
    for k, p in enumerate(np.asarray(points, dtype=float)):
        res = solve_ik(body, p, R, q)
        if not res.converged:
            raise UnreachablePath(f"scenario start pose: TCP point {k} {np.round(p, 3).tolist()} m is not "
                                  f"reachable (IK residual {res.residual:.2e})", k, res.residual)
        q = res.q
        q0 = q.copy() if q0 is None else q0
        s = float(np.linalg.svd(body.tcp_jacobian(q), compute_uv=False)[-1])
        m = float(np.min(np.minimum(q - body.robot.lower, body.robot.upper - q)))
        sig, margin = min(sig, s), min(margin, m)
        if s < min_singular or m < min_margin:
            raise UnreachablePath(f"scenario start pose: at TCP point {k} {np.round(p, 3).tolist()} m the arm is "
                                  f"near a singularity (min singular value {s:.3f} < {min_singular}) or a joint "
                                  f"limit (margin {m:.3f} rad < {min_margin})", k)
    return StartPose(q0, sig, margin)
