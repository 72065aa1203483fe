"""A friction model added from outside bcfe, in its own file only (docs/architecture.md, "How
to add a friction model"): the Tustin model (exponential Stribeck curve) below is written to a
temporary folder, imported from there and registered; nothing in bcfe names it. Then

- `bcfe identify` fits it (model_tustin in residuals.parquet, its keys in identification.json),
- `bcfe fit-bound --model tustin` bounds its residuals and writes it into bcfe.toml,
- the numpy feed-forward and the controller's tick (numba) apply it, the same numbers.
"""
from __future__ import annotations

import importlib.util
import json
import sys

import numpy as np
import pandas as pd
import pytest

TUSTIN = '''"""Tustin friction: an exponential Stribeck curve plus viscous friction,

    tau_f = sign(dq) [Fc + (Fs - Fc) exp(-|dq| / vs)] + Fv dq
"""
import math
from dataclasses import dataclass

from bcfe_tools.friction import FrictionModel, Parameter, Params, register


@dataclass(frozen=True)
class TustinParams(Params):
    Fc: float
    Fs: float
    vs: float
    Fv: float


def _law(qd, p, s, ops):
    Fc, Fs, vs, Fv = p
    return s * (Fc + (Fs - Fc) * ops.exp(-ops.fabs(qd) / vs)) + Fv * qd


def kernel(p, v, s):
    return s * (p[0] + (p[1] - p[0]) * math.exp(-abs(v) / p[2])) + p[3] * v


MODEL = register(FrictionModel(
    name="tustin",
    parameters=(Parameter("Fc", "N m", doc="Coulomb level", temperature="coulomb"),
                Parameter("Fs", "N m", lower_open=True, doc="static level", temperature="coulomb", above="Fc"),
                Parameter("vs", "rad/s", lower_open=True, doc="Stribeck velocity", search=(0.3, 0.5)),
                Parameter("Fv", "N m s/rad", doc="viscous coefficient", temperature="viscous")),
    params_type=TustinParams, law=_law, kernel_code=40, kernel=kernel))
'''

IDENTIFY = ["--joints", "joint3,joint5", "--speeds", "6", "--plateau-s", "0.6", "--centres", "1",
            "--workers", "1", "--seed", "1"]


@pytest.fixture(scope="module")
def tustin(tmp_path_factory):
    """The model module, imported from a folder outside the package and registered; removed after."""
    from bcfe_tools.friction import MODELS, unregister

    path = tmp_path_factory.mktemp("plugin") / "tustin_friction.py"
    path.write_text(TUSTIN)
    sys.path.insert(0, str(path.parent))  # importable by name: the spawned workers of --workers 2 import it
    spec = importlib.util.spec_from_file_location("tustin_friction", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["tustin_friction"] = mod
    spec.loader.exec_module(mod)
    assert MODELS["tustin"] is mod.MODEL
    yield mod
    from bcfe_tools.control import _kernels

    unregister("tustin")
    sys.modules.pop("tustin_friction", None)
    sys.path.remove(str(path.parent))
    _kernels.bundled_models_only()


@pytest.fixture(scope="module")
def chain(tustin, tmp_path_factory):
    """identify (short sweep of joint3, joint5) → fit-bound --model tustin; the two folders."""
    from bcfe_cli._common import run_guarded
    from bcfe_cli.main import app

    root = tmp_path_factory.mktemp("chain")
    ident, bound = root / "identify", root / "fit-bound"
    assert run_guarded(app, ["identify", *IDENTIFY, "--out", str(ident)]) == 0
    assert run_guarded(app, ["fit-bound", str(ident), "--model", "tustin", "--no-plots", "--out", str(bound)]) == 0
    return ident, bound


def test_the_generic_fit_recovers_a_new_models_parameters(tustin):
    """fit_model, from the model's Parameter declarations only, recovers Fc, Fs, vs, Fv of
    noisy points of its law to a few per cent, and the numpy and casadi laws agree."""
    import casadi as ca

    from bcfe_tools.identify.fit_steady import fit_model

    true = tustin.TustinParams(2.0, 3.0, 0.05, 4.0)
    v = np.concatenate([-np.geomspace(0.01, 1.5, 12), np.geomspace(0.01, 1.5, 12)])
    f = true.steady_state(v) + np.random.default_rng(2).normal(0.0, 0.005, v.size)
    fit = fit_model(tustin.MODEL, v, f, "j")
    for k, want in true.as_dict().items():
        assert abs(fit.params[k] - want) < 0.05 * want, (k, fit.params[k], want)
    x = ca.SX.sym("x")
    fun = ca.Function("f", [x], [tustin.MODEL.steady_state(x, true)])
    np.testing.assert_allclose([float(fun(vi)) for vi in v], true.steady_state(v), rtol=1e-14)


def test_identify_fits_it_and_fit_bound_writes_it(chain):
    """identification.json holds tustin, tustin_stderr, tustin_rms and its verdicts per joint;
    residuals.parquet a model_tustin column equal to the fitted law; bcfe.toml the Tustin
    feed-forward with its fitted bound for both joints."""
    from bcfe_tools.config import load_config
    from bcfe_tools.friction import MODELS

    ident, bound = chain
    doc = json.loads((ident / "identification.json").read_text())
    res = pd.read_parquet(ident / "residuals.parquet")
    cfg = load_config(bound / "bcfe.toml")
    for j in ("joint3", "joint5"):
        d = doc["joints"][j]
        p = d["tustin"]
        assert set(p) == {"Fc", "Fs", "vs", "Fv"} and set(d["tustin_stderr"]) == set(p)
        assert set(d["parameters"]["tustin"]) == set(p) and d["solver_status"]["tustin"]
        assert 0.0 <= p["Fc"] <= p["Fs"] and p["vs"] > 0.0
        # the plant's friction is LuGre's Gaussian Stribeck curve: the Tustin fit is as close as LuGre's steady state
        assert d["tustin_rms"] < 2.0 * d["lugre_rms"] + 0.05, (d["tustin_rms"], d["lugre_rms"])
        rows = res[res.joint == j]
        np.testing.assert_allclose(rows.model_tustin, MODELS["tustin"].steady_state(rows.dq.to_numpy(), p),
                                   rtol=1e-12, atol=1e-12)
        fp = cfg.friction[j]
        assert fp.model.name == "tustin" and fp.as_dict() == pytest.approx(p, rel=1e-12)
        assert len(cfg.bound[j].value) > 1
    assert cfg.provenance["model"] == "tustin"


def test_parallel_workers_fit_it_too(chain, tmp_path):
    """identify --log of the chain's log with 2 worker processes fits the Tustin model too, to
    the same numbers as one process (the workers import the model's module)."""
    from bcfe_cli._common import run_guarded
    from bcfe_cli.main import app

    ident, _ = chain
    out = {}
    for workers in ("1", "2"):
        out[workers] = tmp_path / f"w{workers}"
        assert run_guarded(app, ["identify", "--log", str(ident / "log.parquet"), "--robot", "indy7",
                                 "--workers", workers, "--out", str(out[workers])]) == 0
    one, two = (json.loads((out[w] / "identification.json").read_text())["joints"] for w in ("1", "2"))
    assert set(one) == {"joint3", "joint5"}
    for j in one:
        assert two[j]["tustin"] == one[j]["tustin"] and two[j]["tustin_stderr"] == one[j]["tustin_stderr"]


def test_the_feedforward_and_the_tick_apply_it(chain):
    """The controller's tick (numba, recompiled with the model's kernel) applies the Tustin
    feed-forward of bcfe.toml: Diagnostics.tau_ff equals the numpy feed-forward to 1e-12 N m
    at speeds from inside the sign-smoothing width to 2 rad/s, both signs."""
    from bcfe_tools.config import load_config
    from bcfe_tools.control import BoundedNric, JointTarget, ZeroBound
    from bcfe_tools.control.feedforward import friction_feedforward
    from bcfe_tools.robot import load_robot

    _, bound = chain
    cfg = load_config(bound / "bcfe.toml")
    robot = load_robot("indy7")
    ctrl = BoundedNric(robot, cfg, bound=ZeroBound(), space="joint", dt=2.5e-4, ff_velocity="measured")
    q0 = np.array([0.1, -0.5, 1.4, 0.2, 1.0, -0.3])
    ctrl.reset(q0, np.zeros(6))
    k3 = robot.joint_names.index("joint3")
    for k, speed in enumerate((3e-3, 0.03, 0.3, 2.0)):
        dq = speed * np.array([1, -1, 0.5, -0.5, 2, -2])
        ctrl.step(k * 2.5e-4, q0, dq, JointTarget(q0))
        want = friction_feedforward(dq, cfg.friction, robot.joint_names)
        np.testing.assert_allclose(ctrl.last.tau_ff, want, rtol=0, atol=1e-12)
        assert want[k3] != 0.0


def test_an_installed_package_declares_its_model_by_entry_point(tmp_path, monkeypatch):
    """A package's ``bcfe.friction_models`` entry point registers its model in every bcfe
    process (load_installed); an entry that is no FrictionModel is refused with its name."""
    from bcfe_tools.friction import MODELS, load_installed, unregister

    src = tmp_path / "site"
    (src / "tustin_pkg").mkdir(parents=True)
    (src / "tustin_pkg" / "__init__.py").write_text(TUSTIN.replace("register(FrictionModel(", "(FrictionModel(")
                                                    .replace('name="tustin"', 'name="tustin_ep"')
                                                    .replace("kernel_code=40", "kernel_code=41")
                                                    + "\nNOT_A_MODEL = 3\n")
    dist = src / "tustin_pkg-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: tustin-pkg\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text("[bcfe.friction_models]\ntustin_ep = tustin_pkg:MODEL\n")
    monkeypatch.syspath_prepend(str(src))
    try:
        assert load_installed() == ["tustin_ep"] and MODELS["tustin_ep"].kernel_code == 41
        (dist / "entry_points.txt").write_text("[bcfe.friction_models]\nbad = tustin_pkg:NOT_A_MODEL\n")
        with pytest.raises(TypeError, match="'bad' .*is a int, expected"):
            load_installed()
    finally:
        unregister("tustin_ep")
        sys.modules.pop("tustin_pkg", None)


def test_export_refuses_a_model_the_c_library_lacks(chain, capsys, tmp_path):
    """`bcfe export` of the Tustin config: one line naming the joint, the model and the C
    library (its tick would not know the law), exit 2, nothing written."""
    from bcfe_cli._common import run_guarded
    from bcfe_cli.main import app

    from cli_checks import one_line_error

    _, bound = chain
    capsys.readouterr()
    out = tmp_path / "export"
    assert run_guarded(app, ["export", "--config", str(bound / "bcfe.toml"), "--out", str(out)]) == 2
    one_line_error(capsys, "friction.joint3", "'tustin'", "bcfe_friction_ff")
    assert not out.exists()


def test_a_scenario_run_applies_it_too(chain):
    """simulate() with the Tustin config: the compiled scenario loop holds the cached bundled
    kernels, so the controller does not offer it its compiled tick (the Python loop calls the
    tick recompiled with the model); both loops give the same trace."""
    from bcfe_tools.config import load_config
    from bcfe_tools.plant import load_profile
    from bcfe_tools.robot import load_robot
    from bcfe_tools.scenarios.registry import build_scenario
    from bcfe_tools.scenarios.simulate import simulate
    from bcfe_tools.scenarios.trace import bounded_run

    _, bound = chain
    cfg = load_config(bound / "bcfe.toml")
    robot, prof = load_robot("indy7"), load_profile("indy7_default")
    sc = build_scenario("exp1", robot, duration=0.4)
    spec = bounded_run("exp1", 5.0)
    from bcfe_tools.control import BoundedNric, TaskTarget

    ctrl = BoundedNric(robot, cfg, dt=2.5e-4)
    ctrl.reset(sc.q0, np.zeros(6))
    s0 = sc.path.sample(0.0)
    v6, a6 = np.concatenate([s0.v, np.zeros(3)]), np.concatenate([s0.a, np.zeros(3)])
    assert ctrl.compiled_tick(0.0, sc.q0, np.zeros(6), TaskTarget(s0.p, sc.R, v6, a6)) is None
    compiled = simulate(spec, sc, robot, cfg, prof, 0)
    python = simulate(spec, sc, robot, cfg, prof, 0, loop="python")
    np.testing.assert_array_equal(compiled.tau, python.tau)
    assert np.abs(compiled.tau).max() > 0
