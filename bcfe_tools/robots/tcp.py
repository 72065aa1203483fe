"""Choose the tool-centre-point frame of a robot model.

In this order: the frame the user names (``--tcp FRAME``); a MuJoCo site or a link named
``tcp``; a link whose name ends in ``tcp`` (e.g. the Panda's ``panda_hand_tcp``); else the
last link: the leaf link rigidly attached to the last moving joint (the last such leaf in
the model's order, e.g. the UR5's ``tool0``). A name that is no link or site of the model
raises one ModelError listing the candidates.
"""
from __future__ import annotations

from pathlib import Path

from bcfe_tools.errors import ModelError


def _body_frames(pmodel) -> list[str]:
    import pinocchio as pin

    return [f.name for f in pmodel.frames if f.type in (pin.FrameType.BODY, pin.FrameType.OP_FRAME)]


def last_link(pmodel) -> str | None:
    """Name of the leaf link attached (through fixed joints) to the last moving joint."""
    import pinocchio as pin

    last = pmodel.njoints - 1
    frames = list(pmodel.frames)
    parents = {f.parentFrame for f in frames if f.type == pin.FrameType.FIXED_JOINT}
    leaves = [i for i, f in enumerate(frames)
              if f.type == pin.FrameType.BODY and f.parentJoint == last and i not in parents]
    return frames[leaves[-1]].name if leaves else None


def choose_tcp(pmodel, site_names: tuple[str, ...], path: Path, requested: str | None = None) -> str:
    """The TCP frame name (a pinocchio frame; a MuJoCo site or body of the same name)."""
    candidates = [n for n in _body_frames(pmodel) if n not in ("universe", "world")]
    usable = set(candidates) | (set(site_names) & {f.name for f in pmodel.frames})
    if requested is not None:
        if requested not in usable:
            tail = [n for n in candidates if pmodel.frames[pmodel.getFrameId(n)].parentJoint == pmodel.njoints - 1]
            raise ModelError(f"{path}: --tcp '{requested}' is no link or site of the model (links after the last "
                             f"joint: {', '.join(tail) or 'none'})")
        return requested
    if "tcp" in usable:
        return "tcp"
    ends = [n for n in candidates if n.lower().endswith("tcp")]
    if ends:
        return ends[-1]
    leaf = last_link(pmodel)
    if leaf is None:
        raise ModelError(f"{path}: no TCP frame: no 'tcp' site or link and no link after the last joint; "
                         "pass --tcp FRAME naming a link or site")
    return leaf
