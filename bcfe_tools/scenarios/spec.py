"""Exp1 and Exp2 of the paper (Section IV, Fig. 5), as data.

Exp1: the TCP traces a 0.24 m × 0.18 m rectangle in the vertical y–z plane in front of
the robot, tool pointing down, holding that orientation; mean edge speed 0.06 m/s (peak
0.11 m/s), which keeps the joint speeds at 0.08–0.31 rad/s peak (checked by IK).
Exp2: the same rectangle; a 10 mm acrylic-like plate under the first part of the lower
edge makes the desired path go ``plate_intrusion`` (20 mm) into it (−z); after the
rectangle, at the final pose, a human-like push (57 N sideways and down, 2 s) acts on the
TCP and is released.
See docs/scenarios.md.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, field, replace

import numpy as np

from bcfe_tools.dynamics import RigidBody
from bcfe_tools.errors import RunError
from bcfe_tools.robot import Robot
from bcfe_tools.scenarios.ik import StartPose, solve_ik, start_configuration
from bcfe_tools.scenarios.path import RectanglePath, rectangle

SCENARIOS = ("exp1", "exp2")

#: Rectangle's first (top) corner [m], the width direction, and the held TCP rotation
#: (tool z axis pointing down). The IK seed picks the elbow-up, wrist-down branch.
START_CORNER = (0.50, -0.12, 0.50)
WIDTH_AXIS = (0.0, 1.0, 0.0)
TCP_ROTATION = ((-1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, -1.0))
IK_SEED = (0.0, -0.3, -1.5, 0.0, -1.3, 0.0)


@dataclass(frozen=True)
class PlateSpec:
    """Axis-aligned box: centre [m] (3,), half sizes [m] (3,)."""

    center: tuple[float, float, float]
    half_size: tuple[float, float, float]

    @property
    def top(self) -> float:
        """Height [m] of the plate's upper face."""
        return self.center[2] + self.half_size[2]


@dataclass(frozen=True)
class PushSpec:
    """Force on the TCP, a trapezoid in time: onset t_start [s], total duration [s] including
    the rise and fall ramps of ``ramp`` [s] each, peak force (3,) [N] in the world frame
    (the plant's ``Push``)."""

    t_start: float
    duration: float
    force: tuple[float, float, float]
    ramp: float = 0.2

    @property
    def t_release(self) -> float:
        """Time [s] at which the force is back to zero."""
        return self.t_start + self.duration


@dataclass(frozen=True)
class Scenario:
    """One experiment: the reference path, held rotation, start configuration and scene."""

    name: str
    path: RectanglePath
    R: np.ndarray = field(repr=False)
    start: StartPose = field(repr=False)
    duration: float
    plate: PlateSpec | None = None
    push: PushSpec | None = None

    @property
    def q0(self) -> np.ndarray:
        """Start configuration [rad] (n,)."""
        return self.start.q0

    def interaction_windows(self, t: np.ndarray, plate_force: np.ndarray | None = None,
                            threshold: float = 1.0, merge_gap: float = 0.05) -> list[tuple[float, float, str]]:
        """(t0, t1, kind) windows of plate contact (force above ``threshold`` [N], gaps shorter
        than ``merge_gap`` [s] bridged) and of the push."""
        from bcfe_tools.scenarios.metrics import intervals

        out = []
        if plate_force is not None:
            out += [(a, b, "plate") for a, b in intervals(np.asarray(plate_force) > threshold, t, merge_gap)]
        if self.push is not None:
            out.append((self.push.t_start, self.push.t_release, "push"))
        return out


def tool_lowest_point(robot: Robot, q: np.ndarray) -> float:
    """Lowest height [m] of the geoms (spheres, capsules) on the body carrying the TCP at q.

    This is what touches a plate under the tool (on the bundled Indy7 the link6 capsule's
    end, radius 0.045 m, reaches lower than the ``tool`` sphere). Robot model only.
    """
    import mujoco

    m = robot.mujoco_model()
    d = mujoco.MjData(m)
    d.qpos[:] = q
    mujoco.mj_kinematics(m, d)
    sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, robot.tcp_frame)
    body = int(m.site_bodyid[sid]) if sid >= 0 else m.nbody - 1
    low = np.inf
    for g in np.flatnonzero(m.geom_bodyid == body):
        c, r = d.geom_xpos[g], m.geom_size[g]
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE:
            low = min(low, c[2] - r[0])
        elif m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE:
            half = abs(d.geom_xmat[g].reshape(3, 3)[2, 2]) * r[1]
            low = min(low, c[2] - half - r[0])
    if sid >= 0:
        low = min(low, float(d.site_xpos[sid][2]))
    return float(low)


@functools.lru_cache(maxsize=4)
def _start_pose(robot_path: str, speed: float) -> tuple[RectanglePath, StartPose]:
    from bcfe_tools.robot import load_robot

    body = RigidBody(load_robot(robot_path))
    path = rectangle(np.array(START_CORNER), width_axis=np.array(WIDTH_AXIS), speed=speed)
    pts = path.sample_many(np.linspace(0.0, path.t_end, 400))
    return path, start_configuration(body, pts, np.array(TCP_ROTATION), np.array(IK_SEED))


def build_scenario(name: str, robot: Robot, duration: float | None = None, speed: float = 0.06,
                   plate_intrusion: float = 0.020, push_force=(0.0, 40.0, -40.0),
                   push_duration: float = 2.0) -> Scenario:
    """Exp1 or Exp2 for ``robot``; ``duration`` [s] overrides the default length.

    Exp1 lasts until 1.5 s after the rectangle closes. Exp2's plate spans y ∈ [−0.20, −0.02]
    m under the lower edge (corner included) with its top ``plate_intrusion`` [m] above the
    lowest point of the tool (:func:`tool_lowest_point`) at the lower corner, and the push starts 1 s after the rectangle
    closes and is followed by 3 s of recovery.
    """
    if name not in SCENARIOS:
        raise RunError(f"unknown scenario '{name}' (expected one of: {', '.join(SCENARIOS)})")
    if not (0.0 < speed <= 0.5):
        raise RunError(f"--speed must be in (0, 0.5] m/s, got {speed}")
    if not (0.0 <= plate_intrusion <= 0.1):
        raise RunError(f"--plate-intrusion must be in [0, 0.1] m, got {plate_intrusion}")
    if not (push_duration > 0.4):
        raise RunError(f"--push-duration must be > 0.4 s (two 0.2 s ramps), got {push_duration}")
    if len(tuple(push_force)) != 3 or not np.all(np.isfinite(np.asarray(push_force, dtype=float))):
        raise RunError(f"--push-force must be three finite numbers (N, world x y z), got {push_force}")
    if robot.n != 6:
        raise RunError(f"{robot.path}: the bundled scenarios are defined for a 6-joint arm, got {robot.n} joints")
    path, start = _start_pose(str(robot.path), float(speed))
    R = np.array(TCP_ROTATION)
    if name == "exp1":
        sc = Scenario("exp1", path, R, start, duration=path.t_end + 1.5)
    else:
        corner = path.corners[int(np.argmin(path.corners[:, 2]))]
        q_low = solve_ik(RigidBody(robot), corner, R, start.q0).q
        top = tool_lowest_point(robot, q_low) + plate_intrusion
        plate = PlateSpec(center=(START_CORNER[0], -0.11, top - 0.005), half_size=(0.10, 0.09, 0.005))
        push = PushSpec(t_start=path.t_end + 1.0, duration=push_duration, force=tuple(map(float, push_force)))
        sc = Scenario("exp2", path, R, start, duration=push.t_release + 3.0, plate=plate, push=push)
    if duration is not None:
        if not duration >= 0.01:
            raise RunError(f"--duration must be at least 0.01 s (ten control ticks), got {duration}")
        sc = replace(sc, duration=float(duration))
    return sc
