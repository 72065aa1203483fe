"""Load one robot model file into both MuJoCo and pinocchio, with its joint metadata.

The same file (MJCF, or URDF) feeds the simulated plant (MuJoCo) and every model-based
computation of identification and control (pinocchio), so the two can never disagree about
kinematics or inertia. bcfe drives hinge (revolute) joints; a URDF's other joints (e.g. a
gripper's finger slides) are locked (:mod:`bcfe_tools.robots.urdf`), an MJCF's are refused.

MJCF has no field for gear ratio or velocity limit; bcfe reads them from
``<custom><numeric name="bcfe_gear_ratio" .../><numeric name="bcfe_velocity_limit" .../>``
(one value per joint), falling back to a motor actuator's ``gear`` and to +inf. A URDF gives
them in ``<transmission>…<mechanicalReduction>`` and ``<limit velocity effort>``; its
``package://`` and relative mesh paths are resolved (:mod:`bcfe_tools.robots.packages`).
The TCP frame: :mod:`bcfe_tools.robots.tcp`. docs/robots.md is the user's view.
"""
from __future__ import annotations

import contextlib
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bcfe_tools.errors import ModelError
from bcfe_tools.paths import bundled_robots, robot_file


@dataclass(frozen=True)
class Robot:
    """A robot model and its joint metadata, arrays in model (joint) order.

    Attributes:
        name: bundled name or the file's stem.
        path: the model file.
        joint_names: hinge joint names, shape (n,).
        lower, upper: position limits [rad], shape (n,).
        velocity_limit: [rad/s], shape (n,) (+inf where the file gives none).
        effort_limit: [N m], shape (n,) (+inf where the file gives none).
        gear_ratio: reducer ratio motor:joint, shape (n,) (1 where the file gives none).
        tcp_frame: name of the tool-centre-point frame (a pinocchio frame, and a MuJoCo
            site of the same name in :meth:`mujoco_model`).
        locked: non-revolute joints locked by the loader → position [m or rad].
        notes: what the loader changed or assumed, one line each (locks, conversions).
        gear_declared: per joint, True where the file states the gear ratio.
        chain: the :class:`~bcfe_tools.robots.chain.ChainRequest` a URDF was loaded with
            (None: automatic). Worker processes reload a robot by its path, so the CLI
            writes a chosen chain as its own URDF (``bcfe init-robot --arm``).
    """

    name: str
    path: Path
    joint_names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    velocity_limit: np.ndarray
    effort_limit: np.ndarray
    gear_ratio: np.ndarray
    tcp_frame: str
    locked: dict = field(default_factory=dict)
    notes: tuple = ()
    gear_declared: np.ndarray | None = None
    chain: object = None

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joint_names)

    def joint_index(self, name: str) -> int:
        """Index of a joint by name; ModelError naming the known joints otherwise."""
        try:
            return self.joint_names.index(name)
        except ValueError:
            raise ModelError(
                f"{self.path}: no joint named '{name}' (joints: {', '.join(self.joint_names)})"
            ) from None

    def mujoco_spec(self):
        """A fresh ``mujoco.MjSpec`` of the robot, with a site named :attr:`tcp_frame`."""
        return _mujoco_spec(self.path, self.tcp_frame, self.chain)

    def mujoco_model(self):
        """A fresh ``mujoco.MjModel`` (from :meth:`mujoco_spec`)."""
        return _compile(self.mujoco_spec(), self.path)

    def pinocchio_model(self):
        """A fresh ``pinocchio.Model`` loaded from :attr:`path`."""
        return _load_pinocchio(self.path, self.chain)


@contextlib.contextmanager
def _quiet_stderr():
    """Silence C-level stderr chatter of model parsers (they also raise on error)."""
    try:
        fd = os.dup(2)
    except OSError:  # no stderr to silence
        yield
        return
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(fd, 2)
            os.close(fd)


def _is_urdf(path: Path) -> bool:
    return path.suffix.lower() == ".urdf"


def _raw_spec(path: Path, chain=None):
    import mujoco

    try:
        if _is_urdf(path):
            from bcfe_tools.robots.urdf import prepare_urdf

            prep = prepare_urdf(path, chain)
            spec = mujoco.MjSpec.from_string(prep.mujoco_xml)
            for j in spec.joints:  # the generic rotor inertia (robots.urdf), as an MJCF's armature
                j.armature = prep.armature.get(j.name, 0.0)
            # as the bundled MJCF: implicit joint damping (the plant's friction), robot geoms
            # touch the scene (plate) but not each other
            spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
            for g in spec.geoms:
                g.contype, g.conaffinity = 1, 0
            return spec
        spec = mujoco.MjSpec.from_file(str(path))
        for j in spec.joints:  # the plant's friction is its profile's alone (_own_friction_note)
            j.damping = np.zeros_like(np.asarray(j.damping, dtype=float))
            j.frictionloss = 0.0
        return spec
    except Exception as exc:  # mujoco raises ValueError with the parser's message
        if isinstance(exc, ModelError):
            raise
        msg = str(exc).strip().splitlines()
        raise ModelError(f"{path}: MuJoCo cannot load the model: {' '.join(msg)[:300]}") from None


def _compile(spec, path: Path):
    try:
        return spec.compile()
    except Exception as exc:
        msg = str(exc).strip().splitlines()
        hint = ""
        if "mass and inertia of moving bodies" in str(exc):
            hint = (" (a link moved by a joint has no <inertial>, or zero mass and inertia: the simulated plant "
                    "cannot move a massless body, and bcfe takes inertias from <inertial> only, never from geometry)")
        raise ModelError(f"{path}: MuJoCo cannot load the model: {' '.join(msg)[:300]}{hint}") from None


def _mujoco_spec(path: Path, tcp: str | None, chain=None):
    """The robot's MjSpec; a site named ``tcp`` is added on the body of that name when the
    model has no such site (a URDF link, an MJCF body)."""
    spec = _raw_spec(path, chain)
    if tcp is not None and tcp not in {s.name for s in spec.sites}:
        body = spec.body(tcp)
        if body is None:
            raise ModelError(f"{path}: the TCP frame '{tcp}' is no site or body of the MuJoCo model")
        body.add_site(name=tcp, pos=[0.0, 0.0, 0.0], size=[0.01, 0.01, 0.01])
    return spec


def _own_friction_note(path: Path) -> tuple[str, ...]:
    """An MJCF's joint damping and frictionloss, which the loader zeroes: MuJoCo would add them
    to the simulated plant's friction, which is its plant profile's alone (one note, or none)."""
    import mujoco

    model = mujoco.MjModel.from_xml_path(str(path))
    stated = [f"{mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, int(model.dof_jntid[i]))} "
              f"(damping {model.dof_damping[i]:g}, frictionloss {model.dof_frictionloss[i]:g})"
              for i in range(model.nv) if model.dof_damping[i] != 0.0 or model.dof_frictionloss[i] != 0.0]
    if not stated:
        return ()
    return (f"joint damping/frictionloss of {len(stated)} joint(s) set to 0: {'; '.join(stated)} — the simulated "
            "plant's friction is its plant profile's (plant.toml) alone",)


def _load_mujoco(path: Path, chain=None):
    return _compile(_raw_spec(path, chain), path)


def _load_pinocchio(path: Path, chain=None):
    import pinocchio as pin

    try:
        with _quiet_stderr():
            if _is_urdf(path):
                from bcfe_tools.robots.urdf import prepare_urdf

                prep = prepare_urdf(path, chain)
                model = pin.buildModelFromXML(prep.pinocchio_xml)
                for name, a in prep.armature.items():  # the same rotor inertia MuJoCo gets
                    model.armature[model.joints[model.getJointId(name)].idx_v] = a
                return model
            return pin.buildModelFromMJCF(str(path))
    except ModelError:
        raise
    except Exception as exc:
        raise ModelError(f"{path}: pinocchio cannot load the model: {str(exc)[:300]}") from None


def _custom_numeric(model, name: str, n: int, path: Path) -> np.ndarray | None:
    import mujoco

    nid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, name)
    if nid < 0:
        return None
    adr, size = model.numeric_adr[nid], model.numeric_size[nid]
    if size != n:
        raise ModelError(f"{path}: custom numeric '{name}' has {size} values, expected {n} (one per joint)")
    return np.array(model.numeric_data[adr : adr + size], dtype=float)


def _check_physical(path: Path, names, lower, upper, velocity, effort, gear) -> None:
    """ModelError naming the file, joint and quantity when a model value is not physical: a
    gear ratio that is not a finite number > 0, a velocity or effort limit that is NaN or
    ≤ 0 (+inf: none given), a joint range that is NaN or empty."""
    checks = (("gear ratio", gear, lambda x: np.isfinite(x) & (x > 0), "a finite number > 0"),
              ("velocity limit [rad/s]", velocity, lambda x: ~np.isnan(x) & (x > 0), "> 0"),
              ("effort limit [N m]", effort, lambda x: ~np.isnan(x) & (x > 0), "> 0"),
              ("joint range [rad]", upper - lower, lambda x: ~np.isnan(x) & (x > 0), "lower < upper"))
    for what, values, ok, expected in checks:
        bad = np.flatnonzero(~ok(np.asarray(values, dtype=float)))
        if bad.size:
            i = int(bad[0])
            raise ModelError(f"{path}: joint '{names[i]}' has {what} {float(values[i]):g} (expected {expected})")


def load_robot(name_or_path: str | os.PathLike, tcp: str | None = None, chain=None) -> Robot:
    """Load a bundled robot by name (``"indy7"``, ``"ur5"``, ``"panda"``) or any MJCF/URDF
    file with hinge joints; ``tcp`` names the TCP frame (default: :mod:`bcfe_tools.robots.tcp`);
    ``chain`` (a :class:`~bcfe_tools.robots.chain.ChainRequest`, URDF only) picks one arm of
    a multi-arm model.

    Raises:
        ModelError: the file is missing, unparsable, has no joints, has a non-hinge joint in
            an MJCF (free, ball, slide), a mesh that cannot be found, or no usable TCP frame;
            the message names the file.
    """
    import mujoco

    from bcfe_tools.robots.tcp import choose_tcp

    text = str(name_or_path)
    if text in bundled_robots():
        path, name = robot_file(text), text
    else:
        path = Path(text).expanduser()
        name = path.stem
        if not path.is_file():
            hint = ""
            if text in ("ur5", "panda"):
                hint = " ('ur5' and 'panda' come from the pip package example-robot-data: pip install example-robot-data)"
            raise ModelError(
                f"{path}: robot model not found (give a bundled name: "
                f"{', '.join(bundled_robots())}, or a path to an MJCF .xml or URDF .urdf file){hint}"
            )
        if path.suffix.lower() not in (".xml", ".mjcf", ".urdf"):
            raise ModelError(f"{path}: unsupported model file type '{path.suffix}' (expected .xml/.mjcf or .urdf)")
    if chain and not _is_urdf(path):
        raise ModelError(f"{path}: --arm, --base-link and --tip-link are for URDF models "
                         "(an MJCF fixes its own joints)")
    model = _load_mujoco(path, chain)
    if model.njnt == 0:
        raise ModelError(f"{path}: the model has no joints")
    kinds = {int(mujoco.mjtJoint.mjJNT_FREE): "free", int(mujoco.mjtJoint.mjJNT_BALL): "ball",
             int(mujoco.mjtJoint.mjJNT_SLIDE): "slide"}
    for j in range(model.njnt):
        t = int(model.jnt_type[j])
        if t != int(mujoco.mjtJoint.mjJNT_HINGE):
            jname = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"#{j}"
            raise ModelError(
                f"{path}: joint '{jname}' is a {kinds.get(t, 'non-hinge')} joint; bcfe supports hinge (revolute) "
                "joints only (a URDF's non-revolute joints are locked; an MJCF must fix them itself)"
            )
    n = model.njnt
    names = tuple(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint{j}" for j in range(n))
    pmodel = _load_pinocchio(path, chain)
    pnames = tuple(pmodel.names[1:])
    if pmodel.nq != n or pnames != names:
        raise ModelError(
            f"{path}: MuJoCo and pinocchio read different joints ({', '.join(names)} vs {', '.join(pnames)})"
        )
    limited = model.jnt_limited.astype(bool)
    lower = np.where(limited, model.jnt_range[:, 0], -np.inf)
    upper = np.where(limited, model.jnt_range[:, 1], np.inf)
    locked, notes, exclude, replaced = {}, (), frozenset(), ()
    if _is_urdf(path):  # MuJoCo drops URDF effort/velocity limits; pinocchio keeps them
        from bcfe_tools.robots.urdf import prepare_urdf

        prep = prepare_urdf(path, chain)
        effort = np.where(pmodel.effortLimit > 0, pmodel.effortLimit, np.inf)
        velocity = np.where(pmodel.velocityLimit > 0, pmodel.velocityLimit, np.inf)
        gear = np.array([prep.gear[nm] for nm in names], dtype=float)
        declared = np.array([nm in prep.gear_declared for nm in names])
        locked, notes, exclude, replaced = dict(prep.locked), prep.notes, prep.below_locked, prep.replaced
    else:
        notes = _own_friction_note(path)
        frc_limited = model.jnt_actfrclimited.astype(bool)
        effort = np.where(frc_limited, model.jnt_actfrcrange[:, 1], np.inf)
        velocity = _custom_numeric(model, "bcfe_velocity_limit", n, path)
        velocity = np.full(n, np.inf) if velocity is None else velocity
        gear = _custom_numeric(model, "bcfe_gear_ratio", n, path)
        declared = np.full(n, gear is not None)
        if gear is None:
            gear = np.ones(n)
            for a in range(model.nu):
                if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT:
                    gear[model.actuator_trnid[a, 0]] = abs(model.actuator_gear[a, 0])
                    declared[model.actuator_trnid[a, 0]] = True
    _check_physical(path, names, lower, upper, velocity, effort, gear)
    if model.nu > 0:
        notes = (*notes, f"the model defines {model.nu} actuator(s); the simulated plant disables them (bcfe applies "
                 "the joint torques itself), their gear is read as the joint's gear ratio")
    sites = tuple(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, i) or "" for i in range(model.nsite))
    tcp_frame = choose_tcp(pmodel, sites, path, tcp, exclude)
    tool_model = _compile(_mujoco_spec(path, tcp_frame, chain), path)  # the TCP must exist for MuJoCo too
    if replaced:
        notes = (*notes, tool_contact_note(tool_model, tcp_frame))
    for arr in (lower, upper, velocity, effort, gear, declared):
        arr.setflags(write=False)
    return Robot(name=name, path=path.resolve(), joint_names=names, lower=lower, upper=upper,
                 velocity_limit=velocity, effort_limit=effort, gear_ratio=gear, tcp_frame=tcp_frame,
                 locked=locked, notes=tuple(notes), gear_declared=declared, chain=chain or None)


def tool_contact_note(model, tcp: str) -> str:
    """What touches the plate: the geoms of the TCP's body and the bodies welded to it
    (:func:`bcfe_tools.scenarios.rectangle.tool_lowest_point` reads the same), one line."""
    import mujoco

    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, tcp)
    weld = model.body_weldid[model.site_bodyid[sid]]
    kinds = {int(mujoco.mjtGeom.mjGEOM_BOX): "box", int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
             int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsule", int(mujoco.mjtGeom.mjGEOM_CYLINDER): "cylinder",
             int(mujoco.mjtGeom.mjGEOM_MESH): "mesh", int(mujoco.mjtGeom.mjGEOM_ELLIPSOID): "ellipsoid"}
    parts = []
    for g in range(model.ngeom):
        if model.body_weldid[model.geom_bodyid[g]] != weld:
            continue
        kind = kinds.get(int(model.geom_type[g]), "geom")
        size = model.geom_size[g]
        dims = {"box": " x ".join(f"{2 * x:.3g}" for x in size), "sphere": f"r {size[0]:.3g}",
                "capsule": f"r {size[0]:.3g}, length {2 * size[1]:.3g}",
                "cylinder": f"r {size[0]:.3g}, length {2 * size[1]:.3g}"}.get(kind, "bounding box " + " x ".join(
                    f"{2 * x:.3g}" for x in model.geom_aabb[g, 3:]))
        body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, int(model.geom_bodyid[g]))
        parts.append(f"{kind} {dims} m on '{body}'")
    geoms = "; ".join(parts) if parts else f"no geom: the TCP point '{tcp}' alone"
    return f"the tool's plate contact (the geoms welded to the TCP '{tcp}'): {geoms}"
