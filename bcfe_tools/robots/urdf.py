"""Prepare a URDF for MuJoCo and pinocchio: meshes resolved, non-revolute joints locked,
transmissions read.

- Mesh paths (``package://``, ``file://``, relative) become absolute (:mod:`.packages`);
  MuJoCo gets the collision geometry only (visual meshes, often COLLADA, are dropped).
- Every joint that is not a hinge — prismatic (e.g. a gripper's finger slides), planar,
  floating, or a joint with ``<mimic>`` — is **locked**: turned into a fixed joint at
  q = 0 clipped into its range, its displacement folded into the joint origin, so both
  MuJoCo and pinocchio see the same rigid chain. Each lock is reported in ``notes``.
- ``continuous`` joints become revolute with the range ±4π (MuJoCo and pinocchio then
  agree on one angle per joint; pinocchio would otherwise use a (cos, sin) pair).
- The gear ratio of each joint is the ``<mechanicalReduction>`` of the ``<transmission>``
  naming it (ROS 1 and ROS 2 layouts); 1 when none is given.
- **Rotor inertia** (armature): a URDF has no field for it, so each hinge gets the reflected
  inertia of a generic geared drive, N² J_rotor with J_rotor = ROTOR_INERTIA_PER_TORQUE ×
  the motor's peak torque τ_max/N, i.e. armature = ROTOR_INERTIA_PER_TORQUE · N · τ_max
  [kg m²] (τ_max the effort limit, N the stated gear ratio, or :data:`ASSUMED_GEAR` where
  the file states none above 1). The constant is fitted to the Indy7's MJCF (1.0, 0.5,
  0.1 kg m² at 432, 197, 80 N m and 121:1, 101:1: this rule gives 0.89, 0.41, 0.14).
  MuJoCo (``dof_armature``) and pinocchio (``model.armature``) get the same values, so the
  plant and the controller's nominal model agree, as with an MJCF's ``armature``.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from bcfe_tools.errors import ModelError
from bcfe_tools.robots.packages import resolve_mesh

CONTINUOUS_RANGE = 4 * np.pi  # [rad]
#: Reducer ratio assumed where a URDF states none above 1 (a ROS placeholder or no transmission).
ASSUMED_GEAR = 100.0
#: Generic rotor inertia per N m of motor peak torque [kg m² / (N m)] (module docstring).
ROTOR_INERTIA_PER_TORQUE = 1.7e-5


def generic_armature(effort: float, gear: float) -> float:
    """Reflected rotor inertia [kg m²] of a generic geared drive with joint peak torque
    ``effort`` [N m] and ratio ``gear`` (:data:`ASSUMED_GEAR` when ≤ 1.5); 0 without an effort limit."""
    n = gear if gear > 1.5 else ASSUMED_GEAR
    return ROTOR_INERTIA_PER_TORQUE * n * effort if np.isfinite(effort) and effort > 0 else 0.0


@dataclass(frozen=True)
class PreparedUrdf:
    """A URDF rewritten for both parsers.

    Attributes:
        path: the original file.
        pinocchio_xml: the URDF with locked joints fixed (for ``pinocchio.buildModelFromXML``).
        mujoco_xml: the same with absolute mesh paths, no visuals and a ``<mujoco><compiler>``
            block that keeps every link as a body (``fusestatic="false"``).
        gear: gear ratio motor:joint per hinge joint name (1 where the file gives none).
        gear_declared: names of the joints whose ratio the file states.
        locked: joint name → the position it is locked at [rad or m].
        armature: generic reflected rotor inertia per hinge joint name [kg m²] (module docstring).
        notes: one human-readable line per lock or conversion.
    """

    path: Path
    pinocchio_xml: str = field(repr=False)
    mujoco_xml: str = field(repr=False)
    gear: dict
    gear_declared: tuple
    locked: dict
    notes: tuple
    armature: dict = field(default_factory=dict)


def _rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _vec(text: str | None, default=(0.0, 0.0, 0.0)) -> np.ndarray:
    return np.array([float(x) for x in text.split()]) if text else np.array(default, dtype=float)


def _lock(j: ET.Element, notes: list[str], locked: dict, path: Path) -> None:
    name, kind = j.get("name"), j.get("type")
    lim = j.find("limit")
    lo = float(lim.get("lower", 0.0)) if lim is not None else 0.0
    hi = float(lim.get("upper", 0.0)) if lim is not None else 0.0
    q = float(np.clip(0.0, lo, hi)) if hi >= lo else 0.0
    if kind == "prismatic" and q != 0.0:
        origin = j.find("origin")
        if origin is None:
            origin = ET.SubElement(j, "origin")
        R = _rpy_matrix(_vec(origin.get("rpy")))
        axis = _vec(j.find("axis").get("xyz") if j.find("axis") is not None else None, (1.0, 0.0, 0.0))
        xyz = _vec(origin.get("xyz")) + R @ (axis / np.linalg.norm(axis)) * q
        origin.set("xyz", " ".join(f"{x:.12g}" for x in xyz))
    elif kind in ("revolute", "continuous") and q != 0.0:
        raise ModelError(f"{path}: joint '{name}' has <mimic> and a range excluding 0; bcfe cannot lock it")
    why = "mimics another joint" if j.find("mimic") is not None else f"is {kind}"
    unit = "m" if kind == "prismatic" else "rad"
    notes.append(f"joint '{name}' {why}: locked at {q:g} {unit} (bcfe drives revolute joints only)")
    locked[name] = q
    j.set("type", "fixed")
    for tag in ("axis", "limit", "mimic", "dynamics", "safety_controller", "calibration"):
        for e in j.findall(tag):
            j.remove(e)


def _gears(root: ET.Element, hinge: list[str]) -> tuple[dict, tuple]:
    gear = {n: 1.0 for n in hinge}
    declared = []
    for t in root.iter("transmission"):
        joints = [e.get("name") for e in t.findall("joint")]
        reds = [e.text for e in t.iter("mechanicalReduction") if e.text and e.text.strip()]
        if len(joints) == 1 and joints[0] in gear and reds:
            gear[joints[0]] = abs(float(reds[0]))
            declared.append(joints[0])
    return gear, tuple(declared)


@lru_cache(maxsize=16)
def _prepare(path_str: str, mtime: float) -> PreparedUrdf:
    path = Path(path_str)
    try:
        root = ET.fromstring(path.read_text(encoding="utf-8"))
    except (ET.ParseError, UnicodeDecodeError) as exc:
        raise ModelError(f"{path}: not a valid URDF (XML): {exc}") from None
    if root.tag != "robot":
        raise ModelError(f"{path}: not a URDF (root element <{root.tag}>, expected <robot>)")
    notes: list[str] = []
    locked: dict = {}
    hinge = []
    for j in root.findall("joint"):
        kind = j.get("type")
        if kind == "fixed":
            continue
        if kind in ("revolute", "continuous") and j.find("mimic") is None:
            if kind == "continuous":
                j.set("type", "revolute")
                lim = j.find("limit")
                if lim is None:
                    lim = ET.SubElement(j, "limit", effort="0", velocity="0")
                lim.set("lower", f"{-CONTINUOUS_RANGE:.12g}")
                lim.set("upper", f"{CONTINUOUS_RANGE:.12g}")
                notes.append(f"joint '{j.get('name')}' is continuous: treated as revolute in ±4π rad")
            hinge.append(j.get("name"))
        else:
            _lock(j, notes, locked, path)
    gear, declared = _gears(root, hinge)
    effort = {}
    for j in root.findall("joint"):
        if j.get("name") in gear:
            lim = j.find("limit")
            effort[j.get("name")] = float(lim.get("effort", 0.0)) if lim is not None else 0.0
    armature = {n: generic_armature(effort.get(n, 0.0), gear[n]) for n in hinge}
    for e in list(root):
        if e.tag in ("transmission", "gazebo", "mujoco"):
            root.remove(e)
    pin_xml = ET.tostring(root, encoding="unicode")
    for link in root.findall("link"):
        for v in link.findall("visual"):
            link.remove(v)
        for mesh in link.iter("mesh"):
            mesh.set("filename", str(resolve_mesh(mesh.get("filename", ""), path)))
    mj = ET.Element("mujoco")
    ET.SubElement(mj, "compiler", discardvisual="true", fusestatic="false", strippath="false",
                  balanceinertia="false")
    root.insert(0, mj)
    mj_xml = ET.tostring(root, encoding="unicode")
    return PreparedUrdf(path=path, pinocchio_xml=pin_xml, mujoco_xml=mj_xml, gear=gear, gear_declared=declared,
                        locked=locked, notes=tuple(notes), armature=armature)


def prepare_urdf(path: Path) -> PreparedUrdf:
    """The :class:`PreparedUrdf` of ``path`` (cached per file and modification time)."""
    path = Path(path).resolve()
    return _prepare(str(path), path.stat().st_mtime)
