"""The exported C library against the numba tick it mirrors: compiled with the system C
compiler under -std=c99 -Wall -Wextra -pedantic -O2 -Werror and loaded by ctypes, it runs
shortened Exp1 and Exp2 on the MuJoCo plant in the loop (tests/export_lockstep.Lockstep: the
C torque drives the plant, the numba tick sees the same measurements), in task and joint
space, with every registered friction model, on the 6-joint Indy7 and UR5 and the 7-joint
Panda, with a NaN measurement injected; and its rigid-body terms against the numba ones and
pinocchio. Skipped, saying why, where no C compiler exists."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from bcfe_tools.config import TemperatureCoeffs, default_config
from bcfe_tools.control import BoundedNric, ConstantBound, JointTarget, TaskTarget
from bcfe_tools.control import _rigid
from bcfe_tools.control import plausibility as PL
from bcfe_tools.control.feedforward import DEFAULT_SIGN_WIDTH
from bcfe_tools.dynamics import RigidBody
from bcfe_tools.errors import ConfigError
from bcfe_tools.export.block import pack_block
from bcfe_tools.friction import MODELS
from bcfe_tools.friction.kernel import friction_ff
from bcfe_tools.plant import load_profile
from bcfe_tools.robot import load_robot
from bcfe_tools.scenarios.registry import build_scenario
from bcfe_tools.scenarios.report import run_metrics
from bcfe_tools.scenarios.simulate import simulate
from bcfe_tools.scenarios.trace import bounded_run, ff_run, fitted_run, ideal_run, none_run, nric_run

from tests.export_lockstep import TOL, Lockstep, c_library, every_model_config, factory, joint_loop, model_params

FAST = {"speed": 0.1}  # [m/s] along the rectangle: the arm moves within the first second
EXP2 = {"speed": 0.1, "plate_intrusion": 0.05}  # plate contact from t ≈ 1.6 s


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    return c_library(tmp_path_factory.mktemp("clib"))


@pytest.fixture(scope="module")
def arms():
    out = {}
    for name in ("indy7", "panda"):
        robot = load_robot(name)
        out[name] = (robot, every_model_config(default_config(name)), load_profile(f"{name}_default"))
    return out


def _check(locks, what):
    assert locks, f"{what}: no controller was built"
    for ls in locks:
        assert ls.ticks > 0
        assert ls.max_diff <= TOL, f"{what}: C and numba differ by {ls.max_diff:.3g} (> {TOL:g})"
        assert not ls.fault_mismatch, f"{what}: fault flags differ at ticks {ls.fault_mismatch[:5]}"
        assert not ls.ref.fault, f"{what}: unexpected fault {ls.ref.fault_reason}"


def test_every_friction_model_of_the_registry_is_the_same_number(lib):
    """bcfe_friction_ff equals the numba friction_ff bit for bit for each registered model
    (a model added to the registry without its C branch gives NaN there and fails)."""
    v = np.array([0.0, 1e-12, -1e-12, 0.004, -0.004, 0.01, -0.05, 0.3, -0.3, 1.0, -2.5, 7.0, -1e3])
    for model in MODELS.values():
        par = model.kernel_params(model_params(model, 3.0))
        for x in v:
            ref = friction_ff(model.kernel_code, par, x, DEFAULT_SIGN_WIDTH)
            got = lib.friction_ff(model.kernel_code, par, x, DEFAULT_SIGN_WIDTH)
            assert math.isfinite(got), f"{model.name}: the C library has no branch for kernel code {model.kernel_code}"
            assert got == ref, f"{model.name} at v = {x:g}: C {got!r}, numba {ref!r}"
    assert lib.friction_ff(0, np.ones(6), 0.3, 0.01) == 0.0


@pytest.mark.parametrize("spec, rigid", [
    (none_run("exp1"), "numba"), (ff_run("exp1"), "numba"), (bounded_run("exp1", 15.0), "numba"),
    (fitted_run("exp1"), "numba"), (nric_run("exp1"), "numba"), (bounded_run("exp1", 15.0), "model")],
    ids=lambda x: x if isinstance(x, str) else x.key)
def test_exp1_with_the_c_tick_in_the_loop(lib, arms, spec, rigid):
    """Shortened Exp1 (1 s at 4 kHz, the arm moving) with the C tick driving the plant: every
    tick's torque and diagnostics equal the numba tick's to 1e-9 (in fact bit for bit)."""
    robot, cfg, prof = arms["indy7"]
    sc = build_scenario("exp1", robot, duration=1.0, **FAST)
    made = []
    tr = simulate(spec, sc, robot, cfg, prof, seed=1, controller=factory(lib, rigid, made))
    _check(made, spec.key)
    assert np.linalg.norm(tr.p[-1] - tr.p[0]) > 0.01, "the TCP did not move: the test would cover a hold only"
    assert made[0].identical == made[0].ticks  # measured: same operations in the same order


@pytest.mark.parametrize("spec, rigid", [(fitted_run("exp2"), "model"), (nric_run("exp2"), "model"),
                                         (bounded_run("exp2", 15.0), "numba")],
                         ids=lambda x: x if isinstance(x, str) else x.key)
def test_exp2_plate_contact_with_the_c_tick_in_the_loop(lib, arms, spec, rigid):
    """Shortened Exp2 (2 s, into the plate): the same agreement through the contact."""
    robot, cfg, prof = arms["indy7"]
    sc = build_scenario("exp2", robot, duration=2.0, **EXP2)
    made = []
    tr = simulate(spec, sc, robot, cfg, prof, seed=1, controller=factory(lib, rigid, made))
    _check(made, spec.key)
    assert tr.plate_force.max() > 10.0, "no plate contact: the test would not cover the compliance case"


@pytest.mark.parametrize("name", ["exp1", "exp2"])
def test_metrics_are_the_same_with_either_tick(lib, arms, name):
    """The metrics of a run driven by the C tick equal those of the numba-only run (Exp2:
    with the plate-contact metrics: contact time, peak and mean plate force)."""
    robot, cfg, prof = arms["indy7"]
    sc = build_scenario(name, robot, duration=1.0, **FAST) if name == "exp1" else \
        build_scenario(name, robot, duration=2.0, **EXP2)
    spec = bounded_run(name, 15.0)
    ideal = simulate(ideal_run(name), sc, robot, cfg, prof, seed=1)
    made = []
    a = run_metrics(sc, simulate(spec, sc, robot, cfg, prof, seed=1), ideal)
    b = run_metrics(sc, simulate(spec, sc, robot, cfg, prof, seed=1, controller=factory(lib, "model", made)), ideal)
    _check(made, "metrics")
    keys = [k for k, v in a.items() if isinstance(v, float) and k not in ("wall_time_s", "real_time_factor")]
    assert len(keys) >= 5
    for k in keys:
        assert a[k] == b[k] or (math.isnan(a[k]) and math.isnan(b[k])), f"{k}: {a[k]} vs {b[k]}"


@pytest.mark.parametrize("spec", [bounded_run("exp1", 15.0), none_run("exp1")], ids=lambda s: s.key)
def test_panda_null_space_task_with_the_c_tick_in_the_loop(lib, arms, spec):
    """The 7-joint Panda (eq. 8 with the null-space posture task) on shortened Exp1."""
    robot, cfg, prof = arms["panda"]
    sc = build_scenario("exp1", robot, duration=1.0, **FAST)
    made = []
    tr = simulate(spec, sc, robot, cfg, prof, seed=1, controller=factory(lib, "model", made))
    _check(made, f"panda {spec.key}")
    assert np.linalg.norm(tr.p[-1] - tr.p[0]) > 0.005  # the Panda's rectangle is scaled down


@pytest.mark.parametrize("name, mode", [("indy7", "bounded"), ("indy7", "none"), ("panda", "nric")])
def test_joint_space_eq7_with_the_c_tick_in_the_loop(lib, arms, name, mode):
    """Joint-space control (eq. 7) on the plant, every friction model, both rigid entry points."""
    robot, cfg, prof = arms[name]
    kw = {"bounded": {"bound": ConstantBound(8.0)}, "none": {"compensate": False},
          "nric": {"bound": ConstantBound(math.inf)}}[mode]
    for rigid in ("numba", "model"):
        ls = Lockstep(lib, rigid, robot, cfg, space="joint", ff_velocity="measured", **kw)
        joint_loop(ls, robot, prof, cfg.control_rate_hz, 0.4, build_scenario("exp1", robot).q0)
        _check([ls], f"{name} joint {mode} {rigid}")


def test_nan_measurement_latches_the_same_fault_and_hold(lib, arms):
    """A NaN joint measurement in the middle of Exp1: both ticks latch on the same tick with
    the same reason and send the same hold command sat(g(q_good)) (to 1e-9: the C library's
    gravity against pinocchio's) on every tick after it."""
    robot, cfg, prof = arms["indy7"]
    sc = build_scenario("exp1", robot, duration=0.4, **FAST)

    def nan(q, dq):
        q[2] = np.nan
        return q, dq

    made = []
    tr = simulate(fitted_run("exp1"), sc, robot, cfg, prof, seed=1,
                  controller=factory(lib, "model", made, inject={800: nan}))
    ls = made[0]
    assert ls.max_diff <= TOL and not ls.fault_mismatch
    assert ls.ref.fault and ls.c.fault and tr.fault[800] and not tr.fault[799]
    assert ls.reasons[0][0] == 800
    assert ls.reasons[0][1] == PL.describe(ls.reasons[0][2], None, None, None, robot.joint_names)
    hold = tr.tau[801:]
    assert np.all(hold == hold[0])  # latched: the same command until reset
    g = RigidBody(robot).gravity(tr.q[799])
    np.testing.assert_allclose(hold[0], np.clip(g, -ls.c.torque_limit, ls.c.torque_limit), atol=TOL, rtol=0)


@pytest.mark.parametrize("case", ["q_range", "dq_limit", "inf_dq", "time_nan", "target_nan", "target_far",
                                  "target_fast", "target_R_zeros", "target_R_ones", "target_R_reflection"])
def test_every_plausibility_fault_has_the_same_code_and_hold(lib, arms, case):
    """Each implausible input latches the C fault with the code whose description is the
    numba controller's fault reason, on both entry points and in both spaces."""
    robot, cfg, prof = arms["indy7"]
    q0 = build_scenario("exp1", robot).q0
    p, R = RigidBody(robot).tcp_pose(q0)
    for space in ("task", "joint"):
        for rigid in ("numba", "model"):
            ls = Lockstep(lib, rigid, robot, cfg, space=space)
            ls.reset(q0, np.zeros(6))
            for k in range(3):
                q, dq, t = q0 + 1e-4 * k, np.full(6, 0.01), k * 2.5e-4
                tgt = TaskTarget(p.copy(), np.ascontiguousarray(R), np.zeros(6), np.zeros(6)) if space == "task" \
                    else JointTarget(q0.copy(), np.zeros(6), np.zeros(6))
                if k == 2:
                    if case == "q_range":
                        q = q.copy(); q[1] = robot.upper[1] + 1.0
                    elif case == "dq_limit":
                        dq = dq.copy(); dq[4] = 4 * robot.velocity_limit[4]
                    elif case == "inf_dq":
                        dq = dq.copy(); dq[0] = np.inf
                    elif case == "time_nan":
                        t = np.nan
                    elif space == "task" and case.startswith("target_R_"):
                        bad = {"target_R_zeros": np.zeros((3, 3)), "target_R_ones": np.ones((3, 3)),
                               "target_R_reflection": R @ np.diag([1.0, 1.0, -1.0])}[case]
                        tgt = tgt._replace(R=np.ascontiguousarray(bad))
                    elif space == "task":
                        tgt = tgt._replace(p=np.array([np.nan, 0, 0]) if case == "target_nan" else
                                           (np.array([20.0, 0, 0]) if case == "target_far" else p),
                                           v=np.array([0, 0, 50.0, 0, 0, 0]) if case == "target_fast" else tgt.v)
                    elif case.startswith("target_R_"):  # joint space has no orientation: a too-fast target
                        tgt = tgt._replace(dq=np.full(6, 1e3))
                    else:
                        tgt = tgt._replace(q=np.full(6, np.nan) if case == "target_nan" else tgt.q,
                                           dq=np.full(6, 1e3) if case != "target_nan" else tgt.dq)
                ls.step(t, q, dq, tgt)
            assert ls.ref.fault and ls.c.fault, f"{case} {space}: no fault"
            assert ls.reasons[0][1] == PL.describe(ls.reasons[0][2], q, dq, ls.c._L, robot.joint_names), case
            assert ls.max_diff <= TOL
            ls.reset(q0, np.zeros(6))  # reset clears the latch in both
            assert not ls.ref.fault and not ls.c.fault


def test_reset_refuses_an_unstable_sampled_loop_like_python(lib, arms):
    """K so large that dt (K + 1/γ²)/m_eff ≥ 2: the numba controller's reset raises
    ConfigError, and so does the C library's (BCFE_E_SAMPLING)."""
    robot, cfg, prof = arms["indy7"]
    big = cfg.replace(nric=cfg.nric.model_copy(update={"K": np.full(6, 1e5)}))
    ls = Lockstep(lib, "model", robot, big)
    q0 = build_scenario("exp1", robot).q0
    with pytest.raises(ConfigError):
        ls.ref.reset(q0)
    with pytest.raises(ConfigError, match="unstable"):
        ls.c.reset(q0)


@pytest.mark.parametrize("name", ["indy7", "ur5", "panda"])
def test_rigid_terms_equal_numba_and_pinocchio(lib, name):
    """bcfe_rigid_terms (the library's own M, C q̇ + g, TCP pose, J, J̇ q̇) equals the numba
    terms bit for bit and pinocchio's to 1e-9, at seeded random states."""
    robot = load_robot(name)
    ctrl = BoundedNric(robot, default_config(name))
    block = pack_block(ctrl)
    RB = ctrl.kernel_arrays().RB
    body = RigidBody(robot)
    rng = np.random.default_rng(7)
    n = robot.n
    for _ in range(20):
        q, dq = rng.uniform(-2.5, 2.5, n), rng.uniform(-2.0, 2.0, n)
        got = lib.rigid_terms(block, q, dq)
        ref = [np.zeros((n, n)), np.zeros(n), np.zeros((6, n)), np.zeros(6), np.zeros(3), np.zeros((3, 3))]
        _rigid.rigid_body(RB, q, dq, True, *ref)
        for a, b, what in zip(got, ref, ("M", "b", "J", "Jdq", "p", "R")):
            np.testing.assert_array_equal(a, b, err_msg=f"{name} {what}")
        p, R = body.tcp_pose(q)
        np.testing.assert_allclose(got[0], body.mass_matrix(q), atol=1e-9, rtol=0)
        np.testing.assert_allclose(got[1], body.bias(q, dq), atol=1e-9, rtol=0)
        np.testing.assert_allclose(got[2], body.tcp_jacobian(q), atol=1e-9, rtol=0)
        np.testing.assert_allclose(got[4], p, atol=1e-9, rtol=0)
        np.testing.assert_allclose(got[5], R, atol=1e-9, rtol=0)


def test_block_loader_names_the_rejected_entry(lib, arms):
    """A corrupted parameter block is refused with the index of the first bad entry."""
    robot, cfg, _ = arms["indy7"]
    block = pack_block(BoundedNric(robot, cfg))
    lib.load_params(block)  # the good one loads
    n, m = 6, int(block[3])
    bad_cases = {0: 1.0, 7: -1e-3, 11: np.nan, 11 + 12 * n: 9.0, 11 + 17 * n + 2 * n * m: 0.0}
    for idx, val in bad_cases.items():
        b = block.copy()
        b[idx] = val
        with pytest.raises(ConfigError, match=f"entry {idx} "):
            lib.load_params(b)
    with pytest.raises(ConfigError, match="rejected"):
        lib.load_params(block[:-1])


def test_temperature_law_of_the_feedforward(lib, arms):
    """bcfe_ctrl_set_temperature equals BoundedNric.set_temperature: in Exp1 on a hot plant
    (the scenario loop re-packs every 0.1 s) and at temperatures that clamp the factors,
    a NaN reading (that joint at t_ref) and None (all at t_ref)."""
    robot, cfg, prof = arms["indy7"]
    law = {j: TemperatureCoeffs(a_coulomb=-0.004 * (i + 1), a_viscous=-0.012 + 0.004 * i, t_ref=30.0)
           for i, j in enumerate(robot.joint_names)}
    tcfg = cfg.replace(temperature=law)
    sc = build_scenario("exp1", robot, duration=0.5, **FAST)
    made = []
    simulate(fitted_run("exp1"), sc, robot, tcfg, prof.with_thermal(initial=60.0, ambient=40.0), seed=1,
             controller=factory(lib, "model", made))
    _check(made, "temperature")
    ls = Lockstep(lib, "model", robot, tcfg, space="joint", ff_velocity="measured")
    q0 = build_scenario("exp1", robot).q0
    ls.reset(q0)
    dq = np.array([0.3, -0.2, 0.1, 0.25, -0.4, 0.05])
    tgt = JointTarget(q0.copy(), np.zeros(6), np.zeros(6))
    ls.step(0.0, q0, dq, tgt)
    nominal = ls.ref.live("tau_ff").copy()
    for k, temp in enumerate((np.full(6, 80.0), np.array([300.0, -200.0, np.nan, 25.0, 30.0, 90.0]), None)):
        ls.set_temperature(temp)
        ls.step((k + 1) * 2.5e-4, q0, dq, tgt)
        if k == 0:
            assert np.abs(ls.ref.live("tau_ff") - nominal).max() > 0.05  # the law changes the feed-forward
    assert ls.max_diff <= TOL and not ls.ref.fault


def test_bit_identical_also_built_for_this_cpu_in_gnu_mode(arms, tmp_path):
    """Built -std=gnu17 -march=native (where GCC would contract a*b + c into FMAs on this CPU)
    the library still rounds as the numba tick: its pragmas switch contraction off."""
    from bcfe_tools.export.binding import CLibrary
    from bcfe_tools.export.build import compile_shared, find_compiler

    if find_compiler() is None:
        pytest.skip("no C compiler on this machine")
    lib = CLibrary(compile_shared(tmp_path / "native.so", extra=("-std=gnu17", "-march=native")))
    robot, cfg, prof = arms["indy7"]
    sc = build_scenario("exp1", robot, duration=0.5, **FAST)
    made = []
    simulate(fitted_run("exp1"), sc, robot, cfg, prof, seed=1, controller=factory(lib, "model", made))
    _check(made, "native")
    assert made[0].identical == made[0].ticks


def test_the_c_return_codes_are_the_kernels():
    """bcfe_controller.h's return codes are the numba kernel's (plausibility codes and
    NONFINITE_RESULT), so a code means the same fault on both sides."""
    import re

    from bcfe_tools.control import _kernels as kern

    header = (Path(__file__).resolve().parents[1] / "bcfe_tools" / "export" / "c" / "bcfe_controller.h").read_text()
    codes = {m.group(1): int(m.group(2)) for m in re.finditer(r"BCFE_([A-Z_]+) = (-?\d+),", header)}
    want = {"OK": PL.OK, "NON_FINITE": PL.NON_FINITE, "Q_RANGE": PL.Q_RANGE, "DQ_LIMIT": PL.DQ_LIMIT,
            "TARGET": PL.TARGET, "SHAPE": PL.SHAPE, "NONFINITE_RESULT": kern.NONFINITE_RESULT}
    assert {k: codes.get(k) for k in want} == want
