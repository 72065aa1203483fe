"""The pose term of the bound (bcfe_tools.bounds.pose): the load-dependent Coulomb level at the
joint's largest gravity load and the position ripple of a joint swept about one position."""
from __future__ import annotations

import json

import numpy as np
import pytest

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app
from bcfe_tools.bounds.pipeline import fit_bounds
from bcfe_tools.bounds.pose import pose_term, workspace_gravity_load
from bcfe_tools.bounds.synthetic import write_identify_folder
from bcfe_tools.dynamics import RigidBody
from bcfe_tools.errors import RunError
from bcfe_tools.robot import load_robot


def test_typical_coefficients_are_identifys():
    """The pose term's default k and ρ are the values identify's pose bias flag assumes."""
    from bcfe_tools.bounds import pose
    from bcfe_tools.identify import pose_bias

    assert (pose.LOAD_COEFF, pose.RIPPLE) == (pose_bias.TYPICAL_LOAD_COEFF, pose_bias.TYPICAL_RIPPLE)


def test_pose_term_parts():
    """p = k·max(L_max − L̄, L̄) + ρ·Fc for a one-position sweep; no ripple part otherwise."""
    pb = {"load": 7.76, "fc": 13.45, "one_position": True}
    t = pose_term(73.68, pb, fc=99.0)
    assert t.load_term == pytest.approx(0.02 * (73.68 - 7.76))
    assert t.ripple_term == pytest.approx(0.045 * 13.45)  # pose_bias's fc, not the argument
    assert t.value == pytest.approx(t.load_term + t.ripple_term)
    assert pose_term(73.68, {**pb, "one_position": False}, 13.0).ripple_term == 0.0
    # a sweep load above half the workspace's: the model is off by up to k·L̄ at zero load
    assert pose_term(10.0, {"load": 8.0, "fc": 5.0, "one_position": False}, 5.0).load_term == pytest.approx(0.02 * 8.0)
    assert pose_term(10.0, {**pb, "load_coeff": 0.01}, 5.0).load_term == pytest.approx(0.01 * 7.76)
    none = pose_term(20.0, None, fc=4.0)  # no pose_bias: L̄ = 0, the sweep's positions unknown
    assert none.load_term == pytest.approx(0.4) and none.ripple_term == 0.0 and none.one_position is None


def test_workspace_gravity_load_indy7():
    """The sampled maximum of |g_i(q)| dominates the gravity load at other configurations, is
    near the finer sample's, and is zero on the vertical base axis."""
    robot = load_robot("indy7")
    lmax = workspace_gravity_load(robot)
    np.testing.assert_array_equal(lmax, workspace_gravity_load(robot))  # seeded
    body = RigidBody(robot)
    lo, hi = np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi)
    q = np.random.default_rng(7).uniform(lo, hi, size=(300, robot.n))
    g = np.abs(np.array([body.gravity(x) for x in q]))
    assert np.all(g.max(axis=0) <= lmax * 1.01 + 1e-9)
    assert lmax[0] < 1e-6 and 60.0 < lmax[1] < 90.0 and lmax[2] > 15.0
    fine = workspace_gravity_load(robot, samples=60000, seed=1)
    np.testing.assert_allclose(lmax, fine, rtol=0.01, atol=1e-6)


def _with_pose_bias(folder, entries):
    path = folder / "identification.json"
    doc = json.loads(path.read_text())
    for j, pb in entries.items():
        doc["joints"][j]["pose_bias"] = pb
    path.write_text(json.dumps(doc))


def test_fit_bound_adds_the_pose_term(tmp_path):
    """The written table is the fitted one + p_i at every speed; bounds.json states p's parts;
    pose=False gives the fitted table alone."""
    ident = write_identify_folder(tmp_path / "identify", joints=("joint1", "joint3"))
    pb = {"load": 7.76, "fc": 10.0, "one_position": True}
    _with_pose_bias(ident, {"joint1": pb})
    on = fit_bounds(ident, out=tmp_path / "on", plots=False)
    off = fit_bounds(ident, out=tmp_path / "off", plots=False, pose=False)
    lmax = workspace_gravity_load(load_robot("indy7"))
    want = {"joint1": 0.02 * (lmax[1] - 7.76) + 0.045 * 10.0, "joint3": 0.02 * lmax[3]}  # joint3: no pose_bias
    doc = json.loads((tmp_path / "on" / "bounds.json").read_text())
    assert doc["provenance"]["pose_term"] == "on" and off.config.provenance["pose_term"] == "off"
    for j, p in want.items():
        np.testing.assert_allclose(on.config.bound[j].value, off.config.bound[j].value + p, rtol=1e-12)
        np.testing.assert_array_equal(on.config.bound[j].velocity, off.config.bound[j].velocity)
        parts = doc["joints"][j]["demand_parts"]
        assert parts["load_term"] + parts["ripple_term"] == pytest.approx(p)
        assert doc["joints"][j]["pose_term"]["load_max"] == pytest.approx(lmax[int(j[-1])])
    assert doc["joints"]["joint1"]["pose_term"]["one_position"] is True
    assert doc["joints"]["joint3"]["pose_term"]["ripple_term"] == 0.0


def test_bad_pose_bias_one_line(runs, capsys):
    """A pose_bias entry with a negative load is one clear error line naming the key."""
    ident = write_identify_folder(runs / "20260101-000000-000" / "identify", joints=("joint1",))
    _with_pose_bias(ident, {"joint1": {"load": -1.0, "fc": 10.0, "one_position": True}})
    assert run_guarded(app, ["fit-bound", str(ident)]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and "joints.joint1.pose_bias.load" in err[0]
    _with_pose_bias(ident, {"joint1": {"load": 1.0, "fc": 10.0, "one_position": "yes"}})
    with pytest.raises(RunError, match="one_position"):
        fit_bounds(ident, plots=False)
    _with_pose_bias(ident, {"joint1": {"load": 1.0, "fc": 10.0, "one_position": True, "assumed": {"load_coeff": 2}}})
    with pytest.raises(RunError, match=r"pose_bias\.assumed\.load_coeff"):
        fit_bounds(ident, plots=False)
