"""Joint names of a robot model file, read from its XML without building MuJoCo or pinocchio
models (a config or profile check must stay cheap). Files this reader does not understand
(MJCF ``replicate``/``attach``/``composite``, unreadable includes) fall back to
:func:`bcfe_tools.robot.load_robot`, which is authoritative."""
from __future__ import annotations

import functools
import re
import xml.etree.ElementTree as ET
from pathlib import Path

_GENERATORS = {"replicate", "attach", "composite", "flexcomp"}


class _Unsupported(Exception):
    pass


def _parse(path: Path) -> ET.Element:
    """The XML root; comments dropped first (MuJoCo's parser accepts ``--`` inside them, expat does not)."""
    text = re.sub(r"<!--.*?-->", "", path.read_text(encoding="utf-8"), flags=re.S)
    return ET.fromstring(text)


def _mjcf_root(path: Path, depth: int = 0) -> ET.Element:
    root = _parse(path)
    if depth > 8:
        raise _Unsupported
    for parent in list(root.iter()):
        for k, child in enumerate(list(parent)):
            if child.tag == "include":
                sub = _mjcf_root(path.parent / child.get("file", ""), depth + 1)
                parent.remove(child)
                for i, el in enumerate(list(sub)):
                    parent.insert(k + i, el)
    return root


def _mjcf_names(path: Path) -> tuple[str, ...]:
    root = _mjcf_root(path)
    names: list[str] = []
    for body in root.iter("worldbody"):
        for el in body.iter():
            if el.tag in _GENERATORS:
                raise _Unsupported
            if el.tag in ("joint", "freejoint"):
                names.append(el.get("name") or f"joint{len(names)}")
    return tuple(names)


def _urdf_names(path: Path) -> tuple[str, ...]:
    """The joints bcfe drives (revolute or continuous, no ``<mimic>``, on the arm's chain and not
    a jaw at its end; the others are locked by :mod:`bcfe_tools.robots.urdf`), depth-first from
    the root link, children in file order."""
    root = _parse(path)
    joints = [j for j in root.findall("joint") if j.get("type") in ("revolute", "continuous") and j.find("mimic") is None]
    every = root.findall("joint")
    children: dict[str, list[ET.Element]] = {}
    child_links = set()
    for j in every:
        p, c = j.find("parent"), j.find("child")
        if p is None or c is None:
            raise _Unsupported
        children.setdefault(p.get("link"), []).append(j)
        child_links.add(c.get("link"))
    roots = [ln.get("name") for ln in root.findall("link") if ln.get("name") not in child_links]
    if len(roots) != 1:
        raise _Unsupported
    movable = {id(j) for j in joints}
    out: list[str] = []
    seen = {roots[0]}
    stack = list(reversed(children.get(roots[0], [])))  # depth-first without recursion
    while stack:
        j = stack.pop()
        child = j.find("child").get("link")
        if child in seen:  # a link reached twice: not a tree (the authoritative loader names the error)
            raise _Unsupported
        seen.add(child)
        if id(j) in movable:
            out.append(j.get("name"))
        stack.extend(reversed(children.get(child, [])))
    # the loader's chain rules (robots/chain.py): hinges off the arm's serial chain and a jaw at
    # its end are locked there, so they are no joints of the config either
    from bcfe_tools.robots.chain import select_chain

    locked = select_chain(root, [j.get("name") for j in joints], path)
    return tuple(n for n in out if n not in locked)


@functools.lru_cache(maxsize=16)
def joint_names(path: str) -> tuple[str, ...]:
    """Joint names of the MJCF or URDF file ``path``, in model order.

    Raises ModelError (from the fallback loader) when the file cannot be read at all.
    """
    p = Path(path)
    try:
        return _urdf_names(p) if p.suffix.lower() == ".urdf" else _mjcf_names(p)
    except (_Unsupported, ET.ParseError, OSError, UnicodeDecodeError):
        from bcfe_tools.robot import load_robot

        return load_robot(p).joint_names
