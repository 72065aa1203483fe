"""The sweep protocol never drives a joint into its end stop."""
from __future__ import annotations

import pytest

from bcfe_tools.identify.design import SweepDesign
from bcfe_tools.identify.sweep import default_pose, joint_reference


@pytest.mark.parametrize("k", range(6))
def test_every_plateau_reference_stays_inside_the_joint_range(robot, rb, k):
    """Each joint's whole plateau reference stays ≥ 0.05 rad inside its position limits."""
    ref, centres = joint_reference(robot, rb, k, default_pose(robot), SweepDesign(), 1e-3)
    assert ref.q.min() >= robot.lower[k] + 0.05 - 1e-9
    assert ref.q.max() <= robot.upper[k] - 0.05 + 1e-9
