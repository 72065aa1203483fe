"""URDF ``<origin>`` arithmetic: rotation matrices from and to roll-pitch-yaw, axis rotations."""
from __future__ import annotations

import numpy as np


def vec(text: str | None, default=(0.0, 0.0, 0.0)) -> np.ndarray:
    """A URDF attribute of space-separated numbers (``xyz``, ``rpy``, ``scale``), or ``default``."""
    return np.array([float(x) for x in text.split()]) if text else np.array(default, dtype=float)


def rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    """Rotation matrix of roll, pitch, yaw [rad]: R = Rz(y) Ry(p) Rx(r) (URDF's convention)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def rpy_of(R: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw [rad] of a rotation matrix (the inverse of :func:`rpy_matrix`)."""
    p = float(np.arcsin(np.clip(-R[2, 0], -1.0, 1.0)))
    if abs(R[2, 0]) < 1.0 - 1e-12:
        return np.array([np.arctan2(R[2, 1], R[2, 2]), p, np.arctan2(R[1, 0], R[0, 0])])
    return np.array([np.arctan2(-R[1, 2], R[1, 1]), p, 0.0])  # gimbal lock: yaw folded into roll


def axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix of ``angle`` [rad] about ``axis`` (any length > 0; Rodrigues)."""
    k = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K
