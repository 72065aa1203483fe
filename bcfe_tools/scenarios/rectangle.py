"""The paper's rectangle setting (Section IV, Fig. 5), shared by Exp1 and Exp2.

The TCP traces a 0.24 m × 0.18 m rectangle in the vertical y–z plane in front of the
robot, tool pointing down (its approach axis from the arm or ``tool_axis``,
:mod:`bcfe_tools.scenarios.tool_axis`), holding that orientation; mean edge speed 0.03 m/s by default
(peak 0.056 m/s TCP, peak joint speed 0.153 rad/s: the paper's "about 0.15 rad/s", checked
by IK); ``speed=0.06`` is the earlier, twice as fast setting (peak joint speed 0.31 rad/s).
See docs/scenarios.md.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from bcfe_tools.dynamics import RigidBody
from bcfe_tools.errors import RunError
from bcfe_tools.robot import Robot
from bcfe_tools.scenarios.base import option
from bcfe_tools.scenarios.ik import StartPose, UnreachablePath, start_configuration
from bcfe_tools.scenarios.path import RectanglePath, rectangle
from bcfe_tools.scenarios.tool_axis import AUTO, TOOL_DOWN, ToolAxis, check_axis, held_rotation, tool_axis

#: Rectangle's first (top) corner [m], the width direction, and the held TCP rotation of a
#: tool along the TCP frame's z (:func:`~bcfe_tools.scenarios.tool_axis.held_rotation` for the
#: others). The IK seed picks the elbow-up, wrist-down branch.
START_CORNER = (0.50, -0.12, 0.50)
WIDTH_AXIS = (0.0, 1.0, 0.0)
TCP_ROTATION = TOOL_DOWN
IK_SEED = (0.0, -0.3, -1.5, 0.0, -1.3, 0.0)


@dataclass(frozen=True)
class RectangleOptions:
    """The options of every rectangle scenario: the mean TCP speed along each edge [m/s] and
    the TCP-frame axis the tool points along (held pointing down)."""

    speed: float = option(0.03, "Mean TCP speed along each edge in m/s (default 0.03: the paper's regime, peak "
                                "joint speed ~0.15 rad/s; 0.06: twice that).")
    tool_axis: str = option(AUTO, "The TCP-frame axis the tool points along, held pointing down: x, y, z, -x, -y, "
                                  "-z, or auto (default: the axis along the last joint-to-TCP offset, else the "
                                  "last joint's axis).")


def check_speed(o: RectangleOptions) -> RectangleOptions:
    """``o`` with its tool axis normalised; RunError unless 0 < ``o.speed`` <= 0.5 m/s and
    the tool axis is one of auto, x, y, z, -x, -y, -z."""
    if not (0.0 < o.speed <= 0.5):
        raise RunError(f"--speed must be in (0, 0.5] m/s, got {o.speed}")
    return replace(o, tool_axis=check_axis(o.tool_axis))


def check_arm(robot: Robot) -> None:
    """RunError unless ``robot`` has the 6 joints the rectangle's task-space control needs."""
    if robot.n < 6:
        raise RunError(f"{robot.path}: the rectangle scenarios need an arm with at least 6 joints "
                       f"(task-space control of position and orientation), got {robot.n}")


def tool_lowest_point(robot: Robot, q: np.ndarray) -> float:
    """Lowest height [m] of the geoms (spheres, capsules, cylinders, boxes, meshes by their bounding box) on the
    body carrying the TCP, and the bodies welded to it, at q.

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
    # every geom rigidly attached to the TCP's body (a URDF's links welded to the last link)
    welded = np.flatnonzero(m.body_weldid == m.body_weldid[body])
    for g in np.flatnonzero(np.isin(m.geom_bodyid, welded)):
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:  # its bounding box in the geom frame
            R = d.geom_xmat[g].reshape(3, 3)
            c, h = m.geom_aabb[g, :3], m.geom_aabb[g, 3:]
            low = min(low, float((d.geom_xpos[g] + R @ c)[2] - np.abs(R[2]) @ h))
            continue
        c, r = d.geom_xpos[g], m.geom_size[g]
        R = d.geom_xmat[g].reshape(3, 3)
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE:
            low = min(low, c[2] - r[0])
        elif m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE:
            half = abs(R[2, 2]) * r[1]
            low = min(low, c[2] - half - r[0])
        elif m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CYLINDER:  # rim: axis part + radius across it
            low = min(low, c[2] - abs(R[2, 2]) * r[1] - r[0] * np.sqrt(max(1.0 - R[2, 2] ** 2, 0.0)))
        elif m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:  # the lowest corner
            low = min(low, c[2] - np.abs(R[2]) @ r)
    if sid >= 0:
        low = min(low, float(d.site_xpos[sid][2]))
    return float(low)


#: reach [m] of the Indy7 (largest TCP distance from the first joint's anchor): the rectangle
#: and the default forces are the paper's at this size and scale with the arm
REFERENCE_REACH = 1.204
REFERENCE_EFFORT = 431.97  # [N m] the Indy7's largest effort limit (payload class 7 kg)


class Placement(NamedTuple):
    """The rectangle placed for one arm: path, checked start pose, size scale [-] (1 on the
    Indy7), the try that succeeded (0: the paper's corner and IK seed), the held TCP
    rotation (3, 3) and the tool axis it points down."""

    path: RectanglePath
    start: StartPose
    scale: float
    attempt: int
    rotation: np.ndarray
    tool: ToolAxis


def reach(body: RigidBody, samples: int = 200, seed: int = 0) -> float:
    """Largest distance [m] from the first joint's anchor to the TCP over seeded poses."""
    import pinocchio as pin

    r = body.robot
    lo, hi = np.maximum(np.where(np.isfinite(r.lower), r.lower, -np.pi), -np.pi), \
        np.minimum(np.where(np.isfinite(r.upper), r.upper, np.pi), np.pi)
    rng = np.random.default_rng(seed)
    best = 0.0
    for _ in range(samples):
        q = rng.uniform(lo, hi)
        p, _ = body.tcp_pose(q)
        pin.forwardKinematics(body.model, body.data, q)
        best = max(best, float(np.linalg.norm(p - body.data.oMi[1].translation)))
    return best


def _candidates(body: RigidBody, speed: float):
    """(path, IK seed, scale) tries in a fixed order, the rectangle scaled by reach / the
    Indy7's reach (rounded to 0.01): the paper's corner and seed (6-joint arms),
    then corners in front of the arm's first joint at 35–65 % of its reach, heights from
    the shoulder's −20 % to +20 % of the reach, each from q = 0 and four seeded poses, then
    the same corners from MORE_SEEDS further seeded poses."""
    r = body.robot
    scale = float(np.clip(round(reach(body) / REFERENCE_REACH, 2), 0.5, 1.5))  # 1.0 on the Indy7
    w, h = 0.24 * scale, 0.18 * scale
    if r.n == 6:
        yield rectangle(np.array(START_CORNER), width=w, height=h, width_axis=np.array(WIDTH_AXIS), speed=speed), \
            np.array(IK_SEED), scale
    import pinocchio as pin

    q0 = np.clip(np.zeros(r.n), r.lower, r.upper)
    pin.forwardKinematics(body.model, body.data, q0)
    shoulder = body.data.oMi[min(2, r.n)].translation
    anchor = body.data.oMi[1].translation.copy()  # the first joint's: an arm mounted off the origin (Baxter's)
    R = reach(body)
    rng = np.random.default_rng(7)
    lo, hi = np.maximum(np.where(np.isfinite(r.lower), r.lower, -np.pi), -np.pi), \
        np.minimum(np.where(np.isfinite(r.upper), r.upper, np.pi), np.pi)
    seeds = [q0] + [rng.uniform(lo, hi) for _ in range(4)]
    more = [rng.uniform(lo, hi) for _ in range(MORE_SEEDS)]
    for tries in (seeds, more):  # the second pass only where the first finds nothing (Baxter's arm)
        for fx in (0.5, 0.4, 0.6, 0.35, 0.65):
            for dz in (0.0, 0.1, -0.1, 0.2, -0.2):
                for sx in (1.0, -1.0):
                    corner = np.array([anchor[0] + sx * fx * R, anchor[1] - w / 2, shoulder[2] + dz * R + h / 2])
                    path = rectangle(corner, width=w, height=h, width_axis=np.array(WIDTH_AXIS), speed=speed)
                    for q in tries:
                        yield path, q, scale


#: seeded poses of the second pass of :func:`_candidates` (IK from them, after the first
#: pass's q = 0 and four seeds found no placement)
MORE_SEEDS = 12
PLATE_INTRUSION = 0.020  # [m] the default of Exp2's plate_intrusion option


def plate_for(robot: Robot, body: RigidBody, path: RectanglePath, q0: np.ndarray, scale: float,
              intrusion: float = PLATE_INTRUSION, rotation=TCP_ROTATION):
    """Exp2's plate for this placement: the paper's 0.20 × 0.18 × 0.01 m box (× ``scale`` in
    x, y) under the first part of the lower edge, its top ``intrusion`` [m] above the lowest
    point of the tool (held at ``rotation``) at the lower corner (:func:`tool_lowest_point`)."""
    from bcfe_tools.plant.scene import Plate
    from bcfe_tools.scenarios.ik import solve_ik

    R = np.asarray(rotation, dtype=float)
    corner = path.corners[int(np.argmin(path.corners[:, 2]))]
    q_low = solve_ik(body, corner, R, q0).q
    top = tool_lowest_point(robot, q_low) + intrusion
    c = path.corners[0]
    return Plate(pos=np.array([c[0], c[1] + 0.01 * scale, top - 0.005]),
                 half_size=np.array([0.10 * scale, 0.09 * scale, 0.005]))


def clear_of_plate(robot: Robot, body: RigidBody, path: RectanglePath, q0: np.ndarray, scale: float,
                   points: int = 60, rotation=TCP_ROTATION) -> bool:
    """True when, along the rectangle (IK walked from ``q0`` through ``points`` points), only
    the tool (the TCP's body and the bodies welded to it) touches Exp2's plate. On the UR5 the
    paper's corner puts the forearm through the plate (4.7 kN at t = 0) without this check."""
    import mujoco

    from bcfe_tools.config.profile import PlateMaterial
    from bcfe_tools.plant.scene import Scene, build_model
    from bcfe_tools.scenarios.ik import solve_ik

    plate = plate_for(robot, body, path, q0, scale, rotation=rotation)
    m = build_model(robot, Scene(plate=plate), PlateMaterial(), 0.001)
    d = mujoco.MjData(m)
    pid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "bcfe_plate")
    sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, robot.tcp_frame)
    tool = m.body_weldid[m.site_bodyid[sid]]
    R = np.asarray(rotation, dtype=float)
    q = np.asarray(q0, float)
    for p in path.sample_many(np.linspace(0.0, path.t_end, points)):
        q = solve_ik(body, p, R, q).q
        d.qpos[:] = q
        mujoco.mj_forward(m, d)
        for c in d.contact[:d.ncon]:
            other = c.geom2 if c.geom1 == pid else (c.geom1 if c.geom2 == pid else -1)
            if other >= 0 and m.body_weldid[m.geom_bodyid[other]] != tool and c.dist < 0.005:
                return False
    return True


@functools.lru_cache(maxsize=4)
def _start_pose(robot_path: str, tcp: str, speed: float, axis_choice: str) -> Placement:
    from bcfe_tools.robot import load_robot

    body = RigidBody(load_robot(robot_path, tcp=tcp))
    tool = tool_axis(body, axis_choice)
    R = held_rotation(tool.axis)
    nearest: tuple[tuple[int, float], int, RunError] | None = None  # (points passed, -residual), try, why
    tries = 0
    for k, (path, seed, scale) in enumerate(_candidates(body, speed)):
        tries += 1
        pts = path.sample_many(np.linspace(0.0, path.t_end, 400))
        try:
            start = start_configuration(body, pts, R, seed)
        except UnreachablePath as exc:
            rank = (exc.point, -exc.residual)
            if nearest is None or rank > nearest[0]:
                nearest = (rank, k, exc)
            continue
        if clear_of_plate(body.robot, body, path, start.q0, scale, rotation=R):
            return Placement(path, start, scale, k, R, tool)
        rank = (len(pts), 0.0)
        if nearest is None or rank > nearest[0]:
            nearest = (rank, k, RunError("the whole path passes the IK checks but a link other than the tool "
                                         "touches Exp2's plate"))
    others = ", ".join(a for a in ("x", "y", "z", "-x", "-y", "-z") if a != tool.axis)
    miss = f"placement {nearest[1]}: {nearest[2]}" if nearest is not None else "none"
    raise RunError(f"{robot_path}: the rectangle cannot be placed with the tool's {tool.axis} axis (TCP "
                   f"'{tcp}', {tool.source}) pointing down: none of {tries} placements passes the IK checks "
                   f"(Jacobian conditioning, joint-limit margins, only the tool on Exp2's plate); nearest miss: "
                   f"{miss}; if the tool points along another axis of the TCP frame, pass --tool-axis "
                   f"({others}), or name another TCP frame with --tcp")


def start_pose(robot: Robot, speed: float, axis_choice: str = AUTO) -> tuple[RectanglePath, StartPose]:
    """The rectangle at mean edge ``speed`` [m/s] and the IK start configuration (cached):
    the paper's placement when the arm passes its checks there, else the first placement of
    :func:`_candidates` that does; ``axis_choice``: the ``tool_axis`` option."""
    pl = placement(robot, speed, axis_choice)
    return pl.path, pl.start


def placement(robot: Robot, speed: float, axis_choice: str = AUTO) -> Placement:
    """:class:`Placement` of the rectangle for ``robot`` with the tool along ``axis_choice``
    ('auto' or one of x, y, z, -x, -y, -z) pointing down (cached per model, TCP, speed and
    axis); RunError saying the axis, the tries and the nearest miss when none passes."""
    return _start_pose(str(robot.path), robot.tcp_frame, float(speed), check_axis(axis_choice))


def force_scale(robot: Robot) -> float:
    """Default push force scale [-]: the arm's largest effort limit over the Indy7's (its
    payload class), at most 1."""
    eff = robot.effort_limit[np.isfinite(robot.effort_limit)]
    return float(min(eff.max() / REFERENCE_EFFORT, 1.0)) if eff.size else 1.0
