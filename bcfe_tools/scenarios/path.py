"""The Exp1/Exp2 reference: a rectangle in a vertical plane, traced by the TCP at constant
orientation (the paper's Section IV-A, Fig. 5–6).

Each edge is a minimum-jerk (quintic) segment, s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, so position,
velocity and acceleration are continuous and the TCP stops at every corner. The desired
orientation is the initial one throughout (zero angular velocity).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np


class PathSample(NamedTuple):
    """Desired TCP motion at one instant, world frame.

    p [m] (3,), v [m/s] (3,), a [m/s²] (3,).
    """

    p: np.ndarray
    v: np.ndarray
    a: np.ndarray


def _min_jerk(tau: float) -> tuple[float, float, float]:
    """s, ds/dτ, d²s/dτ² of the quintic minimum-jerk blend on τ ∈ [0, 1]."""
    t2 = tau * tau
    s = t2 * tau * (10.0 - 15.0 * tau + 6.0 * t2)
    ds = 30.0 * t2 * (1.0 - 2.0 * tau + t2)
    dds = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2)
    return s, ds, dds


@dataclass(frozen=True)
class RectanglePath:
    """Closed polygon of corners traced edge by edge with minimum-jerk timing.

    Attributes:
        corners: (k + 1, 3) [m], first corner = last corner = the start pose.
        edge_durations: (k,) [s], one per edge.
        t_start: [s] hold at the first corner before moving.
    """

    corners: np.ndarray
    edge_durations: np.ndarray
    t_start: float = 0.5

    @property
    def t_end(self) -> float:
        """Time [s] the TCP reaches the last corner."""
        return self.t_start + float(np.sum(self.edge_durations))

    def describe(self) -> dict:
        """The corners [m] as JSON-ready data (the :class:`~.base.ReferencePath` protocol)."""
        return {"corners_m": self.corners.tolist()}

    def edge_times(self) -> np.ndarray:
        """Start time [s] of every edge and the end time, shape (k + 1,)."""
        return self.t_start + np.concatenate([[0.0], np.cumsum(self.edge_durations)])

    def sample(self, t: float) -> PathSample:
        """Desired position, velocity and acceleration at time t [s] (held outside the motion)."""
        times = self.edge_times()
        if t <= times[0]:
            return PathSample(self.corners[0].copy(), np.zeros(3), np.zeros(3))
        if t >= times[-1]:
            return PathSample(self.corners[-1].copy(), np.zeros(3), np.zeros(3))
        i = int(np.searchsorted(times, t, side="right")) - 1
        T = float(self.edge_durations[i])
        s, ds, dds = _min_jerk((t - times[i]) / T)
        d = self.corners[i + 1] - self.corners[i]
        return PathSample(self.corners[i] + s * d, (ds / T) * d, (dds / (T * T)) * d)

    def sample_many(self, t: np.ndarray) -> np.ndarray:
        """Desired positions [m] at times t [s], shape (len(t), 3)."""
        return self.sample_grid(t).p

    def sample_grid(self, t: np.ndarray) -> PathSample:
        """:meth:`sample` at every time of t [s] at once: p, v, a each (len(t), 3)."""
        t = np.asarray(t, dtype=float)
        times = self.edge_times()
        i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(self.edge_durations) - 1)
        T = self.edge_durations[i]
        tau = np.clip((t - times[i]) / T, 0.0, 1.0)
        moving = (t > times[0]) & (t < times[-1])
        t2 = tau * tau
        s = t2 * tau * (10.0 - 15.0 * tau + 6.0 * t2)
        ds = np.where(moving, 30.0 * t2 * (1.0 - 2.0 * tau + t2) / T, 0.0)
        dds = np.where(moving, 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2) / (T * T), 0.0)
        d = np.diff(self.corners, axis=0)[i]
        p = np.where(t[:, None] <= times[0], self.corners[0], self.corners[i] + s[:, None] * d)
        p = np.where(t[:, None] >= times[-1], self.corners[-1], p)
        return PathSample(p, ds[:, None] * d, dds[:, None] * d)


def rectangle(start: np.ndarray, width: float = 0.24, height: float = 0.18,
              width_axis: np.ndarray = (0.0, 1.0, 0.0), speed: float = 0.06,
              t_start: float = 0.5) -> RectanglePath:
    """The paper's rectangle in the vertical plane spanned by ``width_axis`` (horizontal) and z.

    From ``start`` (the top corner) the TCP goes down by ``height``, along ``width_axis`` by
    ``width``, up by ``height`` and back, each edge at the mean speed ``speed`` [m/s]
    (minimum-jerk peak speed = 1.875 × mean).
    """
    u = np.asarray(width_axis, dtype=float)
    u = u / np.linalg.norm(u)
    z = np.array([0.0, 0.0, 1.0])
    s = np.asarray(start, dtype=float)
    corners = np.array([s, s - height * z, s - height * z + width * u, s + width * u, s])
    lengths = np.linalg.norm(np.diff(corners, axis=0), axis=1)
    return RectanglePath(corners=corners, edge_durations=lengths / speed, t_start=t_start)
