"""The casadi/IPOPT fits recover known parameters from synthetic data."""
from __future__ import annotations

import numpy as np
import pytest

from bcfe_tools.errors import FitError
from bcfe_tools.friction import lugre_steady_state, lugre_z_step, static_friction
from bcfe_tools.identify.fit_presliding import fit_presliding
from bcfe_tools.identify.fit_steady import fit_lugre_steady, fit_static

V = np.geomspace(0.005, 2.0, 12)
V = np.concatenate([V, -V])


def test_static_fit_recovers_parameters():
    """Noisy samples of the paper's static model give back Fc, Fv1, Fv2 within 2 %."""
    rng = np.random.default_rng(1)
    f = static_friction(V, 12.0, 70.0, 0.48) + rng.normal(0, 0.05, V.size)
    r = fit_static(V, f, "j")
    for k, true in (("Fc", 12.0), ("Fv1", 70.0), ("Fv2", 0.48)):
        assert abs(r.params[k] - true) / true < 0.02, (k, r.params)


def test_static_fit_escapes_a_poor_start():
    """A very small Fv2 (a start at Fv2 ~ 1 would lead IPOPT astray) is still found."""
    f = static_friction(V, 3.0, 10.0, 0.01)
    r = fit_static(V, f, "j")
    assert abs(r.params["Fv2"] - 0.01) / 0.01 < 0.01 and r.rms < 1e-6


def test_lugre_steady_fit_recovers_parameters():
    """Noisy samples of LuGre's steady state give back Fc, Fs, σ2 within 2 % and vs within 10 %."""
    rng = np.random.default_rng(2)
    f = lugre_steady_state(V, 5.0, 6.5, 0.03, 25.0) + rng.normal(0, 0.02, V.size)
    r = fit_lugre_steady(V, f, "j")
    for k, true, tol in (("Fc", 5.0, 0.02), ("Fs", 6.5, 0.02), ("sigma2", 25.0, 0.02), ("vs", 0.03, 0.1)):
        assert abs(r.params[k] - true) / true < tol, (k, r.params)


def test_stderr_covers_the_error():
    """The reported standard errors are consistent with the actual error (|error| < 4 σ)."""
    rng = np.random.default_rng(3)
    f = lugre_steady_state(V, 5.0, 6.5, 0.03, 25.0) + rng.normal(0, 0.05, V.size)
    r = fit_lugre_steady(V, f, "j")
    for k, true in (("Fc", 5.0), ("Fs", 6.5), ("sigma2", 25.0)):
        assert abs(r.params[k] - true) < 4 * r.stderr[k] + 1e-9, (k, r.params[k], r.stderr[k])


def test_too_few_plateaus_raise_fit_error():
    """Fewer plateaus than parameters need raise FitError naming joint and model."""
    with pytest.raises(FitError, match="joint 'wrist'.*static"):
        fit_static(V[:3], np.ones(3), "wrist")


def test_one_direction_fits_the_symmetric_model():
    """Plateaus in one direction only (negative here) give the symmetric model, without an offset."""
    v = -np.abs(V[:12])
    r = fit_lugre_steady(v, lugre_steady_state(v, 5, 6, 0.03, 2), "j")
    assert abs(r.params["Fc"] - 5) < 0.05 and abs(r.params["sigma2"] - 2) < 0.05
    s = fit_static(v, lugre_steady_state(v, 5, 6, 0.03, 2), "j")
    assert s.offset is None and not s.both_directions and s.params["Fc"] > 4


def test_solver_noise_is_clipped_into_the_bounds():
    """Data that pull Fc below zero give Fc = 0 exactly (IPOPT's bound relaxation gave -2e-8)."""
    f = np.sign(V) * (-0.05 + 3 * (1 - np.exp(-np.abs(V) / 0.5)))
    r = fit_static(V, f, "j", offset=False)
    assert r.params["Fc"] == 0.0 and all(val >= 0 for val in fit_lugre_steady(V, f, "j").params.values())


def test_offset_is_recovered_with_its_stderr():
    """A 0.2 N m torque offset on both directions is found within 3 standard errors, Fc unchanged."""
    rng = np.random.default_rng(3)
    f = static_friction(V, 1.0, 2.0, 0.3) + 0.2 + rng.normal(0, 0.01, V.size)
    r = fit_static(V, f, "j")
    assert abs(r.offset - 0.2) < 3 * r.offset_stderr + 1e-3
    assert 0 < r.offset_stderr < 0.02 and abs(r.params["Fc"] - 1.0) < 0.03


def _presliding(seed=0, s0=5e4, s1=300.0, J=3.0):
    """Torque ramp ±0.85 Fs on a LuGre joint of inertia J, simulated with 50 sub-steps per 1 ms."""
    rng = np.random.default_rng(seed)
    Fc, Fs, vs, s2, dt, sub = 20.0, 26.0, 0.02, 40.0, 1e-3, 50
    r = np.interp(np.arange(4000) * dt, [0, 1, 2, 3, 4], [0, 0.85 * Fs, 0, -0.85 * Fs, 0])
    q = v = z = 0.0
    qs = []
    for k in range(r.size):
        for _ in range(sub):
            zn, zd = lugre_z_step(z, v, dt / sub, Fc, Fs, vs, s0)
            v += (r[k] - (s0 * zn + s1 * zd + s2 * v)) / J * dt / sub
            q += v * dt / sub
            z = zn
        qs.append(q)
    res = 2 * np.pi / (65536 * 121)
    t = np.arange(r.size) * dt
    return t, np.round(np.array(qs) / res) * res, r + rng.normal(0, 0.05, r.size), dict(Fc=Fc, Fs=Fs, vs=vs, sigma2=s2)


def test_presliding_fit_recovers_sigma0():
    """σ0 of a finely simulated, quantised presliding ramp is recovered within 3 %; σ1 (weakly
    resolved by a slow ramp: it only damps the bristle) within a factor of two of the true 300."""
    t, q, f, steady = _presliding()
    r = fit_presliding([(t, q, f)], steady, "j")
    assert abs(r.params["sigma0"] - 5e4) / 5e4 < 0.03, r.params
    assert 150.0 < r.params["sigma1"] < 600.0, r.params


def test_presliding_without_segments_raises():
    """No presliding segment raises FitError naming the joint."""
    with pytest.raises(FitError, match="joint 'j1'.*presliding"):
        fit_presliding([], dict(Fc=1, Fs=1.2, vs=0.01, sigma2=1), "j1")


def test_weighted_lugre_steady_fit_equals_repeated_points():
    """fit_lugre_steady with integer weights equals the unweighted fit of the points repeated
    that many times (with and without the hump), and a hump seen only from above vs is not
    resolved by the stricter sample rule (speeds below 1 vs)."""
    from bcfe_tools.friction import lugre_steady_state
    from bcfe_tools.identify.fit_steady import fit_lugre_steady
    from bcfe_tools.identify.identifiability import stribeck_resolved

    rng = np.random.default_rng(5)
    v = np.concatenate([np.geomspace(0.005, 1.0, 14), -np.geomspace(0.005, 1.0, 14)])
    f = lugre_steady_state(v, 3.0, 4.0, 0.03, 8.0) + rng.normal(0, 0.02, v.size)
    w = rng.integers(1, 4, v.size)
    rep_v, rep_f = np.repeat(v, w), np.repeat(f, w)
    for no_hump in (False, True):
        a = fit_lugre_steady(v, f, "j", no_hump=no_hump, weights=w.astype(float))
        b = fit_lugre_steady(rep_v, rep_f, "j", no_hump=no_hump)
        for k in ("Fc", "Fs", "vs", "sigma2"):
            assert a.params[k] == pytest.approx(b.params[k], rel=1e-5, abs=1e-9), (no_hump, k)
        assert a.rms == pytest.approx(b.rms, rel=1e-5)
    fit = fit_lugre_steady(v, f, "j")
    assert stribeck_resolved(fit, v)[0]
    above = v[np.abs(v) > fit.params["vs"]]  # the same hump judged on data that see only its tail
    assert stribeck_resolved(fit, above, 2, "samples", speeds=2.0)[0]
    ok, why = stribeck_resolved(fit, above, 2, "samples", speeds=1.0)
    assert not ok and "0 samples slower than 1 vs" in why


def test_fit_result_gives_the_models_parameters():
    """A LuGre steady-state fit is a FitResult of model 'lugre': to_params() holds σ0, σ1 at
    their steady_hold until the presliding values are given; curve() is the law itself."""
    from bcfe_tools.friction import LugreParams

    f = lugre_steady_state(V, 5.0, 6.0, 0.03, 2.0)
    r = fit_lugre_steady(V, f, "j")
    assert r.model == "lugre" and r.part == "steady" and set(r.params) == {"Fc", "Fs", "vs", "sigma2"}
    p = r.to_params()
    assert isinstance(p, LugreParams) and (p.sigma0, p.sigma1) == (1.0, 0.0)
    full = r.to_params(sigma0=2e4, sigma1=80.0)
    assert (full.sigma0, full.sigma1, full.Fs) == (2e4, 80.0, r.params["Fs"])
    np.testing.assert_array_equal(r.curve(V), p.steady_state(V))
    assert np.max(np.abs(r.curve(V) - f)) < 1e-4


def test_the_fit_searches_where_the_model_says(monkeypatch):
    """fit_model takes its search range from the model's Parameter: the static model with
    Fv2's range starting at 200 × the slowest speed (1 rad/s) ends on that bound (at_bound)
    for data with Fv2 = 0.3 rad/s, and the verdict says Fv2 is not identified."""
    from dataclasses import replace

    from bcfe_tools.friction import MODELS, StaticParams
    from bcfe_tools.friction.base import MODELS_BY_PARAMS
    from bcfe_tools.identify.fit_steady import fit_model
    from bcfe_tools.identify.identifiability import assess_model

    static = MODELS["static"]
    monkeypatch.setitem(MODELS_BY_PARAMS, StaticParams, static)  # the copy below claims StaticParams: restored after
    narrow = replace(static, parameters=(*static.parameters[:2], replace(static.parameters[2], search=(200.0, 20.0))))
    f = static_friction(V, 3.0, 10.0, 0.3)
    wide, cut = fit_model(static, V, f, "j"), fit_model(narrow, V, f, "j")
    assert wide.at_bound == () and abs(wide.params["Fv2"] - 0.3) < 1e-3
    assert cut.at_bound == ("Fv2",) and cut.params["Fv2"] == pytest.approx(200.0 * 0.005, rel=1e-9)
    assert not assess_model(cut, V, f)["Fv2"].identified and assess_model(wide, V, f)["Fv2"].identified
