"""Resolve the mesh paths of a URDF: ``package://PKG/rest``, ``file://…`` and relative paths.

``package://PKG/rest`` is looked up, in this order, in
1. the URDF's own folder tree: an ancestor folder named PKG, or PKG beside an ancestor;
2. ``ROS_PACKAGE_PATH`` (colon-separated): an entry named PKG, or PKG inside an entry;
3. installed ``share/`` prefixes: ``AMENT_PREFIX_PATH``/``CMAKE_PREFIX_PATH`` entries and the
   ``cmeel.prefix/share`` folder of pip packages such as example-robot-data (whose URDFs
   write ``package://example-robot-data/robots/...``).
Relative paths are relative to the URDF's folder.

A mesh is opened only inside the folders a model may keep its meshes in: the model's root
(the nearest ancestor of the URDF's folder holding a ``package.xml``, else the folder above
the URDF's, the usual ``urdf/`` beside ``meshes/`` layout), the package a ``package://`` name
found, and the package folders searched (``ROS_PACKAGE_PATH`` entries and the ``share/``
prefixes). A path that resolves elsewhere (``/etc/passwd``, ``../../../../etc/shadow``,
``package://pkg/../../x``, a link out of the tree) is :class:`MeshOutsideModel`: the model is
refused with one line, the file never opened.
"""
from __future__ import annotations

import os
import site
import sys
from functools import lru_cache
from pathlib import Path

from bcfe_tools.errors import ModelError


@lru_cache(maxsize=1)
def share_roots() -> tuple[Path, ...]:
    """Folders that may hold ``<PKG>/``: installed ``share`` prefixes (cmeel, ament, cmake)."""
    roots: list[Path] = []
    for var in ("AMENT_PREFIX_PATH", "CMAKE_PREFIX_PATH"):
        roots += [Path(p) / "share" for p in os.environ.get(var, "").split(os.pathsep) if p]
    sites = list(sys.path)
    try:
        sites += site.getsitepackages()
    except AttributeError:  # some virtualenv layouts
        pass
    for s in dict.fromkeys(sites):
        p = Path(s) / "cmeel.prefix" / "share"
        if p.is_dir():
            roots.append(p)
    return tuple(dict.fromkeys(r for r in roots if r.is_dir()))


def package_candidates(pkg: str, urdf_dir: Path) -> list[Path]:
    """Folders that may be package ``pkg``, in search order (see the module docstring)."""
    out: list[Path] = []
    for anc in (urdf_dir, *urdf_dir.parents):
        if anc.name == pkg:
            out.append(anc)
        out.append(anc / pkg)
    for entry in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
        if entry:
            e = Path(entry).expanduser()
            out += [e] if e.name == pkg else []
            out.append(e / pkg)
    out += [r / pkg for r in share_roots()]
    return out


class MeshOutsideModel(ModelError):
    """A mesh path that resolves outside every folder a model may keep its meshes in."""


def model_root(urdf_dir: Path) -> Path:
    """The folder a model's own files live under: the nearest ancestor of ``urdf_dir``
    (itself included) holding a ``package.xml``, else ``urdf_dir``'s parent."""
    for anc in (urdf_dir, *urdf_dir.parents):
        if (anc / "package.xml").is_file():
            return anc
    return urdf_dir.parent


def _inside(p: Path, roots) -> bool:
    return any(p == r or r in p.parents for r in roots)


def _contained(p: Path, filename: str, urdf: Path, roots: list[Path]) -> Path:
    """``p`` resolved (links followed) when it lies inside one of ``roots``; else MeshOutsideModel."""
    real = p.resolve()
    allowed = [r.resolve() for r in roots]
    if not _inside(real, allowed):
        raise MeshOutsideModel(
            f"{urdf}: mesh '{filename}' resolves to {real}, outside the model's folder {allowed[0]} and the "
            "package folders searched: bcfe opens meshes only there (put the mesh in the model's package, or "
            "name it package://PKG/...)")
    return real


def resolve_mesh(filename: str, urdf: Path) -> Path:
    """Absolute path of a URDF ``<mesh filename>`` inside the model's folders (module
    docstring); ModelError naming the URDF and the mesh (and where it looked) when no file
    exists, MeshOutsideModel when it lies elsewhere."""
    urdf_dir = urdf.resolve().parent
    roots = [model_root(urdf_dir)]
    roots += [Path(e).expanduser() for e in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if e]
    roots += list(share_roots())
    if filename.startswith("package://"):
        rest = filename[len("package://"):]
        pkg, _, sub = rest.partition("/")
        tried = package_candidates(pkg, urdf_dir)
        for base in tried:
            p = base / sub
            if p.is_file():
                return _contained(p, filename, urdf, [base, *roots])
        raise ModelError(
            f"{urdf}: mesh '{filename}' not found: package '{pkg}' is not in the URDF's folder tree, "
            f"ROS_PACKAGE_PATH or an installed share/ folder (set ROS_PACKAGE_PATH to the folder holding '{pkg}')")
    path = filename[len("file://"):] if filename.startswith("file://") else filename
    p = Path(path).expanduser()
    p = p if p.is_absolute() else urdf_dir / p
    real = _contained(p, filename, urdf, roots)  # before anything looks at the file
    if not real.is_file():
        raise ModelError(f"{urdf}: mesh '{filename}' not found (looked for {p})")
    return real
