"""Scenario definitions, metrics and the run plan (no closed loop: fast)."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bcfe_tools.errors import RunError
from bcfe_tools.scenarios import metrics as mt
from bcfe_tools.scenarios.ik import solve_ik
from bcfe_tools.scenarios.path import rectangle
from bcfe_tools.scenarios.plan import plan_runs
from bcfe_tools.scenarios.report import expectations
from bcfe_tools.scenarios import SCENARIOS, build_scenario
from bcfe_tools.scenarios.rectangle import tool_lowest_point


@pytest.fixture(scope="module")
def body(rb):
    return rb


def test_rectangle_has_the_papers_size():
    """The path's corners span 0.24 m horizontally and 0.18 m vertically and close on the start."""
    path = rectangle(np.array([0.5, -0.12, 0.5]))
    c = path.corners
    np.testing.assert_allclose(np.ptp(c[:, 1]), 0.24)
    np.testing.assert_allclose(np.ptp(c[:, 2]), 0.18)
    np.testing.assert_allclose(np.ptp(c[:, 0]), 0.0)
    np.testing.assert_allclose(c[0], c[-1])


def test_path_velocity_is_the_derivative_of_position():
    """Sampled velocity and acceleration match central differences of position and velocity."""
    path = rectangle(np.array([0.5, -0.12, 0.5]), speed=0.06)
    h = 1e-5
    for t in np.linspace(0.3, path.t_end + 0.2, 57):
        s = path.sample(t)
        np.testing.assert_allclose(s.v, (path.sample(t + h).p - path.sample(t - h).p) / (2 * h), atol=1e-6)
        np.testing.assert_allclose(s.a, (path.sample(t + h).v - path.sample(t - h).v) / (2 * h), atol=1e-4)


def test_grid_sampling_matches_pointwise_sampling():
    """The vectorised sample_grid gives the same p, v, a as sample at every time."""
    path = rectangle(np.array([0.5, -0.12, 0.5]))
    t = np.concatenate([np.linspace(-0.1, path.t_end + 0.3, 997), path.edge_times()])
    g = path.sample_grid(t)
    for k, tk in enumerate(t):
        s = path.sample(tk)
        np.testing.assert_allclose(np.r_[g.p[k], g.v[k], g.a[k]], np.r_[s.p, s.v, s.a], atol=1e-12)


def test_path_is_at_rest_at_every_corner():
    """The minimum-jerk timing stops the TCP (zero velocity and acceleration) at each corner."""
    path = rectangle(np.array([0.5, -0.12, 0.5]))
    for k, t in enumerate(path.edge_times()):
        s = path.sample(t)
        np.testing.assert_allclose(s.p, path.corners[k], atol=1e-12)
        np.testing.assert_allclose(np.r_[s.v, s.a], 0.0, atol=1e-12)


def test_start_configuration_reaches_the_first_corner(robot, body):
    """The scenario's q0 puts the TCP at the first corner with the held rotation, away from limits."""
    sc = build_scenario("exp1", robot)
    p, R = body.tcp_pose(sc.q0)
    np.testing.assert_allclose(p, sc.path.corners[0], atol=1e-7)
    np.testing.assert_allclose(R, sc.R, atol=1e-7)
    assert sc.start.limit_margin > 0.3 and sc.start.min_singular > 0.1


@pytest.mark.parametrize("speed,lo,hi", [(None, 0.14, 0.165), (0.06, 0.28, 0.33)])
def test_joint_speeds_are_the_papers_regime_by_default(robot, body, speed, lo, hi):
    """Following the rectangle by IK, the fastest joint peaks at about 0.15 rad/s by default
    (the paper's regime) and at about twice that with --speed 0.06."""
    sc = build_scenario("exp1", robot, **({} if speed is None else {"speed": speed}))
    t = np.linspace(0.0, sc.path.t_end, 1500)
    q, qs = sc.q0, []
    for p in sc.path.sample_many(t):
        q = solve_ik(body, p, sc.R, q).q
        qs.append(q)
    peak = np.abs(np.gradient(np.array(qs), t, axis=0)).max()
    assert lo <= peak <= hi


def test_exp2_plate_top_is_the_intrusion_above_the_tools_lowest_point(robot, body):
    """At the lower corner the tool's lowest point lies the plate intrusion below the plate's top."""
    sc = build_scenario("exp2", robot, plate_intrusion=0.012)
    q = solve_ik(body, sc.path.corners[1], sc.R, sc.q0).q
    assert sc.plate.top()[2] - tool_lowest_point(robot, q) == pytest.approx(0.012, abs=1e-6)
    assert sc.plate.top()[2] < sc.path.corners[1, 2] < sc.path.corners[0, 2]
    assert sc.push.t_start > sc.path.t_end and sc.duration > sc.push.t_release


def test_unknown_scenario_is_a_run_error(robot):
    """An unknown scenario name raises RunError naming the choices."""
    with pytest.raises(RunError, match=", ".join(SCENARIOS)):
        build_scenario("exp3", robot)


@settings(max_examples=30, deadline=None)
@given(st.floats(-3.0, 3.0), st.floats(-1.0, 1.0), st.floats(-1.0, 1.0), st.floats(-1.0, 1.0))
def test_orientation_error_recovers_the_rotation_angle(angle, ax, ay, az):
    """The orientation error equals the angle of a known relative rotation."""
    import pinocchio as pin

    axis = np.array([ax, ay, az])
    if np.linalg.norm(axis) < 1e-3:
        axis = np.array([0.0, 0.0, 1.0])
    axis /= np.linalg.norm(axis)
    R0 = pin.exp3(np.array([0.3, -0.2, 0.1]))
    R1 = R0 @ pin.exp3(angle * axis)
    err = mt.orientation_error(R1[None], R0[None])[0]
    assert err == pytest.approx(abs(angle), abs=1e-9)


def test_plate_mean_is_over_contact_time_only():
    """The mean plate force averages the samples in contact, not the whole run."""
    f = np.zeros(1000)
    f[100:200] = 20.0
    f[150] = 50.0
    pm = mt.plate_metrics(f, 1e-3)
    assert pm.peak_plate_force_n == 50.0
    assert pm.mean_plate_force_n == pytest.approx((99 * 20 + 50) / 100)
    assert pm.contact_time_s == pytest.approx(0.1)


def test_push_metrics_on_a_known_response():
    """A 10 mm excursion that decays to 1 mm gives displacement 10 mm and the right return time."""
    t = np.arange(0, 10, 1e-3)
    x = np.where((t > 2) & (t <= 4), 0.01 * np.minimum(1, (t - 2) / 0.1), 0.0)
    after = t > 4
    x[after] = 0.01 * np.exp(-(t[after] - 4) / 0.5)
    p = np.c_[x, np.zeros_like(t), np.zeros_like(t)]
    pm = mt.push_metrics(t, p, np.zeros_like(p), 2.0, 4.0)
    assert pm.push_displacement_m == pytest.approx(0.01, rel=1e-3)
    assert pm.return_time_s == pytest.approx(0.5 * np.log(5), abs=2e-3)


def test_push_that_never_returns_has_no_return_time():
    """A TCP that stays 5 mm away after release has return_time None."""
    t = np.arange(0, 6, 1e-3)
    p = np.c_[np.where(t > 2, 0.005, 0.0), np.zeros_like(t), np.zeros_like(t)]
    assert mt.push_metrics(t, p, np.zeros_like(p), 2.0, 4.0).return_time_s is None


def test_default_plan_matches_the_issue():
    """With no options: Exp1 has 8 runs, Exp2 has 3, each scenario one ideal motion."""
    runs = plan_runs()
    labels = {s: [r.label for r in runs if r.scenario == s] for s in ("exp1", "exp2")}
    assert labels["exp1"] == ["ideal", "none", "ff", "bounded-a5", "bounded-a10", "bounded-a15",
                              "bounded-a30", "bounded-fitted", "nric"]
    assert labels["exp2"] == ["ideal", "bounded-a15", "bounded-fitted", "nric"]


def test_alpha_option_selects_constant_bounds():
    """--alpha 7 --alpha 12 on exp1 runs exactly those two bounded runs besides the ideal."""
    runs = plan_runs("exp1", None, [7.0, 12.0])
    assert [r.label for r in runs] == ["ideal", "bounded-a7", "bounded-a12"]


def test_mode_filter_drops_scenarios_without_that_mode():
    """--mode ff keeps Exp1's ff run and leaves Exp2 (which has none) out entirely."""
    with_ff = [n for n, sc in SCENARIOS.items() if any(r.mode == "ff" for r in sc.runs())]
    assert "exp2" not in with_ff
    assert [r.key for r in plan_runs("all", "ff")] == [f"{n}/{label}" for n in with_ff for label in ("ideal", "ff")]
    with pytest.raises(RunError, match="no such runs"):
        plan_runs("exp2", "none")


@pytest.mark.parametrize("args,match", [(("exp9", None, None), "--scenario"), (("all", "pid", None), "--mode"),
                                        (("all", "nric", [5.0]), "--alpha"), (("all", None, [-1.0]), "--alpha")])
def test_bad_plan_options_name_the_option(args, match):
    """Bad scenario, mode or alpha raise RunError naming the option."""
    with pytest.raises(RunError, match=match):
        plan_runs(*args)


def test_expectations_flag_a_failed_outcome():
    """A check fails when the measured numbers contradict the expectation (RMS rising with alpha)."""
    entries = [{"scenario": "exp1", "run": f"bounded-a{a:g}", "mode": "bounded", "alpha": a,
                "rms_position_error_m": v} for a, v in ((5.0, 1e-3), (10.0, 2e-3))]
    (check,) = [c for c in expectations(entries) if c.name == "exp1_rms_falls_with_alpha"]
    assert not check.holds


def test_contact_intervals_bridge_short_gaps():
    """Contact runs separated by less than the merge gap become one window; longer gaps do not."""
    t = np.arange(0, 1, 1e-3)
    mask = ((t > 0.1) & (t < 0.2)) | ((t > 0.21) & (t < 0.3)) | ((t > 0.6) & (t < 0.7))
    assert len(mt.intervals(mask, t)) == 3
    merged = mt.intervals(mask, t, merge_gap=0.05)
    assert len(merged) == 2 and merged[0][0] == pytest.approx(0.101) and merged[0][1] == pytest.approx(0.299)


def test_expectations_survive_a_zero_reference():
    """A zero nric error (e.g. a run too short to move) gives 'n/a' ratios, not a crash."""
    entries = [{"scenario": "exp1", "run": r, "mode": m, "alpha": a, "rms_position_error_m": 0.0}
               for r, m, a in (("bounded-a15", "bounded", 15.0), ("nric", "nric", None), ("none", "none", None))]
    checks = {c.name: c for c in expectations(entries)}
    assert "n/a" in checks["exp1_a15_vs_nric"].measured and checks["exp1_a15_vs_nric"].holds
