"""The arm's serial chain in a URDF tree: which hinge joints are the arm's, which are locked.

bcfe drives one serial chain of hinges, from the base to the tool. In a URDF's link tree:

- **One serial chain** (every link has at most one child subtree with hinges): all its
  hinges are the arm's.
- **A branch after the wrist flange** (at least one hinge above the branching link, every
  branch below it with at most GRIPPER_MAX_JOINTS hinges: a gripper's fingers): the arm ends
  at the branching link; the hinges below it are locked (with a note), and the TCP is
  chosen among the links not below a locked joint (:mod:`.tcp`).
- **Several arms** (a branch before any hinge, e.g. Baxter's two arms and head on the
  torso, or a later branch with more than GRIPPER_MAX_JOINTS hinges on two branches): refused
  with the branches listed, unless a chain is chosen:
  ``arm`` (``--arm left``) picks the branch at the first branching link whose child link
  or first hinge is named ``<arm>…``; ``base_link``/``tip_link`` give the chain as the path
  between two links. Hinges off the chosen chain are locked (with a note); below the chosen
  branch the flange rule above applies again.
- **A jaw at the chain's end**: when the last hinge of the chain (not given by ``tip_link``)
  or its child link is named with a JAW_WORDS word, it is a one-jaw gripper's (the Z1's,
  the SO-100's), not an arm joint: locked, with a note.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from bcfe_tools.errors import ModelError

#: Most hinges a gripper finger branch has (Kinova's 3-finger hand: 2 per finger)
GRIPPER_MAX_JOINTS = 2
#: Words in the name of a serial chain's last hinge, or of its child link, that mark a
#: gripper's moving jaw (the Z1's ``jointGripper`` → ``gripperMover``, the SO-100's
#: ``gripper`` → ``jaw``)
JAW_WORDS = ("gripper", "jaw", "finger", "claw")


@dataclass(frozen=True)
class ChainRequest:
    """The user's choice of chain in a multi-arm model (all None: automatic).

    Attributes:
        arm: prefix of the branch's child link or first joint (e.g. ``left``).
        base_link: the link the chain starts from (hinges above it are locked).
        tip_link: the link the chain ends at (hinges off the path base → tip are locked).
    """

    arm: str | None = None
    base_link: str | None = None
    tip_link: str | None = None

    def __bool__(self) -> bool:
        return any(x is not None for x in (self.arm, self.base_link, self.tip_link))

    def label(self) -> str:
        if self.arm is not None:
            return f"--arm {self.arm}"
        return " ".join(f"--{k.replace('_', '-')} {v}" for k, v in (("base_link", self.base_link),
                                                                   ("tip_link", self.tip_link)) if v is not None)


class _Tree:
    def __init__(self, root: ET.Element, hinges: set[str], path: Path):
        self.path = path
        self.children: dict[str, list[tuple[ET.Element, str]]] = {}
        self.parent: dict[str, tuple[ET.Element, str]] = {}
        for j in root.findall("joint"):
            p, c = j.find("parent"), j.find("child")
            if p is None or c is None:
                continue
            self.children.setdefault(p.get("link"), []).append((j, c.get("link")))
            self.parent[c.get("link")] = (j, p.get("link"))
        self.links = [lk.get("name") for lk in root.findall("link")]
        roots = [n for n in self.links if n not in self.parent]
        if len(roots) != 1:
            raise ModelError(f"{path}: the links form {len(roots)} trees (roots: {', '.join(roots) or 'none'}); "
                             "a URDF has one root link")
        self.root = roots[0]
        self.hinges = hinges

    def hinges_below(self, link: str) -> list[str]:
        """Hinge joint names in the subtree of ``link``, depth first."""
        out = []
        for j, c in self.children.get(link, []):
            if j.get("name") in self.hinges:
                out.append(j.get("name"))
            out += self.hinges_below(c)
        return out

    def branches(self, link: str) -> list[tuple[ET.Element, str, list[str]]]:
        """Child subtrees of ``link`` holding hinges: (joint, child link, hinges incl. the joint)."""
        out = []
        for j, c in self.children.get(link, []):
            hs = ([j.get("name")] if j.get("name") in self.hinges else []) + self.hinges_below(c)
            if hs:
                out.append((j, c, hs))
        return out

    def path_joints(self, base: str, tip: str) -> list[str]:
        """Joint names on the path base → tip (tip below base), in order; ModelError otherwise."""
        out, link = [], tip
        while link != base:
            if link not in self.parent:
                raise ModelError(f"{self.path}: link '{tip}' is not below link '{base}'; the chain runs from "
                                 "--base-link down to --tip-link")
            j, link = self.parent[link]
            out.append(j.get("name"))
        return out[::-1]

    def check_link(self, name: str, option: str) -> None:
        if name not in self.links:
            raise ModelError(f"{self.path}: {option} '{name}' is no link of the model")


def _describe(branches) -> str:
    return "; ".join(f"'{c}' ({len(hs)} joint{'s' if len(hs) > 1 else ''}: {', '.join(hs)})"
                     for _, c, hs in branches)


def _refuse(tree: _Tree, at: str, branches) -> ModelError:
    prefixes = sorted({c.split("_")[0] for _, c, _ in branches})
    return ModelError(
        f"{tree.path}: the model has several arms: link '{at}' branches into {_describe(branches)}; "
        f"bcfe drives one serial chain: choose it with `bcfe init-robot MODEL --arm {'|'.join(prefixes)}` (or "
        "--base-link LINK --tip-link LINK), which writes that chain's own URDF to give as the robot")


def _walk(tree: _Tree, start: str, above: int, locks: dict[str, str], chosen: bool) -> None:
    """Follow the serial chain from ``start`` (``above`` hinges before it); lock gripper branches."""
    link = start
    while True:
        br = tree.branches(link)
        if not br:
            return
        if len(br) == 1:
            j, link, hs = br[0]
            above += j.get("name") in tree.hinges
            continue
        if above >= 1 and all(len(hs) <= GRIPPER_MAX_JOINTS for _, _, hs in br):
            for _, c, hs in br:
                for h in hs:
                    locks[h] = f"is after the wrist flange '{link}' on a branch (a gripper's)"
            return
        if chosen:
            raise ModelError(f"{tree.path}: the chosen chain branches again at link '{link}' into {_describe(br)}; "
                             "give the chain's end with --tip-link LINK")
        raise _refuse(tree, link, br)


def select_chain(root: ET.Element, hinges: list[str], path: Path,
                 request: ChainRequest | None = None) -> dict[str, str]:
    """Hinges of ``root`` (a URDF tree) off the arm's chain → why each is locked (module docstring).

    Raises:
        ModelError: several arms and no (or an unknown, or ambiguous) choice; the message lists them.
    """
    request = request or ChainRequest()
    if not hinges:
        return {}
    tree = _Tree(root, set(hinges), path)
    locks = _select(tree, hinges, path, request)
    if request.tip_link is None:
        _lock_end_jaw(tree, [h for h in hinges if h not in locks], locks)
    return locks


def _lock_end_jaw(tree: _Tree, chain: list[str], locks: dict[str, str]) -> None:
    """Lock the chain's last hinge when it is a jaw (module docstring)."""
    if len(chain) < 2:
        return
    child_of = {j.get("name"): c for c, (j, _) in tree.parent.items()}
    last = max(chain, key=lambda n: len(tree.path_joints(tree.root, child_of[n])))
    child = child_of[last]
    words = [w for w in JAW_WORDS if w in last.lower() or w in child.lower()]
    if words:
        locks[last] = (f"is the chain's last joint and moves '{child}', a gripper's jaw by its name ('{words[0]}')")


def _select(tree: _Tree, hinges: list[str], path: Path, request: ChainRequest) -> dict[str, str]:
    locks: dict[str, str] = {}
    if request.base_link is not None or request.tip_link is not None:
        base = request.base_link if request.base_link is not None else tree.root
        tree.check_link(base, "--base-link")
        if request.tip_link is not None:
            tree.check_link(request.tip_link, "--tip-link")
            on = set(tree.path_joints(base, request.tip_link))
        else:
            on = set(tree.hinges_below(base))
        above = set(tree.path_joints(tree.root, base))
        for h in hinges:
            if h in above:
                locks[h] = f"is above the chain's base '{base}'"
            elif h not in on:
                locks[h] = f"is off the chain {request.label()}"
        if request.tip_link is None:
            _walk(tree, base, 0, locks, chosen=True)
        if not set(hinges) - set(locks):
            raise ModelError(f"{path}: the chain {request.label()} has no revolute joint")
        return locks
    link, above = tree.root, 0
    while len(br := tree.branches(link)) == 1:  # down to the first branching link
        j, link, _ = br[0]
        above += j.get("name") in tree.hinges
    if len(br) <= 1:
        return locks
    if request.arm is None:
        if above >= 1 and all(len(hs) <= GRIPPER_MAX_JOINTS for _, _, hs in br):
            _walk(tree, tree.root, 0, locks, chosen=False)
            return locks
        raise _refuse(tree, link, br)
    arm = request.arm.lower()
    pick = [b for b in br if b[1].lower().startswith(arm) or b[2][0].lower().startswith(arm)]
    if len(pick) != 1:
        raise ModelError(f"{path}: --arm '{request.arm}' matches {len(pick)} of the branches at link '{link}' "
                         f"({_describe(br)}); give a prefix of one branch's first link or joint")
    (j, child, hs), = pick
    for _, c, others in br:
        if c != child:
            for h in others:
                locks[h] = f"is off the chain --arm {request.arm} (branch '{c}')"
    _walk(tree, child, above + (j.get("name") in tree.hinges), locks, chosen=True)
    return locks
