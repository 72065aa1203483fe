"""pinocchio frame look-up by name, shared by the model loaders and the rigid-body model."""
from __future__ import annotations

import pinocchio as pin


def frame_id(model, name: str) -> int:
    """pinocchio frame id of link or site ``name``: its BODY (or OP_FRAME) frame where a joint
    has the same name (the Z1's ``gripperStator`` is a fixed joint and a link)."""
    for kind in (pin.FrameType.BODY, pin.FrameType.OP_FRAME):
        if model.existFrame(name, kind):
            return model.getFrameId(name, kind)
    return model.getFrameId(name)
