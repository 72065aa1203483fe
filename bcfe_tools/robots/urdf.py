"""Prepare a URDF for MuJoCo and pinocchio: meshes resolved, non-revolute joints locked,
transmissions read.

- Mesh paths (``package://``, ``file://``, relative) become absolute (:mod:`.packages`);
  MuJoCo gets the collision geometry only (visual meshes, often COLLADA, are dropped); a
  collision mesh it cannot decode, or a missing one, is replaced by a stated primitive
  (:mod:`.meshes`). Inertias come from ``<inertial>`` only, in MuJoCo as in pinocchio.
- Every joint that is not a hinge — prismatic (e.g. a gripper's finger slides), planar,
  floating, or a joint with ``<mimic>`` — is **locked**: turned into a fixed joint at
  q = 0 clipped into its range, its displacement folded into the joint origin, so both
  MuJoCo and pinocchio see the same rigid chain. Each lock is reported in ``notes``. So is
  every hinge off the arm's serial chain (a gripper's fingers after the wrist flange, the
  other arms of a multi-arm model: :mod:`.chain`).
- A hinge's ``<dynamics damping friction>`` is removed with a note: MuJoCo would turn it into
  joint damping and frictionloss, friction of the simulated plant that its profile does not state.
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

import copy
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from bcfe_tools.errors import ModelError
from bcfe_tools.robots.chain import ChainRequest, select_chain
from bcfe_tools.robots.meshes import replace_unusable_meshes, replacement_note
from bcfe_tools.robots.origins import axis_rotation, rpy_matrix, rpy_of, vec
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
        notes: one human-readable line per lock or conversion, one for every replaced mesh.
        chain_xml: with a chosen chain, the URDF of that chain alone (:func:`_chain_file`), else "".
        replaced: the collision meshes replaced by primitives (:mod:`.meshes`).
        below_locked: links below a locked joint (never chosen as the TCP automatically).
    """

    path: Path
    pinocchio_xml: str = field(repr=False)
    mujoco_xml: str = field(repr=False)
    gear: dict
    gear_declared: tuple
    locked: dict
    notes: tuple
    armature: dict = field(default_factory=dict)
    chain_xml: str = field(default="", repr=False)
    replaced: tuple = ()
    below_locked: frozenset = frozenset()


def _lock(j: ET.Element, notes: list[str], locked: dict, why: str | None = None) -> None:
    """Make joint ``j`` fixed at q = 0 clipped into its range, its displacement folded into
    its origin; one note saying why (``why``, else its type or mimic)."""
    name, kind = j.get("name"), j.get("type")
    lim = j.find("limit")
    lo = float(lim.get("lower", 0.0)) if lim is not None else 0.0
    hi = float(lim.get("upper", 0.0)) if lim is not None else 0.0
    q = float(np.clip(0.0, lo, hi)) if hi >= lo and kind not in ("continuous",) else 0.0
    if kind in ("prismatic", "revolute") and q != 0.0:
        origin = j.find("origin")
        if origin is None:
            origin = ET.SubElement(j, "origin")
        R = rpy_matrix(vec(origin.get("rpy")))
        axis = vec(j.find("axis").get("xyz") if j.find("axis") is not None else None, (1.0, 0.0, 0.0))
        if kind == "prismatic":
            xyz = vec(origin.get("xyz")) + R @ (axis / np.linalg.norm(axis)) * q
            origin.set("xyz", " ".join(f"{x:.12g}" for x in xyz))
        else:
            origin.set("rpy", " ".join(f"{x:.12g}" for x in rpy_of(R @ axis_rotation(axis, q))))
    if why is None:
        why = "mimics another joint" if j.find("mimic") is not None else f"is {kind}"
    unit = "m" if kind == "prismatic" else "rad"
    notes.append(f"joint '{name}' {why}: locked at {q:g} {unit} (bcfe drives one serial chain of revolute joints)")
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


def _ignore_dynamics(root: ET.Element, hinge: list[str], notes: list[str]) -> None:
    """Remove the hinges' ``<dynamics damping friction>``: MuJoCo would make them joint damping
    and frictionloss of the simulated plant, whose friction is the plant profile's alone."""
    stated = []
    for j in root.findall("joint"):
        if j.get("name") not in hinge:
            continue
        for dyn in j.findall("dynamics"):
            vals = {k: float(dyn.get(k, 0.0)) for k in ("damping", "friction")}
            if any(v != 0.0 for v in vals.values()):
                stated.append(f"{j.get('name')} ({', '.join(f'{k} {v:g}' for k, v in vals.items() if v)})")
            j.remove(dyn)
    if stated:
        notes.append(f"<dynamics> of {len(stated)} joint(s) ignored: {'; '.join(stated)} — the simulated plant's "
                     "friction is its plant profile's (plant.toml) alone, and the controller's model has none")


@lru_cache(maxsize=16)
def _prepare(path_str: str, mtime: float, chain: ChainRequest) -> PreparedUrdf:
    path = Path(path_str)
    try:
        root = ET.fromstring(path.read_text(encoding="utf-8"))
    except (ET.ParseError, UnicodeDecodeError) as exc:
        raise ModelError(f"{path}: not a valid URDF (XML): {exc}") from None
    if root.tag != "robot":
        raise ModelError(f"{path}: not a URDF (root element <{root.tag}>, expected <robot>)")
    notes: list[str] = []
    locked: dict = {}
    candidates = [j.get("name") for j in root.findall("joint")
                  if j.get("type") in ("revolute", "continuous") and j.find("mimic") is None]
    off_chain = select_chain(root, candidates, path, chain)
    by_reason: dict[str, list[str]] = {}
    for j in root.findall("joint"):  # the chain's own file: joints off it fixed, nothing else changed
        if j.get("name") in off_chain:
            _lock(j, [], locked, off_chain[j.get("name")])
            by_reason.setdefault(off_chain[j.get("name")], []).append(
                f"{j.get('name')} at {locked[j.get('name')]:g} rad")
    for why, names in by_reason.items():
        notes.append(f"{len(names)} revolute joint(s) locked ({', '.join(names)}): each {why} "
                     "(bcfe drives one serial chain)")
    chain_root = copy.deepcopy(root)
    hinge = []
    for j in root.findall("joint"):
        kind = j.get("type")
        if kind == "fixed":
            continue
        if j.get("name") in candidates:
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
            _lock(j, notes, locked)
    _ignore_dynamics(root, hinge, notes)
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
    replaced = replace_unusable_meshes(root, path)
    if replaced:
        notes.append(replacement_note(replaced))
    mj = ET.Element("mujoco")
    # inertiafromgeom false: inertias from <inertial> only, as pinocchio's (links without one are massless)
    ET.SubElement(mj, "compiler", discardvisual="true", fusestatic="false", strippath="false",
                  balanceinertia="false", inertiafromgeom="false")
    root.insert(0, mj)
    mj_xml = ET.tostring(root, encoding="unicode")
    return PreparedUrdf(path=path, pinocchio_xml=pin_xml, mujoco_xml=mj_xml, gear=gear, gear_declared=declared,
                        locked=locked, notes=tuple(notes), armature=armature,
                        chain_xml=_chain_file(chain_root, path, chain, off_chain) if chain else "",
                        replaced=tuple(replaced), below_locked=_links_below(root, set(locked)))


def _links_below(root: ET.Element, joints: set) -> frozenset:
    """Links in the subtrees of the child links of ``joints``."""
    children: dict = {}
    start = []
    for j in root.findall("joint"):
        p, c = j.find("parent"), j.find("child")
        if p is not None and c is not None:
            children.setdefault(p.get("link"), []).append(c.get("link"))
            if j.get("name") in joints:
                start.append(c.get("link"))
    out, todo = set(), list(start)
    while todo:
        link = todo.pop()
        if link not in out:
            out.add(link)
            todo += children.get(link, [])
    return frozenset(out)


def _chain_file(root: ET.Element, path: Path, chain: ChainRequest, off_chain: dict) -> str:
    """The URDF of the chosen chain: the original with the joints off it fixed and mesh paths absolute."""
    for mesh in root.iter("mesh"):
        try:
            mesh.set("filename", str(resolve_mesh(mesh.get("filename", ""), path)))
        except ModelError:
            pass  # left as written: the loader replaces it again, with its note
    head = (f" The chain {chain.label().replace('--', '')} of {path}, written by bcfe: the joints off it are fixed "
            f"({', '.join(off_chain)}), mesh paths absolute; nothing else changed. ")
    return "<?xml version=\"1.0\"?>\n<!--" + head + "-->\n" + ET.tostring(root, encoding="unicode") + "\n"


def prepare_urdf(path: Path, chain: ChainRequest | None = None) -> PreparedUrdf:
    """The :class:`PreparedUrdf` of ``path`` with the chain ``chain`` (default: automatic;
    :mod:`.chain`), cached per file, modification time and chain."""
    path = Path(path).resolve()
    return _prepare(str(path), path.stat().st_mtime, chain or ChainRequest())


def write_chain_urdf(path: Path, chain: ChainRequest, out: Path) -> Path:
    """Write the URDF of the chain ``chain`` of ``path`` (the joints off it fixed, mesh paths
    absolute) to ``out`` atomically → ``out``."""
    import os

    text = prepare_urdf(path, chain).chain_xml
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, out)
    return out
