"""The tool's approach axis and the TCP rotation the rectangle scenarios hold.

The approach axis is the TCP-frame axis (±x, ±y, ±z) the tool points along: chosen by the
user (``--tool-axis``), or derived from the arm (:func:`derived_axis`): the axis best aligned
with the offset from the last moving joint's origin to the TCP, or with that joint's axis
when the TCP sits on the joint (offset below :data:`ON_JOINT_M`). Both are fixed on the last
link, so the result does not depend on the configuration. The held rotation
(:func:`held_rotation`) points the approach axis straight down (world −z); for +z it is the
paper's R = diag(−1, 1, −1) exactly (the Indy7's ``tcp``, the UR5's ``tool0``, the Panda's
``panda_hand_tcp``). Robot model only.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from bcfe_tools.errors import RunError

#: the paper's held rotation for a tool along the TCP frame's +z: tool z down, tool x along −x
TOOL_DOWN = ((-1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, -1.0))
AXES = ("x", "y", "z", "-x", "-y", "-z")
AUTO = "auto"
ON_JOINT_M = 1e-3  # [m] a TCP this close to the last joint's origin points along the joint's axis


class ToolAxis(NamedTuple):
    """The approach axis (one of :data:`AXES`) and how it was chosen (one line)."""

    axis: str
    source: str


def axis_vector(axis: str) -> np.ndarray:
    """Unit vector (3,) of ``axis`` ('x', '-y', …) in the TCP frame."""
    v = np.zeros(3)
    v["xyz".index(axis[-1])] = -1.0 if axis.startswith("-") else 1.0
    return v


def check_axis(value: str) -> str:
    """``value`` normalised ('+x' → 'x'); RunError unless it is 'auto' or one of :data:`AXES`."""
    v = str(value).strip().lower().lstrip("+")
    if v != AUTO and v not in AXES:
        raise RunError(f"--tool-axis must be auto or one of {', '.join(AXES)} (the TCP-frame axis the tool "
                       f"points along), got '{value}'")
    return v


def _nearest_axis(v: np.ndarray) -> tuple[str, float]:
    """The axis of :data:`AXES` best aligned with ``v`` and the cosine of the angle to it."""
    u = v / np.linalg.norm(v)
    i = int(np.argmax(np.abs(u)))
    return ("-" if u[i] < 0 else "") + "xyz"[i], float(abs(u[i]))


def derived_axis(body) -> ToolAxis:
    """The approach axis of ``body``'s (a :class:`~bcfe_tools.dynamics.RigidBody`) TCP frame:
    the one best aligned with the offset from the TCP's parent joint to the TCP, or with that
    joint's rotation axis when the offset is below :data:`ON_JOINT_M` [m]."""
    import pinocchio as pin

    model = body.model
    frame = model.frames[body.tcp_id]
    j = frame.parentJoint
    R_jf, t = frame.placement.rotation, frame.placement.translation
    joint = model.names[j]
    if np.linalg.norm(t) >= ON_JOINT_M:
        axis, cos = _nearest_axis(R_jf.T @ t)
        return ToolAxis(axis, f"auto: along the {np.linalg.norm(t) * 1e3:.1f} mm offset from joint '{joint}' to "
                              f"the TCP (cos {cos:.2f})")
    data = model.createData()
    q = pin.neutral(model)
    pin.computeJointJacobians(model, data, q)
    J = pin.getJointJacobian(model, data, j, pin.ReferenceFrame.LOCAL)
    w = J[3:, model.joints[j].idx_v]
    axis, cos = _nearest_axis(R_jf.T @ w)
    return ToolAxis(axis, f"auto: the TCP is on joint '{joint}', along its axis (cos {cos:.2f})")


def tool_axis(body, choice: str = AUTO) -> ToolAxis:
    """The approach axis: ``choice`` (one of :data:`AXES`) or, for 'auto', :func:`derived_axis`."""
    choice = check_axis(choice)
    return derived_axis(body) if choice == AUTO else ToolAxis(choice, "--tool-axis")


def held_rotation(axis: str) -> np.ndarray:
    """The held TCP rotation (3, 3) that points ``axis`` of the TCP frame down (world −z):
    :data:`TOOL_DOWN` after the shortest rotation taking ``axis`` to +z (a quarter turn, or a
    half turn about x for −z). Exactly :data:`TOOL_DOWN` for 'z'."""
    a, ez = axis_vector(axis), np.array([0.0, 0.0, 1.0])
    if axis == "z":
        return np.array(TOOL_DOWN)
    if axis == "-z":
        Q = np.diag([1.0, -1.0, -1.0])
    else:  # Rodrigues at 90°: I + K + K², integer entries
        k = np.cross(a, ez)
        K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
        Q = np.eye(3) + K + K @ K
    return np.array(TOOL_DOWN) @ Q
