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


@pytest.mark.parametrize("k", [1, 3])
def test_warmup_runs_the_series_cold_and_hot_inside_the_range(robot, rb, k):
    """--warmup: the plateau series twice with a fast oscillation (peak 0.8 × the velocity
    limit, whole periods, ≥ the asked duration) between them, all inside the joint range."""
    import numpy as np

    cold, _ = joint_reference(robot, rb, k, default_pose(robot), SweepDesign(), 1e-3)
    hot, _ = joint_reference(robot, rb, k, default_pose(robot), SweepDesign(warmup=30.0), 1e-3)
    assert np.count_nonzero(hot.level >= 0) == 2 * np.count_nonzero(cold.level >= 0)
    assert hot.q.shape[0] >= cold.q.shape[0] * 2 + 30_000 - 10
    assert hot.q.min() >= robot.lower[k] + 0.05 - 1e-9 and hot.q.max() <= robot.upper[k] - 0.05 + 1e-9
    extra = np.abs(hot.dq[hot.level < 0]).max()
    assert abs(extra - 0.8 * robot.velocity_limit[k]) < 0.01 * robot.velocity_limit[k]
