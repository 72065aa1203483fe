"""Choose the tool-centre-point frame of a robot model.

In this order: the frame the user names (``--tcp FRAME``); a MuJoCo site or a link named
``tcp``; a link whose name ends in ``tcp`` (e.g. the Panda's ``panda_hand_tcp``); else the
last link: a leaf link rigidly attached to the last moving joint, never one below a joint
the loader locked (a gripper's jaw), preferring a tool-named link, then a massless frame
marker (:func:`last_link`; e.g. the UR5's ``tool0``, the Kinova's ``j2s6s200_end_effector``).
A name that is no link or site of the model raises one ModelError listing the candidates.
"""
from __future__ import annotations

from pathlib import Path

from bcfe_tools.errors import ModelError


def _body_frames(pmodel) -> list[str]:
    import pinocchio as pin

    return [f.name for f in pmodel.frames if f.type in (pin.FrameType.BODY, pin.FrameType.OP_FRAME)]


#: Words in a link name that mark a tool frame (``tool0``, ``end_effector``, ``left_gripper``, ``flange``)
TOOL_WORDS = ("tcp", "tool", "end_effector", "endeffector", "ee_link", "flange", "gripper")
MARKER_MASS = 1e-3  # [kg] a link this light is a frame marker, not a part


def last_link(pmodel, exclude: frozenset = frozenset()) -> str | None:
    """Name of the leaf link attached (through fixed joints) to the last moving joint and not
    in ``exclude`` (links below a locked joint, e.g. a gripper's jaw): the last one whose
    name has a TOOL_WORDS word, else the last frame marker (mass ≤ MARKER_MASS), else the
    last leaf; the last link not excluded (e.g. the hand) when every leaf is."""
    import pinocchio as pin

    last = pmodel.njoints - 1
    frames = list(pmodel.frames)
    parents = {f.parentFrame for f in frames if f.type == pin.FrameType.FIXED_JOINT}
    body = [i for i, f in enumerate(frames) if f.type == pin.FrameType.BODY and f.parentJoint == last]
    leaves = [i for i in body if i not in parents and frames[i].name not in exclude]
    if not leaves:
        kept = [i for i in body if frames[i].name not in exclude]
        return frames[kept[-1]].name if kept else None
    named = [i for i in leaves if any(w in frames[i].name.lower() for w in TOOL_WORDS)]
    markers = [i for i in leaves if frames[i].inertia.mass <= MARKER_MASS]
    return frames[(named or markers or leaves)[-1]].name


def choose_tcp(pmodel, site_names: tuple[str, ...], path: Path, requested: str | None = None,
               exclude: frozenset = frozenset()) -> str:
    """The TCP frame name (a pinocchio frame; a MuJoCo site or body of the same name);
    ``exclude``: links never chosen automatically (below a locked joint)."""
    candidates = [n for n in _body_frames(pmodel) if n not in ("universe", "world")]
    usable = set(candidates) | (set(site_names) & {f.name for f in pmodel.frames})
    if requested is not None:
        if requested not in usable:
            from bcfe_tools.robots.frames import frame_id

            tail = [n for n in candidates if pmodel.frames[frame_id(pmodel, n)].parentJoint == pmodel.njoints - 1]
            raise ModelError(f"{path}: --tcp '{requested}' is no link or site of the model (links after the last "
                             f"joint: {', '.join(tail) or 'none'})")
        return requested
    if "tcp" in usable:
        return "tcp"
    ends = [n for n in candidates if n.lower().endswith("tcp") and n not in exclude]
    if ends:
        return ends[-1]
    leaf = last_link(pmodel, exclude)
    if leaf is None:
        raise ModelError(f"{path}: no TCP frame: no 'tcp' site or link and no link after the last joint; "
                         "pass --tcp FRAME naming a link or site")
    return leaf
