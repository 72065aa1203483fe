"""What the controller is asked to do (targets) and what it reports (diagnostics)."""
from __future__ import annotations

from typing import NamedTuple

import numpy as np


class TaskTarget(NamedTuple):
    """Desired TCP motion for the task-space controller, eq. (8); world frame.

    Attributes:
        p: position [m], shape (3,).
        R: orientation, rotation matrix (3, 3).
        v: velocity (linear [m/s], angular [rad/s]), shape (6,); None = 0.
        a: acceleration (linear [m/s²], angular [rad/s²]), shape (6,); None = 0.

    With v = a = None the controller is eq. (8) as printed (pose regulation); giving them
    adds velocity and acceleration feed-forward for tracking.
    """

    p: np.ndarray
    R: np.ndarray
    v: np.ndarray | None = None
    a: np.ndarray | None = None


class JointTarget(NamedTuple):
    """Desired joint motion for the joint-space controller, eq. (7).

    Attributes:
        q: [rad], shape (n,); dq: [rad/s] (None = 0); ddq: [rad/s²] (None = 0).
    """

    q: np.ndarray
    dq: np.ndarray | None = None
    ddq: np.ndarray | None = None


class Diagnostics(NamedTuple):
    """One tick of :class:`~bcfe_tools.control.BoundedNric`, all arrays (n,), copies.

    Attributes:
        t: measurement time [s].
        tau: command sent to the real plant, after saturation [N m].
        tau_c: nominal controller output, eq. (7)/(8) [N m].
        tau_a: auxiliary input, eq. (3) [N m] (sign: added to the real plant; see docs/control.md).
        to_real: (I − Λ) τ_a, the share added to the real plant [N m].
        to_nominal: Λ τ_a, the share subtracted from the nominal plant's input [N m].
        bound: f_i(|q̇_i|) used this tick [N m] (0 in ff, ∞ in nric, 0 in none).
        tau_ff: friction feed-forward τ̂_f [N m].
        q_n, dq_n: nominal state after the step [rad], [rad/s] (the measured state in none).
        saturated: True where |tau| reached the torque limit (bool (n,)).
        fault: True if a measurement or result was not finite; tau is then the hold command.
    """

    t: float
    tau: np.ndarray
    tau_c: np.ndarray
    tau_a: np.ndarray
    to_real: np.ndarray
    to_nominal: np.ndarray
    bound: np.ndarray
    tau_ff: np.ndarray
    q_n: np.ndarray
    dq_n: np.ndarray
    saturated: np.ndarray
    fault: bool
