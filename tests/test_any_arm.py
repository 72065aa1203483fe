"""Any arm: init-robot's files, the gravity-chosen sweep pose, sweeps that do not
settle, plant-demo on a 7-joint arm, and the UR5 end to end (identify on two joints with few
speeds → fit-bound → run exp1 and exp2 shortened). Failures 4–7 of the issue as tests."""
from __future__ import annotations

import json
import tomllib

import numpy as np
import pytest

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app
from bcfe_tools.config import load_config
from bcfe_tools.dynamics import RigidBody
from bcfe_tools.identify.design import SweepDesign, plateau_reference
from bcfe_tools.identify.sweep import sweep_pose, unsettled_levels
from bcfe_tools.plant import load_profile
from bcfe_tools.robot import load_robot


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_init_robot_writes_loadable_files_with_model_gains(tmp_path, name):
    """Failure 4: init-robot writes a plant profile and a config for any arm; the config's
    NRIC loop passes the sampled-loop check with margin (≤ generic_ratio(4 kHz) = 0.2 at the
    lightest of 64 poses and at the scenario start), Kp² > 2 KI, and the bundled copies are
    these files."""
    from bcfe_tools.arm_defaults import generic_ratio

    RATIO = generic_ratio(4000.0)
    assert RATIO == pytest.approx(0.2)

    assert run_guarded(app, ["init-robot", name, "--out", str(tmp_path)]) == 0
    robot = load_robot(name)
    prof = load_profile(tmp_path / "plant.toml")
    cfg = load_config(tmp_path / "bcfe.toml")
    assert prof.joint_names == robot.joint_names == cfg.joint_names
    assert prof.sensors.encoder_counts == 65536 * 100  # the URDFs state no reduction above 1
    kp, ki = np.asarray(cfg.nric.Kp), np.asarray(cfg.nric.KI)
    assert np.all(kp ** 2 > 2 * ki)
    kc = np.asarray(cfg.nric.K) + 1 / np.asarray(cfg.nric.gamma) ** 2
    rb = RigidBody(robot)
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.uniform(np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi))
        m_eff = 1 / np.diag(np.linalg.inv(rb.mass_matrix(q)))
        assert np.all(kc / cfg.control_rate_hz / m_eff <= RATIO * 1.05)
    bundled = tomllib.loads((tmp_path / "bcfe.toml").read_text())
    from bcfe_tools.paths import data_dir

    assert bundled == tomllib.loads((data_dir() / "configs" / f"{name}_default.toml").read_text())
    assert tomllib.loads((tmp_path / "plant.toml").read_text()) == tomllib.loads(
        (data_dir() / "plants" / f"{name}_default.toml").read_text())
    assert run_guarded(app, ["init-robot", name, "--out", str(tmp_path)]) == 2  # no silent overwrite


@pytest.mark.parametrize("rate", [1000.0, 4000.0])
def test_init_robot_gains_for_a_rate_come_from_control_checks(tmp_path, rate):
    """init-robot --rate: K, γ are control.checks.default_nric_gains at that rate (the limit
    gains_for_rate enforces, at the generic sampling ratio: 0.5 at 1 kHz, 0.2 at 4 kHz), the plant steps at 1/rate, and the
    Panda's controller resets at the Exp1 start pose without a sampled-loop warning."""
    import warnings

    from bcfe_tools.control import BoundedNric
    from bcfe_tools.control.checks import default_nric_gains, gains_for_rate
    from bcfe_tools.arm_defaults import effective_inertia, generic_ratio

    RATIO = generic_ratio(rate)
    assert RATIO == pytest.approx({1000.0: 0.5, 4000.0: 0.2}[rate])
    from bcfe_tools.scenarios.registry import build_scenario

    assert run_guarded(app, ["init-robot", "panda", "--rate", str(rate), "--out", str(tmp_path)]) == 0
    cfg, robot = load_config(tmp_path / "bcfe.toml"), load_robot("panda")
    assert cfg.control_rate_hz == rate and load_profile(tmp_path / "plant.toml").dt == pytest.approx(1 / rate)
    m_eff = effective_inertia(robot)
    K, gamma = default_nric_gains(m_eff, rate, ratio=RATIO)
    np.testing.assert_allclose(cfg.nric.K, K, rtol=1e-5)
    np.testing.assert_allclose(cfg.nric.gamma, gamma, rtol=1e-5)
    np.testing.assert_allclose(gains_for_rate(cfg.nric.K, cfg.nric.gamma, m_eff, rate, ratio=RATIO), cfg.nric.K,
                               rtol=1e-5)
    ctrl = BoundedNric(robot, cfg, space="task")
    q0 = build_scenario("exp1", robot).q0
    assert ctrl.sampling_ratio(q0).max() <= RATIO
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ctrl.reset(q0, np.zeros(robot.n))


def test_generic_bandwidth_is_the_indy7_vendor_gains_geometric_mean():
    """BANDWIDTH (the generic NRIC gains' (K + 1/γ²)/m_eff at the lightest pose) is the
    geometric mean over joints of the bundled Indy7 config's at each joint's lightest pose (the
    real robot's 4 kHz gains), as a sampling ratio at 4 kHz to the one digit it is written with."""
    from bcfe_tools.config import default_config
    from bcfe_tools.control.checks import smallest_effective_inertia
    from bcfe_tools.arm_defaults import BANDWIDTH

    RATIO = BANDWIDTH / 4000.0

    robot, cfg = load_robot("indy7"), default_config("indy7")
    m_eff = smallest_effective_inertia(RigidBody(robot), robot.lower, robot.upper)
    kc = np.asarray(cfg.nric.K) + 1 / np.asarray(cfg.nric.gamma) ** 2
    ratio = kc / cfg.control_rate_hz / m_eff
    assert ratio.max() < 0.5  # the vendor gains sit below the old generic 0.5 on every joint
    assert float(np.exp(np.mean(np.log(ratio)))) == pytest.approx(RATIO, abs=0.01)


def test_every_plant_key_is_documented():
    """Every key init-robot writes is in docs/plant.md."""
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[1] / "docs" / "plant.md").read_text()
    prof = tomllib.loads((Path(__file__).resolve().parents[1] / "data" / "plants" / "ur5_default.toml").read_text())
    keys = set(prof) | {k for t in ("effects", "sensors", "thermal", "plate") for k in prof[t]} | set(
        next(iter(prof["joints"].values())))
    missing = [k for k in keys - {"joints", "effects", "sensors", "thermal", "plate"} if f"`{k}`" not in doc]
    assert not missing


def test_sweep_pose_from_gravity_on_the_ur5():
    """Failure 5: q = 0 holds the UR5's upper arm horizontal (59 N m on the shoulder); the
    chosen pose brings the shoulder's gravity torque at the sweep centre below 5 % of that,
    and keeps q = 0 for the joints already upright there (the first joint, the Indy7's)."""
    robot = load_robot("ur5")
    rb = RigidBody(robot)
    k = robot.joint_index("shoulder_lift_joint")
    q0 = np.zeros(robot.n)
    q = sweep_pose(robot, rb, k)
    assert abs(rb.gravity(q0)[k]) > 50
    assert abs(rb.gravity(q)[k]) < 0.05 * abs(rb.gravity(q0)[k])
    assert np.all(q >= robot.lower) and np.all(q <= robot.upper)
    np.testing.assert_array_equal(sweep_pose(robot, rb, 0), q0)
    indy = load_robot("indy7")
    irb = RigidBody(indy)
    for j in range(indy.n):
        np.testing.assert_array_equal(sweep_pose(indy, irb, j), np.zeros(indy.n))


def test_plateaus_that_do_not_settle_are_found():
    """Failure 6: a plateau measured beyond the velocity limit, or far off a fast reference, is
    reported; slow stick-slip plateaus are left to the plateau detector."""
    ref = plateau_reference(SweepDesign(n_speeds=4), 3.15, 0.001)
    assert unsettled_levels(ref, ref.dq.copy(), 3.15) == []
    racing = ref.dq * 3.5  # a wound-up loop
    bad = unsettled_levels(ref, racing, 3.15)
    assert bad and max(bad) == pytest.approx(np.abs(ref.dq).max())
    slow = ref.dq.copy()
    slow[np.abs(ref.dq) < 0.01] = 0.0  # stuck at the slowest speed
    assert unsettled_levels(ref, slow, 3.15) == []


def test_speeds_4_on_the_ur5_never_fits_plateaus_beyond_the_limit(tmp_path):
    """Failure 6 end to end: `--speeds 4` either fits plateaus all within the velocity limit or
    refuses the joint with one line (exit 2) — never fits 8–10 rad/s "plateaus" with exit 0."""
    out = tmp_path / "id"
    code = run_guarded(app, ["identify", "--robot", "ur5", "--joints", "wrist_1_joint", "--speeds", "4",
                             "--centres", "1", "--plateau-s", "0.6", "--out", str(out)])
    if code == 0:
        doc = json.loads((out / "identification.json").read_text())
        j = doc["joints"]["wrist_1_joint"]
        speeds = [abs(p["velocity"]) for p in j.get("plateaus", [])] if "plateaus" in j else []
        assert all(v <= 3.2 * 1.05 for v in speeds)
        assert doc["sweep"]["wrist_1_joint"]["unsettled_speeds"] == []
    else:
        assert code == 2 and not out.exists()


def test_plant_demo_starts_a_7_joint_arm_inside_its_limits():
    """Failure 5: the Panda's demo sine stays 0.1 rad inside every joint range."""
    from bcfe_tools.plant.demo import run_demo
    from bcfe_tools.arm_defaults import profile_for

    robot = load_robot("panda")
    run = run_demo(robot, load_profile(profile_for("panda", None)), seconds=0.2)
    assert np.all(run.q_ref >= robot.lower + 0.1 - 1e-9) and np.all(run.q_ref <= robot.upper - 0.1 + 1e-9)


def test_run_on_a_small_urdf_is_one_line(tmp_path, capsys):
    """Failure 7: `bcfe run` with a config for an arm the scenarios cannot drive is one error line."""
    from tests.test_robot_urdf import _urdf

    p = tmp_path / "arm.urdf"
    p.write_text(_urdf())
    assert run_guarded(app, ["init-robot", str(p), "--out", str(tmp_path / "cfg")]) == 0
    code = run_guarded(app, ["run", "--config", str(tmp_path / "cfg"), "--scenario", "exp1", "--duration", "0.1",
                             "--out", str(tmp_path / "run")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "at least 6 joints" in err and "Traceback" not in err


def test_tcp_is_carried_from_init_robot_through_fit_bound_to_run(tmp_path, capsys, monkeypatch):
    """`init-robot --tcp` writes the frame into bcfe.toml, a config derived from it keeps it,
    `run` places and measures at it (`--tcp` overrides), and an unknown frame is one line."""
    from bcfe_tools.config import save_config
    from bcfe_tools.scenarios.plan import plan_runs
    from bcfe_tools.scenarios.runner import prepare

    monkeypatch.setenv("BCFE_RUNS", str(tmp_path / "runs"))
    assert run_guarded(app, ["init-robot", "panda", "--tcp", "panda_hand", "--out", str(tmp_path / "c")]) == 0
    cfg = load_config(tmp_path / "c" / "bcfe.toml")
    assert cfg.tcp == "panda_hand"
    save_config(cfg.replace(provenance={"note": "as fit-bound writes it"}), tmp_path / "fb.toml")
    assert load_config(tmp_path / "fb.toml").tcp == "panda_hand"
    runs = plan_runs("exp1", "nric")
    a = prepare(runs, config=tmp_path / "fb.toml", out=tmp_path / "r1")
    b = prepare(runs, config=tmp_path / "fb.toml", out=tmp_path / "r2", tcp="panda_hand_tcp")
    assert (a.ctx.tcp, b.ctx.tcp) == ("panda_hand", "panda_hand_tcp")
    # panda_hand_tcp is 103.4 mm beyond panda_hand: another start pose for the path
    assert not np.allclose(a.scenarios["exp1"].q0, b.scenarios["exp1"].q0, atol=1e-3)
    code = run_guarded(app, ["run", "--config", str(tmp_path / "fb.toml"), "--tcp", "flange", "--scenario", "exp1",
                             "--duration", "0.1", "--out", str(tmp_path / "r3")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "'flange' is no link or site" in err and "\n" not in err and "Traceback" not in err
    assert not (tmp_path / "r3").exists()


@pytest.mark.slow
def test_ur5_end_to_end(tmp_path):
    """identify (two joints, few speeds) → fit-bound (no --gains) → run exp1 and exp2 shortened
    on the UR5 from example-robot-data, with no hand-written file; the fitted Coulomb levels
    are within 10 % of the generic profile's truth and the fitted bound tracks within 1.5× of
    nric (α = 15 is checked on the full chain, docs/robots.md)."""
    ident, fb, gen = tmp_path / "id", tmp_path / "fb", tmp_path / "gen"
    # init-robot's files at 1 kHz (the bundled ones are 4 kHz) keep this test short
    assert run_guarded(app, ["init-robot", "ur5", "--rate", "1000", "--out", str(gen)]) == 0
    assert run_guarded(app, ["identify", "--robot", "ur5", "--joints", "shoulder_pan_joint,wrist_1_joint",
                             "--plant", str(gen / "plant.toml"),
                             "--speeds", "6", "--plateau-s", "0.6", "--centres", "1", "--out", str(ident)]) == 0
    doc = json.loads((ident / "identification.json").read_text())
    truth = load_profile("ur5_default").joints
    for j in ("shoulder_pan_joint", "wrist_1_joint"):
        assert doc["joints"][j]["lugre"]["Fc"] == pytest.approx(truth[j].Fc, rel=0.1)
    assert run_guarded(app, ["fit-bound", str(ident), "--gains", str(gen / "bcfe.toml"), "--out", str(fb),
                             "--no-plots"]) == 0
    for sc in ("exp1", "exp2"):
        out = tmp_path / sc
        assert run_guarded(app, ["run", "--config", str(fb), "--profile", str(gen / "plant.toml"), "--scenario", sc,
                                 "--duration", "3", "--no-traces", "--out", str(out)]) == 0
        runs = {r["run"]: r for r in json.loads((out / "metrics.json").read_text())["runs"]}
        if sc == "exp1":  # two joints identified: the fitted bound (and nric) carry the others' friction
            assert runs["bounded-fitted"]["rms_position_error_m"] <= 1.5 * runs["nric"]["rms_position_error_m"]
            assert runs["nric"]["rms_position_error_m"] < 0.25 * runs["none"]["rms_position_error_m"]


@pytest.mark.slow
def test_panda_end_to_end(tmp_path):
    """The 7-joint Panda: identify (two joints, few speeds) → fit-bound → run exp1 and exp2
    shortened, in task space with the null-space posture task: no controller fault, exp1 within 10 mm, exp2 reaches the plate."""
    ident, fb, gen = tmp_path / "id", tmp_path / "fb", tmp_path / "gen"
    assert run_guarded(app, ["init-robot", "panda", "--rate", "1000", "--out", str(gen)]) == 0  # short: 1 kHz
    assert run_guarded(app, ["identify", "--robot", "panda", "--joints", "panda_joint1,panda_joint7",
                             "--plant", str(gen / "plant.toml"),
                             "--speeds", "6", "--plateau-s", "0.6", "--centres", "1", "--out", str(ident)]) == 0
    assert run_guarded(app, ["fit-bound", str(ident), "--gains", str(gen / "bcfe.toml"), "--out", str(fb),
                             "--no-plots"]) == 0
    for sc in ("exp1", "exp2"):
        out = tmp_path / sc
        # exp2 at the earlier, twice as fast path (--speed 0.06 m/s) so that 3 s reach the plate
        speed = ["--speed", "0.06"] if sc == "exp2" else []
        assert run_guarded(app, ["run", "--config", str(fb), "--profile", str(gen / "plant.toml"), "--scenario", sc,
                                 "--duration", "3", "--no-traces", "--mode", "nric", *speed, "--out", str(out)]) == 0
        doc = json.loads((out / "metrics.json").read_text())
        (run,) = [r for r in doc["runs"] if r["run"] == "nric"]
        assert run["fault_ticks"] == 0
        if sc == "exp1":  # 2 of 7 joints identified: nric carries the others' friction
            assert run["rms_position_error_m"] < 0.010
        else:  # the path runs into the plate within the 3 s
            assert run["peak_plate_force_n"] > 10.0


def _erd(rel: str):
    from bcfe_tools.robots.catalog import example_robot_data_dir

    return example_robot_data_dir() / rel


@pytest.mark.slow
@pytest.mark.parametrize("arm", ["kinova", "baxter-left"])
def test_collada_arms_end_to_end(tmp_path, arm):
    """The Kinova Jaco (Collada meshes replaced by boxes) and Baxter's left arm (`--arm left`,
    the other arm and the head locked): init-robot → identify (one wrist joint, few speeds) →
    fit-bound → run exp1 and exp2 shortened, each exit 0. The fitted Coulomb level is within
    10 % of the generic profile's; exp1: no controller fault and nric below half of no
    compensation; exp2 (twice as fast, 3–4 s) reaches the plate."""
    model, opts, joint, exp2_s = {
        "kinova": (_erd("kinova_description/robots/kinova.urdf"), [], "j2s6s200_joint_6", "3"),
        "baxter-left": (_erd("baxter_description/urdf/baxter.urdf"), ["--arm", "left"], "left_w2", "4"),
    }[arm]
    ident, fb, gen = tmp_path / "id", tmp_path / "fb", tmp_path / "gen"
    assert run_guarded(app, ["init-robot", str(model), *opts, "--rate", "1000", "--out", str(gen)]) == 0
    robot_file = (gen / "baxter_left.urdf" if opts else model).resolve()
    assert tomllib.loads((gen / "bcfe.toml").read_text())["robot"] == str(robot_file)
    assert run_guarded(app, ["identify", "--robot", str(robot_file), "--joints", joint,
                             "--plant", str(gen / "plant.toml"), "--speeds", "6", "--plateau-s", "0.6",
                             "--centres", "1", "--out", str(ident)]) == 0
    doc = json.loads((ident / "identification.json").read_text())
    truth = load_profile(gen / "plant.toml").joints[joint]
    assert doc["joints"][joint]["lugre"]["Fc"] == pytest.approx(truth.Fc, rel=0.1)
    assert run_guarded(app, ["fit-bound", str(ident), "--gains", str(gen / "bcfe.toml"), "--out", str(fb),
                             "--no-plots"]) == 0
    out = tmp_path / "exp1"
    assert run_guarded(app, ["run", "--config", str(fb), "--profile", str(gen / "plant.toml"), "--scenario", "exp1",
                             "--duration", "3", "--no-traces", "--out", str(out)]) == 0
    runs = {r["run"]: r for r in json.loads((out / "metrics.json").read_text())["runs"]}
    assert all(r["fault_ticks"] == 0 for r in runs.values())
    assert runs["nric"]["rms_position_error_m"] < 0.5 * runs["none"]["rms_position_error_m"]
    out = tmp_path / "exp2"
    assert run_guarded(app, ["run", "--config", str(fb), "--profile", str(gen / "plant.toml"), "--scenario", "exp2",
                             "--duration", exp2_s, "--speed", "0.06", "--mode", "nric", "--no-traces",
                             "--out", str(out)]) == 0
    (run,) = json.loads((out / "metrics.json").read_text())["runs"]
    assert run["fault_ticks"] == 0 and run["peak_plate_force_n"] > 10.0


def test_constant_bound_weights_are_sized_to_the_arm():
    """Failure 4: --weights defaults to one value per joint of the arm (the paper's on the Indy7)."""
    from bcfe_tools.arm_defaults import default_weights

    assert default_weights(load_robot("indy7")) == (1.0, 1.0, 1.0, 0.5, 0.5, 0.5)
    assert default_weights(load_robot("ur5")) == (1.0, 1.0, 1.0, 0.5, 0.5, 0.5)
    assert default_weights(load_robot("panda")) == (1.0, 1.0, 1.0, 1.0, 0.5, 0.5, 0.5)


def test_null_space_task_leaves_the_task_acceleration_alone():
    """The posture term q̈_null = (I − J̄ J) y (Khatib 1987) has J q̈_null = 0 and, with y a
    pure self-motion, passes it through: checked against numpy on the Panda."""
    from bcfe_tools.control import _kernels as K

    robot = load_robot("panda")
    rb = RigidBody(robot)
    rng = np.random.default_rng(5)
    q = rng.uniform(robot.lower + 0.3, robot.upper - 0.3)
    dq = rng.normal(size=7) * 0.1
    qpost = q + rng.normal(size=7) * 0.2
    P = np.zeros((K.N_P_ROWS, 7))
    P[K.P_JOINT_KP], P[K.P_JOINT_KV] = 49.0, 9.8
    M, J = rb.mass_matrix(q), rb.tcp_jacobian(q)
    out = np.zeros(7)
    K.null_space_qdd(M, J, q, dq, qpost, P, out)
    y = -49.0 * (q - qpost) - 9.8 * dq
    Minv = np.linalg.inv(M)
    Jbar = Minv @ J.T @ np.linalg.inv(J @ Minv @ J.T)
    np.testing.assert_allclose(out, (np.eye(7) - Jbar @ J) @ y, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(J @ out, 0.0, atol=1e-9)
