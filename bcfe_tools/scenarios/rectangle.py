"""The paper's rectangle setting (Section IV, Fig. 5), shared by Exp1 and Exp2.

The TCP traces a 0.24 m × 0.18 m rectangle in the vertical y–z plane in front of the
robot, tool pointing down, holding that orientation; mean edge speed 0.06 m/s (peak
0.11 m/s), which keeps the joint speeds at 0.08–0.31 rad/s peak (checked by IK).
See docs/scenarios.md.
"""
from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np

from bcfe_tools.dynamics import RigidBody
from bcfe_tools.errors import RunError
from bcfe_tools.robot import Robot
from bcfe_tools.scenarios.ik import StartPose, start_configuration
from bcfe_tools.scenarios.path import RectanglePath, rectangle

#: Rectangle's first (top) corner [m], the width direction, and the held TCP rotation
#: (tool z axis pointing down). The IK seed picks the elbow-up, wrist-down branch.
START_CORNER = (0.50, -0.12, 0.50)
WIDTH_AXIS = (0.0, 1.0, 0.0)
TCP_ROTATION = ((-1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, -1.0))
IK_SEED = (0.0, -0.3, -1.5, 0.0, -1.3, 0.0)
MAX_PUSH_N = 1000.0  # [N] per world axis
MAX_PUSH_S = 60.0  # [s]


class Options(NamedTuple):
    """The rectangle scenarios' parameters (``bcfe run`` options): mean edge speed [m/s],
    how far Exp2's path runs into the plate [m], peak push force (3,) [N] (world x y z) and
    push length including its two 0.2 s ramps [s]."""

    speed: float = 0.06
    plate_intrusion: float = 0.020
    push_force: tuple[float, float, float] = (0.0, 40.0, -40.0)
    push_duration: float = 2.0


def options(robot: Robot, **given) -> Options:
    """Checked :class:`Options` (defaults for the ones not given); RunError names the option.

    Every option is checked for either scenario, so a bad value is refused whichever runs.
    """
    unknown = set(given) - set(Options._fields)
    if unknown:
        raise RunError(f"unknown scenario option(s) {', '.join(sorted(unknown))} "
                       f"(expected: {', '.join(Options._fields)})")
    o = Options(**given)
    if not (0.0 < o.speed <= 0.5):
        raise RunError(f"--speed must be in (0, 0.5] m/s, got {o.speed}")
    if not (0.0 <= o.plate_intrusion <= 0.1):
        raise RunError(f"--plate-intrusion must be in [0, 0.1] m, got {o.plate_intrusion}")
    if not (0.4 < o.push_duration <= MAX_PUSH_S):
        raise RunError(f"--push-duration must be in (0.4, {MAX_PUSH_S:g}] s (two 0.2 s ramps), got {o.push_duration}")
    if len(tuple(o.push_force)) != 3 or not np.all(np.abs(np.asarray(o.push_force, dtype=float)) <= MAX_PUSH_N):
        raise RunError(f"--push-force must be three finite numbers within ±{MAX_PUSH_N:g} N (world x y z), "
                       f"got {o.push_force}")
    if robot.n != 6:
        raise RunError(f"{robot.path}: the bundled scenarios are defined for a 6-joint arm, got {robot.n} joints")
    return o._replace(push_force=tuple(map(float, o.push_force)))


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


def start_pose(robot: Robot, speed: float) -> tuple[RectanglePath, StartPose]:
    """The rectangle at mean edge ``speed`` [m/s] and the IK start configuration (cached)."""
    return _start_pose(str(robot.path), float(speed))
