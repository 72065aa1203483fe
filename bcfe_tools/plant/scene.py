"""The plant's scene: a rigid plate the tool can touch, and a push at the TCP.

The plate is added to the robot's MJCF with ``mujoco.MjSpec`` as a world-fixed box. Robot
geoms have contype 1 / conaffinity 0 (they never collide with each other); the plate has
contype 0 / conaffinity 1, so it collides with every robot geom and nothing else.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from bcfe_tools.errors import ModelError

PLATE_NAME = "bcfe_plate"


def _vec(name: str, value, size: int) -> np.ndarray:
    a = np.asarray(value, dtype=float).reshape(-1)
    if a.shape != (size,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be {size} finite numbers, got {value!r}")
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class Plate:
    """A rigid box fixed in the world.

    Attributes:
        pos: centre [m], shape (3,), world frame.
        quat: orientation w-x-y-z, shape (4,) (normalised here).
        half_size: half extents [m], shape (3,), all > 0.
    """

    pos: np.ndarray
    quat: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))
    half_size: np.ndarray = field(default_factory=lambda: np.array([0.3, 0.3, 0.005]))

    def __post_init__(self) -> None:
        object.__setattr__(self, "pos", _vec("Plate.pos", self.pos, 3))
        q = np.asarray(self.quat, dtype=float).reshape(-1)
        if q.shape != (4,) or not np.all(np.isfinite(q)) or np.linalg.norm(q) == 0:
            raise ValueError(f"Plate.quat must be 4 finite numbers (w, x, y, z), not all zero; got {self.quat!r}")
        object.__setattr__(self, "quat", _vec("Plate.quat", q / np.linalg.norm(q), 4))
        hs = _vec("Plate.half_size", self.half_size, 3)
        if np.any(hs <= 0):
            raise ValueError(f"Plate.half_size must be > 0, got {self.half_size!r}")
        object.__setattr__(self, "half_size", hs)

    @property
    def normal(self) -> np.ndarray:
        """The plate's +z face normal in the world frame, shape (3,)."""
        w, x, y, z = self.quat
        return np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])

    def top(self) -> np.ndarray:
        """Centre of the +z face [m], shape (3,)."""
        return self.pos + self.half_size[2] * self.normal


@dataclass(frozen=True)
class Push:
    """An external force at the TCP, as a human push: a trapezoid in time.

    Attributes:
        t_start: start [s]; duration: total length [s] including both ramps;
        force: peak force [N], world frame, shape (3,); ramp: rise and fall time [s].
    """

    t_start: float
    duration: float
    force: np.ndarray
    ramp: float = 0.1

    def __post_init__(self) -> None:
        object.__setattr__(self, "force", _vec("Push.force", self.force, 3))
        if not (np.isfinite(self.t_start) and self.t_start >= 0):
            raise ValueError(f"Push.t_start must be ≥ 0 [s], got {self.t_start!r}")
        if not (np.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"Push.duration must be > 0 [s], got {self.duration!r}")
        if not (np.isfinite(self.ramp) and 0 <= 2 * self.ramp <= self.duration):
            raise ValueError(f"Push.ramp must be in [0, duration/2] [s], got {self.ramp!r}")

    def scale(self, t: float) -> float:
        """Fraction of the peak force at time ``t`` [s], in [0, 1]."""
        s = t - self.t_start
        if s <= 0 or s >= self.duration:
            return 0.0
        if self.ramp == 0:
            return 1.0
        return min(1.0, s / self.ramp, (self.duration - s) / self.ramp)

    def force_at(self, t: float) -> np.ndarray:
        """Force [N] at time ``t`` [s], shape (3,)."""
        return self.scale(t) * self.force

    @property
    def t_release(self) -> float:
        """Time [s] at which the force is back to zero."""
        return self.t_start + self.duration


@dataclass(frozen=True)
class Scene:
    """What surrounds the robot: an optional plate, an optional push, and an optional
    payload at the TCP: payload_kg [kg], a solid 3 cm sphere centred on the TCP site, welded
    to its body and touching nothing (the controller's model does not know it)."""

    plate: Plate | None = None
    push: Push | None = None
    payload_kg: float = 0.0


#: Radius of the payload sphere [m] (its inertia 2/5 m r² about the TCP).
PAYLOAD_RADIUS = 0.03


def build_model(robot, scene: Scene, material, timestep: float):
    """The robot's MuJoCo model with the scene's plate added; timestep [s].

    ``material`` is the profile's :class:`~bcfe_tools.config.profile.PlateMaterial`.
    """
    import mujoco

    if scene.plate is None and scene.payload_kg <= 0.0:
        model = robot.mujoco_model()
    else:
        spec = robot.mujoco_spec()  # ModelError naming the file
        if scene.payload_kg > 0.0:
            site = spec.site(robot.tcp_frame)
            if site is None:
                raise ModelError(f"{robot.path}: a payload needs a TCP site named '{robot.tcp_frame}'")
            m, r = float(scene.payload_kg), PAYLOAD_RADIUS
            site.parent.add_body(name="payload", pos=list(site.pos), mass=m, ipos=[0.0, 0.0, 0.0],
                                 inertia=[0.4 * m * r * r] * 3, explicitinertial=True)
    if scene.plate is not None:
        p = scene.plate
        spec.worldbody.add_geom(
            name=PLATE_NAME, type=mujoco.mjtGeom.mjGEOM_BOX, size=p.half_size.tolist(),
            pos=p.pos.tolist(), quat=p.quat.tolist(), contype=0, conaffinity=1, condim=3, priority=1,
            solref=[material.timeconst, material.dampratio], solimp=[*material.solimp, 0.5, 2.0],
            friction=[material.friction, 0.005, 0.0001], rgba=[0.6, 0.8, 1.0, 0.4],
        )
    if scene.plate is not None or scene.payload_kg > 0.0:
        try:
            model = spec.compile()
        except Exception as exc:  # noqa: BLE001 - MuJoCo raises ValueError with its message
            raise ModelError(f"{robot.path}: MuJoCo cannot compile the model with the plate or payload: {exc}") from None
    model.opt.timestep = timestep
    # bcfe drives the joints itself (qfrc_applied): a model's own actuators (a position servo
    # pulls toward ctrl = 0) would add their forces to every command
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_ACTUATION)
    return model
