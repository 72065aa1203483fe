"""The torque reading's white noise is averaged out of the bounded demand (bcfe_tools/bounds/noise.py)."""
import numpy as np
import pytest

from bcfe_tools.bounds.demand import controller_bound, joint_demand
from bcfe_tools.bounds.fit import achieved_coverage, fit_velocity_bound
from bcfe_tools.bounds.noise import NOISE_WINDOW_S, contiguous_runs, local_mean, white_rms
from bcfe_tools.bounds.residuals import JointResiduals
from bcfe_tools.friction import StaticParams

RATE = 4000.0  # [Hz], the simulated Indy7's log rate


def test_local_mean_divides_white_noise_and_keeps_a_slow_signal():
    rng = np.random.default_rng(1)
    n = 40000
    t = np.arange(n) / RATE
    slow = 0.5 * np.sin(2 * np.pi * 0.8 * t)  # a ripple-like error, period 1.25 s
    x = slow + rng.normal(0.0, 1.5, n)
    m = local_mean(x, t, np.zeros(n, int), NOISE_WINDOW_S)
    k = 2 * round(0.5 * NOISE_WINDOW_S * RATE) + 1  # samples in the window
    assert np.std(m - slow) == pytest.approx(1.5 / np.sqrt(k), rel=0.05)
    assert white_rms(x, t, np.zeros(n, int)) == pytest.approx(1.5, rel=0.02)
    np.testing.assert_allclose(local_mean(slow, t, np.zeros(n, int)), slow, atol=2e-3)
    np.testing.assert_array_equal(local_mean(x, t, np.zeros(n, int), 0.0), x)


def test_local_mean_never_mixes_plateaus_or_crosses_a_gap():
    t = np.concatenate([np.arange(100), np.arange(100) + 200.0]) / RATE  # a gap of 100 samples
    plateau = np.repeat([0, 1, 1, 1], 50)  # a new plateau at sample 50
    x = np.repeat([1.0, 5.0, 5.0, 5.0], 50)
    x[100:] += 10.0  # after the gap
    np.testing.assert_array_equal(local_mean(x, t, plateau, NOISE_WINDOW_S), x)
    assert sorted(contiguous_runs(t, plateau)) == [(0, 50), (50, 100), (100, 200)]


def test_the_reading_noise_does_not_set_the_bound():
    """A sweep whose residual is a slow true error (≤ 0.5 N m) plus white reading noise of
    σ 1.5 N m at 4 kHz: the bound fitted to the local means is lower than the one fitted to the
    raw samples and still covers the true demand (noise-free) at ≥ 99 %."""
    rng = np.random.default_rng(2)
    p = StaticParams(12.0, 60.0, 0.5)
    parts = []
    for k, v in enumerate(np.geomspace(0.05, 1.0, 8)):
        n = 8000
        t = k * 10.0 + np.arange(n) / RATE
        dq = np.full(n, v)
        true_err = 0.5 * np.sin(2 * np.pi * 0.5 * t + k)
        parts.append((t, dq, p.steady_state(dq) + true_err, true_err, np.full(n, k)))
    t, dq, f_true, err, pl = (np.concatenate(x) for x in zip(*parts))
    f = f_true + rng.normal(0.0, 1.5, len(t))
    res = JointResiduals("j", t, dq, f - p.steady_state(dq), pl, f, None)
    raw = fit_velocity_bound(joint_demand(res, p, "x", noise_window=0.0).steady)
    jd = joint_demand(res, p, "x")
    vb = fit_velocity_bound(jd.steady)
    assert jd.noise_rms == pytest.approx(1.5, rel=0.02)
    assert vb.table.evaluate(0.3) < 0.6 * raw.table.evaluate(0.3)
    table = controller_bound(vb.table, p, None, vb.margin)
    assert achieved_coverage(table, np.abs(dq), np.abs(err)) >= 0.99
