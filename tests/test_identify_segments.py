"""Plateau and presliding detection from signals alone."""
from __future__ import annotations

import numpy as np

from bcfe_tools.identify.design import SweepDesign, plateau_reference
from bcfe_tools.identify.samples import filtered_ddq
from bcfe_tools.identify.segments import find_plateaus, find_presliding


def test_plateaus_of_a_known_profile_are_found():
    """Every plateau of a noisy designed profile is found once, at its speed within 1 %."""
    dt = 1e-3
    ref = plateau_reference(SweepDesign(n_speeds=6, v_max_frac=0.8), 2.0, dt)
    rng = np.random.default_rng(0)
    t = np.arange(ref.q.size) * dt
    dq = ref.dq + rng.normal(0, 2e-4, t.size)
    found = find_plateaus(t, ref.q, dq)
    assert len(found) == 18  # 6 speeds × (half, full, half)
    speeds = np.sort(np.unique(np.round(np.abs([p.velocity for p in found]), 4)))
    want = SweepDesign(n_speeds=6, v_max_frac=0.8).speeds(2.0)
    assert np.allclose(speeds, want, rtol=0.01)
    assert all(p.start <= p.steady < p.stop for p in found)


def test_slow_drift_is_not_a_plateau():
    """A motion accelerating steadily at 1 rad/s² (0.05 to 2 rad/s) yields no plateau."""
    t = np.arange(1950) * 1e-3
    dq = 0.05 + 1.0 * t
    assert find_plateaus(t, np.cumsum(dq) * 1e-3, dq) == []


def test_presliding_ramp_is_found_and_holding_is_not():
    """A torque ramp while still is a presliding segment; constant holding torque is not."""
    dt = 1e-3
    t = np.arange(12000) * dt
    f = np.where(t < 4, 0.5, np.interp(t, [4, 5.5, 7, 8.5, 10, 12], [0, 8, 0, -8, 0, 0]))
    dq = np.zeros_like(t)
    segs = find_presliding(t, dq, f, breakaway=10.0)
    assert len(segs) == 1
    assert 3.5 <= t[segs[0].start] <= 4.3 and 9.7 <= t[segs[0].stop - 1] <= 10.6


def test_filtered_ddq_differentiates():
    """q̈ from q̇ = sin(3t) matches 3 cos(3t) within 1e-3 inside and 2e-3 at the ends."""
    t = np.arange(2000) * 1e-3
    err = np.abs(filtered_ddq(t, np.sin(3 * t)) - 3 * np.cos(3 * t))
    assert np.max(err[20:-20]) < 1e-3 and np.max(err) < 2e-3
