"""Collision meshes MuJoCo cannot use, replaced by stated primitives.

bcfe's identification and control need the links' inertias, which come from the URDF's
``<inertial>`` (never from meshes: the MuJoCo model is compiled with
``inertiafromgeom="false"``), and the scenarios need a tool geometry that can touch the
plate. Meshes are only that geometry, so a collision mesh MuJoCo cannot use does not stop
the model from loading:

- a mesh MuJoCo cannot decode (any format without a MuJoCo decoder, e.g. Collada ``.dae``
  in any letter case, or a damaged file — decided by compiling it alone, not by its
  extension) is replaced by its **bounding box** in the mesh frame (``scale`` applied), read
  with ``trimesh`` (Collada through ``pycollada``);
- a mesh that neither MuJoCo nor trimesh can read, or a file that is not found, is replaced
  by a **sphere at the mesh frame's origin** with the radius of the solid sphere of the
  link's mass and mean principal inertia, r = √(5 Ī / (2 m)), clipped to
  [SPHERE_MIN, SPHERE_MAX] (SPHERE_DEFAULT without an ``<inertial>``).

Visual geoms are dropped in any case (MuJoCo gets the collision geometry only).
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from bcfe_tools.errors import ModelError
from bcfe_tools.robots.origins import rpy_matrix, vec
from bcfe_tools.robots.packages import MeshOutsideModel, resolve_mesh

SPHERE_MIN, SPHERE_MAX, SPHERE_DEFAULT = 0.01, 0.15, 0.05  # [m]


@dataclass(frozen=True)
class MeshReplacement:
    """One collision mesh replaced by a primitive.

    Attributes:
        link: the link carrying the geom.
        mesh: the mesh's file name as the URDF writes it.
        reason: why MuJoCo cannot use it (its decoder's message, or where the file was expected).
        primitive: what replaces it, e.g. ``box 0.083 x 0.083 x 0.157 m (bounding box)``.
    """

    link: str
    mesh: str
    reason: str
    primitive: str

    def describe(self) -> str:
        return f"'{self.link}' {Path(self.mesh).name}: {self.primitive}"


@lru_cache(maxsize=256)
def _decode_error(path_str: str, mtime: float) -> str | None:
    """None when MuJoCo compiles the mesh file alone, else its (first-line) message."""
    import mujoco

    spec = mujoco.MjSpec()
    spec.add_mesh(name="m", file=path_str)
    spec.worldbody.add_body(name="b").add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname="m")
    try:
        spec.compile()
    except Exception as exc:  # mujoco raises ValueError with the decoder's message
        line = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        return line.removeprefix("Error: ").replace(path_str, Path(path_str).name)
    return None


def decode_error(path: Path) -> str | None:
    """Why MuJoCo cannot use the mesh file ``path`` (None when it can); cached per file and mtime."""
    return _decode_error(str(path), path.stat().st_mtime)


@lru_cache(maxsize=256)
def _bounds(path_str: str, mtime: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    import trimesh

    mesh = trimesh.load(path_str, force="mesh")
    b = np.asarray(mesh.bounds, dtype=float)
    if b.shape != (2, 3) or not np.all(np.isfinite(b)):
        raise ValueError("no vertices")
    return tuple(b[0]), tuple(b[1])


def mesh_bounds(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned bounds (lower, upper) [file units] of a mesh file, read with trimesh."""
    lo, hi = _bounds(str(path), path.stat().st_mtime)
    return np.array(lo), np.array(hi)


def inertia_sphere_radius(link: ET.Element) -> float:
    """Radius [m] of the solid sphere with the link's mass and mean principal inertia (module docstring)."""
    inertial = link.find("inertial")
    mass = inertial.find("mass") if inertial is not None else None
    inertia = inertial.find("inertia") if inertial is not None else None
    if mass is None or inertia is None or float(mass.get("value", 0.0)) <= 0.0:
        return SPHERE_DEFAULT
    i_mean = np.mean([float(inertia.get(k, 0.0)) for k in ("ixx", "iyy", "izz")])
    r = np.sqrt(max(5.0 * i_mean / (2.0 * float(mass.get("value"))), 0.0))
    return float(np.clip(r, SPHERE_MIN, SPHERE_MAX))


def _replace(collision: ET.Element, geometry: ET.Element, mesh: ET.Element, shape: ET.Element,
             offset: np.ndarray) -> None:
    origin = collision.find("origin")
    if origin is None:
        origin = ET.SubElement(collision, "origin")
    xyz = vec(origin.get("xyz")) + rpy_matrix(vec(origin.get("rpy"))) @ offset
    origin.set("xyz", " ".join(f"{x:.9g}" for x in xyz))
    geometry.remove(mesh)
    geometry.append(shape)


def replace_unusable_meshes(root: ET.Element, urdf: Path) -> list[MeshReplacement]:
    """Give every collision ``<mesh>`` of ``root`` (a URDF tree, edited in place) an absolute
    file name MuJoCo can decode, or replace it by a primitive (module docstring) → the replacements."""
    out: list[MeshReplacement] = []
    for link in root.findall("link"):
        for collision in link.findall("collision"):
            geometry = collision.find("geometry")
            mesh = geometry.find("mesh") if geometry is not None else None
            if mesh is None:
                continue
            written = mesh.get("filename", "")
            scale = vec(mesh.get("scale"), (1.0, 1.0, 1.0))
            try:
                file = resolve_mesh(written, urdf)
            except MeshOutsideModel:
                raise
            except ModelError as exc:
                reason = "file not found" + str(exc).split(" not found", 1)[-1]  # where it was expected
                file = None
            else:
                reason = decode_error(file)
                if reason is None:
                    mesh.set("filename", str(file))
                    continue
            try:
                if file is None:
                    raise ValueError("file not found")
                lo, hi = mesh_bounds(file)
                lo, hi = np.minimum(lo * scale, hi * scale), np.maximum(lo * scale, hi * scale)
                size = np.maximum(hi - lo, 1e-4)
                shape = ET.Element("box", size=" ".join(f"{s:.9g}" for s in size))
                _replace(collision, geometry, mesh, shape, (lo + hi) / 2)
                what = "bounding box {} m".format(" x ".join(f"{s:.3g}" for s in size))
            except Exception as exc:  # trimesh raises many kinds on files it cannot read
                r = inertia_sphere_radius(link)
                _replace(collision, geometry, mesh, ET.Element("sphere", radius=f"{r:.6g}"), np.zeros(3))
                why = "" if file is None else f", trimesh cannot read it either: {str(exc).splitlines()[0][:80]}"
                what = f"sphere r {r:.3g} m at the mesh origin (the link's inertia-equivalent sphere{why})"
            out.append(MeshReplacement(link=link.get("name"), mesh=written, reason=reason, primitive=what))
    return out


def replacement_note(replaced: list[MeshReplacement]) -> str:
    """The one note listing every replaced collision mesh, grouped by why MuJoCo cannot use it."""
    groups: dict[str, list[str]] = {}
    for r in replaced:
        why = "no MuJoCo decoder for this format" if r.reason.startswith("no decoder found") else r.reason
        groups.setdefault(why, []).append(r.describe())
    body = " | ".join(f"{why}: {', '.join(items)}" for why, items in groups.items())
    return (f"{len(replaced)} collision mesh(es) replaced by primitives (visual geoms dropped; inertias from the "
            f"URDF's <inertial>, never from meshes) — {body}")
