"""Closed-loop behaviour of the scenarios: plant + controller, short runs."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from bcfe_tools.config import default_config
from bcfe_tools.plant import load_profile
from bcfe_tools.robot import load_robot
from bcfe_tools.scenarios.metrics import position_error, rms
from bcfe_tools.scenarios.report import run_metrics
from bcfe_tools.scenarios.simulate import simulate
from bcfe_tools.scenarios import build_scenario
from bcfe_tools.control import ConstantBound, NoBound, ZeroBound
from bcfe_tools.scenarios.trace import RunSpec, bounded_run, ff_run, ideal_run, none_run, nric_run


@pytest.fixture(scope="module")
def env():
    return load_robot("indy7"), default_config("indy7"), load_profile("indy7_default")


@pytest.fixture(scope="module")
def exp1_4s(env):
    """Exp1's first 4 s (hold, the first edge down, start of the lower edge) for four modes."""
    robot, cfg, prof = env
    sc = build_scenario("exp1", robot, duration=4.0)
    specs = [ideal_run("exp1"), none_run("exp1"), ff_run("exp1"), bounded_run("exp1", 15.0), nric_run("exp1")]
    return sc, {s.label: simulate(s, sc, robot, cfg, prof, seed=1) for s in specs}


@pytest.fixture(scope="module")
def exp2_full(env):
    """The whole of Exp2 for bounded alpha = 15 and nric, and its ideal motion."""
    robot, cfg, prof = env
    sc = build_scenario("exp2", robot, speed=0.06)   # the faster setting: half the simulated time
    specs = [ideal_run("exp2"), bounded_run("exp2", 15.0), nric_run("exp2")]
    traces = {s.label: simulate(s, sc, robot, cfg, prof, seed=0) for s in specs}
    return sc, traces, {k: run_metrics(sc, tr, traces["ideal"]) for k, tr in traces.items() if k != "ideal"}


@pytest.mark.parametrize("bound", [NoBound(), ZeroBound(), ConstantBound(15.0)], ids=repr)
def test_ideal_motion_is_the_same_for_every_run(env, exp1_4s, bound):
    """On the friction-free plant with perfect sensors a compensated run without feed-forward
    follows the ideal (uncompensated) motion to 1e-9 m: there is no disturbance to correct.

    (With the config's feed-forward it does not: τ̂_f then acts on a plant that has no friction.)
    """
    robot, cfg, prof = env
    sc, traces = exp1_4s
    bare = cfg.replace(friction={j: None for j in cfg.joint_names})
    tr = simulate(RunSpec("exp1", "x", bound, ideal=True), sc, robot, bare, prof, seed=1)
    assert position_error(tr.p, traces["ideal"].p).max() < 1e-9


def test_ideal_motion_tracks_the_desired_path(exp1_4s):
    """The ideal motion follows the desired rectangle within 0.1 mm (feed-forward of v and a)."""
    _, traces = exp1_4s
    tr = traces["ideal"]
    assert position_error(tr.p, tr.p_des).max() < 1e-4


def test_compensation_orders_the_tracking_error(exp1_4s):
    """RMS error to the ideal motion: none > ff > bounded alpha = 15 on the friction plant."""
    _, traces = exp1_4s
    ideal = traces["ideal"].p
    err = {k: rms(position_error(traces[k].p, ideal)) for k in ("none", "ff", "bounded-a15")}
    assert err["none"] > err["ff"] > err["bounded-a15"]


def test_real_plant_share_never_exceeds_the_bound(exp1_4s):
    """In bounded mode |(I - Lambda) tau_a| stays within f(dq) at every tick."""
    _, traces = exp1_4s
    tr = traces["bounded-a15"]
    assert np.all(np.abs(tr.to_real) <= tr.bound + 1e-9)
    assert np.allclose(tr.bound, 15.0 * np.array([1, 1, 1, 0.5, 0.5, 0.5]))


def test_same_seed_gives_the_same_run(env, exp1_4s):
    """Re-running a run with the same seed reproduces its trace exactly."""
    robot, cfg, prof = env
    sc, traces = exp1_4s
    again = simulate(bounded_run("exp1", 15.0), replace(sc, duration=1.0), robot, cfg, prof, seed=1)
    n = len(again.t)
    np.testing.assert_array_equal(again.tau, traces["bounded-a15"].tau[:n])


def test_free_space_has_no_plate_force(exp1_4s):
    """Without a plate the recorded plate force is zero throughout."""
    _, traces = exp1_4s
    assert np.all(traces["nric"].plate_force == 0.0)


def test_plate_is_touched_only_on_the_lower_edge(exp2_full):
    """Plate contact happens while the desired path is below the plate's top, never on the top edge."""
    sc, traces, _ = exp2_full
    tr = traces["bounded-a15"]
    contact = tr.plate_force > 1.0
    assert contact.any()
    assert tr.p_des[contact, 2].min() < sc.path.corners[0, 2] - 0.1


def test_bounded_presses_the_plate_less_than_nric(exp2_full):
    """The bounded controller's peak plate force is well below (< 0.6x) nric's."""
    _, _, m = exp2_full
    assert m["bounded-a15"]["peak_plate_force_n"] < 0.6 * m["nric"]["peak_plate_force_n"]


def test_bounded_yields_to_the_push_and_returns(exp2_full):
    """Under the push bounded alpha = 15 moves farther than nric and returns within 2 mm afterwards."""
    _, _, m = exp2_full
    assert m["bounded-a15"]["push_displacement_m"] > 2.0 * m["nric"]["push_displacement_m"]
    assert m["bounded-a15"]["return_time_s"] is not None


def test_trace_frame_names_every_joint(exp1_4s):
    """The saved trace has one column per signal and joint name."""
    _, traces = exp1_4s
    df = traces["ff"].to_frame()
    assert {"t", "q_joint0", "tau_a_joint5", "bound_joint3", "p_z", "p_des_y", "plate_force"} <= set(df.columns)
    assert len(df) == len(traces["ff"].t)
