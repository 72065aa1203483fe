"""Trajectory mode on the bundled Indy7 plant: a short Fourier excitation of every joint,
identified with a model whose link masses and COMs are 20 % off (the long version with the
sweep comparison is benchmarks/bench_trajectory.py)."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from bcfe_tools.friction import lugre_steady_state, static_friction

sys.path.insert(0, str(Path(__file__).parents[1] / "benchmarks"))

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def excitation(robot, profile):
    from bcfe_tools.identify.excitation import Excitation, run_excitation

    return run_excitation(robot, profile, Excitation(duration=12.0, period=6.0), seed=1)


def _curve_error(ji, truth, dq) -> float:
    """Largest relative difference of a joint's identified static curve from the plant's nominal
    steady-state friction (``truth``: its profile joint) over REVERSAL_SPEED … the 99th
    percentile of the excitation's |q̇| [rad/s] ``dq``."""
    from bcfe_tools.identify.trajectory import REVERSAL_SPEED

    v = np.geomspace(REVERSAL_SPEED, float(np.percentile(np.abs(dq), 99)), 50)
    want = lugre_steady_state(v, truth.Fc, truth.Fs, truth.vs, truth.sigma2)
    return float(np.max(np.abs(static_friction(v, **ji.static.params) - want) / want))


def test_perturbed_model_gives_the_plant_friction(robot, profile, excitation):
    """With masses and COMs ±20 % off, every joint's static curve is within 15 % of the plant's
    nominal steady-state friction over the excited speeds (the plant's load-dependent Coulomb
    and ripple make up most of the difference; the static model cannot follow the Stribeck
    tail at 0.03 rad/s), its LuGre steady-state curve within 8 % over the speeds of the
    samples used (1st–99th percentile; 2.9–5.8 % measured), and the inertial correction is
    reported."""
    from bench_trajectory import excited_range, perturbed_model

    from bcfe_tools.identify.trajectory import identify_trajectory

    joints, rep = identify_trajectory(excitation, robot, model=perturbed_model(robot, 0.2, 1))
    for name, ji in joints.items():
        assert _curve_error(ji, profile.joints[name], excitation.joints[name].dq) < 0.15, name
        assert all(np.isfinite(list(ji.static.stderr.values())))
        tr, p = profile.joints[name], ji.lugre_steady.params
        v = np.geomspace(*excited_range(ji), 50)
        want = lugre_steady_state(v, tr.Fc, tr.Fs, tr.vs, tr.sigma2)
        got = lugre_steady_state(v, p["Fc"], p["Fs"], p["vs"], p["sigma2"])
        assert np.max(np.abs(got - want) / want) < 0.08, name
    # a hump the samples do not see is flagged, its fallback named in trajectory mode's terms
    vs_all = [ji.parameters["lugre"]["vs"] for ji in joints.values()]
    vs_flagged = [r for r in vs_all if not r.identified]
    assert vs_flagged and all("slowest used sample" in r.fallback for r in vs_flagged)
    assert rep.n_base < rep.n_standard and np.isfinite(rep.condition) and rep.condition < 1e4
    assert max(rep.correction_rms.values()) > 0.1  # the 20 % error in the prior is corrected
    assert rep.enforced and not rep.problems  # physically consistent inertial parameters (enforced)


def test_load_start_recovers_a_load_coefficient():
    """The linear start of the load-dependent Coulomb term (stage 8) recovers k from samples
    of a static model plus k sign(v)|τ_L| + b with noise, and clips a negative k to 0."""
    from bcfe_tools.identify.trajectory import _load_start

    rng = np.random.default_rng(3)
    v = rng.uniform(0.03, 1.0, 4000) * rng.choice([-1, 1], 4000)
    tl = 30 * np.abs(np.sin(np.linspace(0, 40, 4000)))  # [N m] a varying load
    lc = np.sign(v) * tl
    base = static_friction(v, 10.0, 200.0, 20.0) + 0.1
    w = np.ones_like(v)
    f = base + 0.02 * lc + rng.normal(0, 0.05, v.size)
    assert _load_start(v, f, lc, w) == pytest.approx(0.02, abs=0.002)
    assert _load_start(v, base - 0.01 * lc, lc, w) == 0.0


def test_load_coulomb_fits_loaded_joints_at_zero_load(robot, profile, excitation):
    """load_coulomb=True: k is fitted (≥ 0, finite standard error, in the report and in
    static.load_coeff) for the joints whose link-side load varies (not for joint5, which carries
    almost none); the gravity-loaded joint1's zero-load Coulomb level is below the default
    fit's, and every static curve stays within 15 % of the plant's nominal friction."""
    from bcfe_tools.identify.trajectory import identify_trajectory

    plain, _ = identify_trajectory(excitation, robot)
    joints, rep = identify_trajectory(excitation, robot, load_coulomb=True)
    assert rep.load_coulomb and "joint1" in rep.load_coeff and "joint5" not in rep.load_coeff
    for name, k in rep.load_coeff.items():
        assert k >= 0 and np.isfinite(rep.load_coeff_stderr[name])
        assert joints[name].static.load_coeff == k
    assert rep.as_dict()["load_dependent_coulomb"]["coeff"] == rep.load_coeff
    assert rep.load_coeff["joint1"] > 0
    assert joints["joint1"].static.params["Fc"] < plain["joint1"].static.params["Fc"]
    assert any("load-dependent Coulomb" in w for w in joints["joint1"].warnings)
    assert not any("load-dependent Coulomb" in w for w in joints["joint5"].warnings)
    for name, ji in joints.items():
        assert _curve_error(ji, profile.joints[name], excitation.joints[name].dq) < 0.15, name


def test_truth_benchmark_steady_law(profile):
    """benchmarks/trajectory_friction_truth.py's steady law: the nominal LuGre steady state with
    its effects off; the load adds load_coeff |τ_L| to the Coulomb level, heat lowers it."""
    from trajectory_friction_truth import steady_law

    jt = profile.joints["joint3"]
    v = np.array([-0.5, -0.05, 0.05, 0.5])
    q, temp, load = np.zeros(4), np.full(4, 35.0), np.full(4, 10.0)
    nom = steady_law(jt, q, v, temp, load, 25.0, thermal=False, load_on=False, ripple=False)
    assert np.allclose(nom, lugre_steady_state(v, jt.Fc, jt.Fs, jt.vs, jt.sigma2))
    loaded = steady_law(jt, q, v, temp, load, 25.0, thermal=False, ripple=False)
    assert np.allclose(loaded - nom, np.sign(v) * jt.load_coeff * 10.0)
    assert np.all(np.abs(steady_law(jt, q, v, temp, load, 25.0, load_on=False, ripple=False)) < np.abs(nom))


def test_travel_since_reversal_and_used_mask():
    """Travel restarts at every sign change of q̇ (and at the log's start); a sample is used
    only when it is at least REVERSAL_SPEED fast and REVERSAL_TRAVEL past the last reversal."""
    from bcfe_tools.identify.trajectory import REVERSAL_SPEED, REVERSAL_TRAVEL, travel_since_reversal, used_mask

    t = np.linspace(0, 4 * np.pi, 4001)
    q, dq = 0.5 * np.sin(t), 0.5 * np.cos(t)  # reversals at t = π/2, 3π/2, ...
    d = travel_since_reversal(q[:, None], dq[:, None])[:, 0]
    assert d[0] == 0.0 and np.all(d >= 0)
    k = int(np.argmin(np.abs(t - 1.5 * np.pi)))  # just after a reversal at q = -0.5
    after = k + 1 if np.sign(dq[k + 1]) != np.sign(dq[k - 1]) else k + 2
    assert d[after] < 1e-3
    assert d[after + 200] == pytest.approx(abs(q[after + 200] - q[after - 1 if d[after] == 0 else after]), abs=2e-3)
    m = used_mask(q, dq)
    assert np.all(np.abs(dq[m]) >= REVERSAL_SPEED) and np.all(d[m] >= REVERSAL_TRAVEL)
    assert np.all(m[(np.abs(dq) >= REVERSAL_SPEED) & (d >= REVERSAL_TRAVEL)])
    assert np.array_equal(used_mask(np.column_stack([q, q]), np.column_stack([dq, dq]))[:, 1], m)


def test_reversal_transient_samples_lie_off_the_steady_curve(robot, profile, excitation):
    """Why REVERSAL_TRAVEL: on the plant, friction samples at 0.03–0.08 rad/s within 2 mrad
    after a reversal (presliding transient) lie further above the plant's nominal steady
    friction than the samples used at the same speeds, on the gravity-loaded joint1; and the
    fit reports how many samples it used (none within EDGE_S of the log's ends)."""
    from bcfe_tools.identify.trajectory import EDGE_S, identify_trajectory, travel_since_reversal, used_mask

    joints, rep = identify_trajectory(excitation, robot)
    s = joints["joint1"].samples
    jt = profile.joints["joint1"]
    f = (s.friction - joints["joint1"].offset) * np.sign(s.dq)
    rel = f / lugre_steady_state(np.abs(s.dq), jt.Fc, jt.Fs, jt.vs, jt.sigma2) - 1
    slow = (np.abs(s.dq) >= 0.03) & (np.abs(s.dq) < 0.08)
    near = slow & (travel_since_reversal(s.q[:, None], s.dq[:, None])[:, 0] < 2e-3)
    used = slow & used_mask(s.q, s.dq)
    assert near.sum() >= 10 and used.sum() >= 10
    assert np.mean(rel[near]) > np.mean(rel[used]) + 0.05
    def inner(e):  # one piece (no gaps or resets): clear of its ends by e [s]
        return (s.t - s.t[0] >= e) & (s.t[-1] - s.t >= e)

    dt = float(s.t[1] - s.t[0])  # the decimated step: the edge is judged on the full-rate grid
    n_used = rep.used_samples["joint1"]
    assert int((used_mask(s.q, s.dq) & inner(EDGE_S + dt)).sum()) <= n_used < rep.samples
    assert n_used <= int((used_mask(s.q, s.dq) & inner(EDGE_S - dt)).sum())
    assert rep.as_dict()["samples"]["used"] == rep.used_samples
