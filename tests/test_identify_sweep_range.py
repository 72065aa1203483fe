"""The sweep protocol never drives a joint into its end stop."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bcfe_tools.identify.design import MIN_SWEEP_SPAN, SPEED_CHANGE_TRAVEL, SweepDesign, centre_offsets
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


@settings(max_examples=300, deadline=None)
@given(lower=st.floats(-4.0, 0.0), width=st.floats(0.0, 8.0), at=st.floats(0.0, 1.0), centres=st.integers(1, 5))
def test_several_centres_never_cost_a_sweepable_joint_its_sweep(lower, width, at, centres):
    """Wherever a series about the pose alone fits, the centres' layout gives a span of at
    least MIN_SWEEP_SPAN too, and every centre's plateaus stay in the range (the UR3's elbow,
    range ±π at pose 0.78 rad, was refused: 3 centres left 0.22 rad of room at the last
    one, a negative span, and no fallback to the pose alone)."""
    upper = lower + width
    pose = lower + at * width
    design = SweepDesign(centres=centres)
    _, single = centre_offsets(design, lower, upper, pose, multi=False)
    offs, span = centre_offsets(design, lower, upper, pose, multi=True)
    if single >= MIN_SWEEP_SPAN:
        assert span >= MIN_SWEEP_SPAN
        assert np.all(pose + offs - span / 2 - SPEED_CHANGE_TRAVEL / 2 >= lower + 0.05 - 1e-9)
        assert np.all(pose + offs + span / 2 + SPEED_CHANGE_TRAVEL / 2 <= upper - 0.05 + 1e-9)


def test_the_ur3_elbow_range_sweeps_about_its_pose():
    """The instance: range [−π, π], pose 0.7796 rad, the default design."""
    offs, span = centre_offsets(SweepDesign(), -np.pi, np.pi, 0.7796, multi=True)
    assert span >= MIN_SWEEP_SPAN and offs.tolist() == [0.0]
