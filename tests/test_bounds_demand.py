"""What the bound bounds (bcfe_tools/bounds/demand.py): the demand against the tick's own
feed-forward, settling samples left out, the sign deficit and the breakaway floor."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from bcfe_tools.bounds.demand import (
    compensation_demand,
    controller_bound,
    joint_demand,
    sign_deficit,
    tick_feedforward,
)
from bcfe_tools.bounds.fit import fit_velocity_bound
from bcfe_tools.bounds.residuals import JointResiduals
from bcfe_tools.config import BoundTable, default_config
from bcfe_tools.control import BoundedNric, JointTarget, ZeroBound
from bcfe_tools.errors import RunError
from bcfe_tools.friction import AsymmetricParams, LugreParams, StaticParams
from bcfe_tools.robot import load_robot

pytestmark = pytest.mark.filterwarnings("ignore:.*rings at the Nyquist:RuntimeWarning")
PARAMS = {"static": StaticParams(12.0, 60.0, 0.5),
          "lugre": LugreParams(12.0, 16.0, 0.02, 4e4, 300.0, 15.0),  # under the wrists' 79.79 N m at 3.14 rad/s
          "asymmetric": AsymmetricParams(12.0, 60.0, 0.5, 10.0, 50.0, 0.4)}


@pytest.mark.parametrize("model", sorted(PARAMS))
def test_demand_is_friction_minus_the_feedforward_the_tick_applies(model):
    """For every model: compensation_demand = friction − the Diagnostics.tau_ff the real tick
    (BoundedNric.step, measured-velocity feed-forward) applied, at velocities from 1e-4 to
    2 rad/s of both signs (inside the sign-smoothing width too), to 1e-12 N m."""
    robot = load_robot("indy7")
    cfg = default_config("indy7")
    cfg = cfg.replace(friction={j: PARAMS[model] for j in robot.joint_names})
    ctrl = BoundedNric(robot, cfg, bound=ZeroBound(), space="joint", dt=2.5e-4, ff_velocity="measured")
    q0 = np.array([0.1, -0.5, 1.4, 0.2, 1.0, -0.3])
    ctrl.reset(q0, np.zeros(6))
    rng = np.random.default_rng(3)
    friction = rng.normal(0.0, 10.0, 6)
    for k, speed in enumerate((1e-4, 3e-3, 0.01, 0.03, 0.3, 2.0)):
        dq = speed * np.array([1, -1, 0.5, -0.5, 2, -2])
        ctrl.step(k * 2.5e-4, q0, dq, JointTarget(q0))
        tick = ctrl.last.tau_ff
        for i, j in enumerate(robot.joint_names):
            d = compensation_demand(friction[i:i + 1], dq[i:i + 1], cfg.friction[j])
            np.testing.assert_allclose(d, friction[i] - tick[i], rtol=0, atol=1e-12)


def test_sign_deficit_is_what_the_smoothed_sign_leaves_out():
    """sign_deficit = (1 − tanh(v/w)) × the model's magnitude: 100 % of Fc at rest, 46 % at
    w/2 (0.005 rad/s), under 1 % beyond 2.65 w."""
    p = PARAMS["static"]
    np.testing.assert_allclose(sign_deficit(p, 0.0), 12.0)
    np.testing.assert_allclose(sign_deficit(p, 0.005) / p.steady_state(0.005), 1 - np.tanh(0.5), rtol=1e-12)
    assert sign_deficit(p, 0.0265) < 0.01 * p.steady_state(0.0265)


def _res(dq, friction, model_curve, settling=None, plateau=None):
    n = len(dq)
    return JointResiduals("j", np.arange(n) * 1e-3, np.asarray(dq, float), np.asarray(friction - model_curve, float),
                          np.zeros(n, np.int64) if plateau is None else plateau, np.asarray(friction, float), settling)


def test_settling_samples_are_left_out_and_reported():
    """Samples flagged settling do not enter the steady set the bound is fitted to; their
    demand is returned separately."""
    p = PARAMS["static"]
    dq = np.full(1000, 0.2)
    f = p.steady_state(dq) + np.where(np.arange(1000) < 100, 40.0, 0.1)
    settling = np.arange(1000) < 100
    jd = joint_demand(_res(dq, f, p.steady_state(dq), settling), p, "x")
    assert len(jd.steady.dq) == 900 and np.all(np.abs(jd.demand) < 1.0)
    assert len(jd.settling_demand) == 100 and np.all(jd.settling_demand > 39.0)


def test_a_residual_table_from_another_identification_is_refused():
    """A model column that is not identification.json's curve (another run's fit) is a RunError."""
    p = PARAMS["static"]
    dq = np.linspace(0.01, 1.0, 500)
    other = dataclasses.replace(p, Fc=13.0)
    with pytest.raises(RunError, match="different identifications"):
        joint_demand(_res(dq, p.steady_state(dq), other.steady_state(dq)), p, "residuals.parquet")


def test_a_model_column_less_the_removed_offset_is_the_asymmetric_convention():
    """A model column equal to the fit less the torque offset identify removed (the asymmetric
    fit on the raw friction) is accepted and the demand is computed against the model as
    written; any other constant is refused (a Coulomb level changed on one-direction data
    would look like one)."""
    p = PARAMS["asymmetric"]
    dq = np.linspace(-1.0, 1.0, 501)
    raw = p.steady_state(dq) + 0.3
    jd = joint_demand(_res(dq, raw - 2.0, p.steady_state(dq) - 2.0), p, "x", removed_offset=2.0, noise_window=0.0)
    assert jd.offset == pytest.approx(-2.0)
    with pytest.raises(RunError, match="different identifications"):  # an offset identify did not remove
        joint_demand(_res(dq, raw - 2.0, p.steady_state(dq) - 2.0), p, "x", removed_offset=1.0)
    np.testing.assert_allclose(jd.demand, raw - tick_feedforward(p, dq), atol=1e-9)


@pytest.mark.parametrize("model", sorted(PARAMS))
def test_controller_bound_covers_fit_plus_deficit_and_the_breakaway_floor(model):
    """The table is ≥ fitted(v) + deficit(v) at every speed and ≥ margin·(Fs − |τ̂_f(v)|) up
    to 4 sign widths (dense grid; 1e-4 N m: the table is lifted on 32 sub-steps per interval),
    and equals the fit above 0.1 rad/s, where neither matters (a sliding joint gets no
    breakaway floor, also where its feed-forward is still below Fs)."""
    p = PARAMS[model]
    fitted = BoundTable(np.array([0.004, 0.05, 0.3, 2.0]), np.array([3.0, 2.5, 2.5, 2.2]))
    tab = controller_bound(fitted, p, 16.0, 1.2)
    v = np.concatenate([np.linspace(0, 0.05, 2001), np.geomspace(0.05, 3.0, 500)])
    f = tab.evaluate(v)
    need = fitted.evaluate(v) + sign_deficit(p, v)
    ff = np.minimum(np.abs(tick_feedforward(p, v)), np.abs(tick_feedforward(p, -v)))
    assert np.all(f >= need - 1e-4)
    at_rest = v <= 0.04  # BREAKAWAY_WIDTHS sign widths
    assert np.all(f[at_rest] >= 1.2 * np.maximum(16.0 - ff[at_rest], 0) - 1e-4)
    assert f[0] == pytest.approx(max(1.2 * 16.0, fitted.evaluate(0.0) + sign_deficit(p, 0.0)), abs=0.01)
    far = v > 0.1
    np.testing.assert_allclose(f[far], fitted.evaluate(v[far]), atol=0.01)


def test_the_settling_transient_does_not_set_the_bound():
    """On a plateau sweep with a large settling transient (40 N m at every plateau start) and
    ±0.5 N m steady noise, the fitted bound above the sign width stays within 2 N m."""
    rng = np.random.default_rng(0)
    p = PARAMS["static"]
    parts = []
    for k, v in enumerate(np.geomspace(0.01, 1.0, 8)):
        n = 3000
        dq = np.full(n, v) + rng.normal(0, 1e-4, n)
        f = p.steady_state(dq) + rng.normal(0, 0.25, n)
        f[:300] += 40.0
        s = np.zeros(n, bool)
        s[:300] = True
        parts.append((dq, f, s, np.full(n, k)))
    dq, f, s, pl = (np.concatenate(x) for x in zip(*parts))
    jd = joint_demand(_res(dq, f, p.steady_state(dq), s, pl), p, "x")
    vb = fit_velocity_bound(jd.steady)
    tab = controller_bound(vb.table, p, None, vb.margin)
    assert np.all(tab.evaluate(np.geomspace(0.03, 1.0, 50)) < 2.0)
    everything = fit_velocity_bound(_res(dq, f, p.steady_state(dq), None, pl))
    assert everything.table.evaluate(0.1) > 30.0  # what the transient made of it before
