"""Rigid-body model of a robot through pinocchio: what identification and control may use.

Equation (1) of the paper without friction and external force:
    M(q) q̈ + C(q, q̇) q̇ + g(q) = τ.
Everything here is computed from measured q, q̇ (and a filtered q̈) only; it never touches
the simulated plant.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from bcfe_tools.robot import Robot
from bcfe_tools.robots.frames import frame_id  # noqa: F401 - re-exported: the look-up callers use


class RigidBody:
    """pinocchio model + data of a :class:`~bcfe_tools.robot.Robot` (armature included).

    Arrays are in model order, shape (n,) or (n, n); SI units.
    """

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.model = robot.pinocchio_model()
        self.data = self.model.createData()
        self.tcp_id = frame_id(self.model, robot.tcp_frame)
        self.n = self.model.nv

    def with_link_masses_scaled(self, factor: float) -> "RigidBody":
        """A copy whose link masses and rotational inertias are × ``factor`` [-] (the centres
        of mass and the motors' armature stay): a controller model with a mass error."""
        if not (np.isfinite(factor) and factor > 0):
            raise ValueError(f"mass factor must be a positive number, got {factor}")
        out = RigidBody(self.robot)
        for i in range(1, out.model.njoints):
            I = out.model.inertias[i]
            out.model.inertias[i] = pin.Inertia(I.mass * factor, I.lever.copy(), I.inertia * factor)
        out.data = out.model.createData()
        return out

    def inverse_dynamics(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """τ = M q̈ + C q̇ + g [N m] (RNEA)."""
        return pin.rnea(self.model, self.data, q, dq, ddq).copy()

    def inverse_dynamics_batch(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """RNEA over rows of (T, n) arrays → (T, n) [N m]."""
        out = np.empty_like(np.asarray(q, dtype=float))
        for k in range(out.shape[0]):
            out[k] = pin.rnea(self.model, self.data, q[k], dq[k], ddq[k])
        return out

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q) [kg m²], symmetric (pinocchio ≥ 3 fills both triangles)."""
        M = pin.crba(self.model, self.data, q)
        return np.triu(M) + np.triu(M, 1).T

    def bias(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """C(q, q̇) q̇ + g(q) [N m]."""
        return pin.nonLinearEffects(self.model, self.data, q, dq).copy()

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """g(q) [N m]."""
        return pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    def tcp_pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """TCP position [m] (3,) and rotation (3, 3) in the base frame."""
        pin.framesForwardKinematics(self.model, self.data, q)
        T = self.data.oMf[self.tcp_id]
        return T.translation.copy(), T.rotation.copy()

    def tcp_jacobian(self, q: np.ndarray) -> np.ndarray:
        """6×n TCP Jacobian [linear; angular], world-aligned axes at the TCP point."""
        return pin.computeFrameJacobian(self.model, self.data, q, self.tcp_id, pin.LOCAL_WORLD_ALIGNED).copy()
