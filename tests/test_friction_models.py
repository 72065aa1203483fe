"""The friction model registry: every model's law agrees on numpy and casadi, its vector and
TOML forms round-trip, and the asymmetric model behaves as a per-direction static model."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from bcfe_tools.errors import ConfigError
from bcfe_tools.friction import MODELS, AsymmetricParams, StaticParams, static_friction

EXAMPLES = {
    "static": (20.0, 111.0, 0.52),
    "lugre": (5.0, 7.0, 0.02, 1e4, 50.0, 8.0),
    "asymmetric": (3.0, 10.0, 0.4, 3.6, 12.0, 0.3),
}
V = np.linspace(-1.0, 1.0, 41)


def test_every_model_has_an_example_and_a_unique_kernel_code():
    """The registry holds the three models, each with its own non-zero kernel code."""
    assert set(MODELS) == set(EXAMPLES)
    codes = [m.kernel_code for m in MODELS.values()]
    assert len(set(codes)) == len(codes) and 0 not in codes


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_numpy_and_casadi_give_the_same_steady_state(name):
    """steady_state on a casadi parameter vector, evaluated, equals the numpy law on the params object."""
    m = MODELS[name]
    p = m.unflatten(EXAMPLES[name])
    x = ca.SX.sym("x", len(m.parameters))
    vel = ca.SX.sym("v")
    f = ca.Function("f", [vel, x], [m.steady_state(vel, x)])
    got = np.array([float(f(v, m.flatten(p))) for v in V])
    np.testing.assert_allclose(got, m.steady_state(V, p), rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(p.steady_state(V), m.steady_state(V, p.as_dict()), rtol=0, atol=0)


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_vector_and_toml_forms_round_trip(name):
    """flatten/unflatten and to_toml/from_toml give back the same parameters; names carry units."""
    m = MODELS[name]
    p = m.unflatten(EXAMPLES[name])
    assert m.unflatten(m.flatten(p)) == p
    assert m.from_toml(m.to_toml(p)) == p and m.to_toml(p)["model"] == name
    assert all(par.unit for par in m.parameters) and m.names == tuple(p.as_dict())


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_out_of_range_parameters_are_refused(name):
    """A value below a parameter's lower bound raises ValueError naming the model."""
    m = MODELS[name]
    vals = list(EXAMPLES[name])
    vals[0] = -1.0
    with pytest.raises(ValueError, match=name):
        m.unflatten(vals)


def test_asymmetric_with_equal_directions_is_the_static_model():
    """Equal per-direction parameters give the paper's static model exactly."""
    sym = AsymmetricParams(20.0, 111.0, 0.52, 20.0, 111.0, 0.52)
    np.testing.assert_array_equal(sym.steady_state(V), StaticParams(20.0, 111.0, 0.52).steady_state(V))
    np.testing.assert_array_equal(sym.steady_state(V), static_friction(V, 20.0, 111.0, 0.52))


def test_asymmetric_uses_each_directions_parameters():
    """q̇ > 0 follows (Fc⁺, Fv1⁺, Fv2⁺), q̇ < 0 follows (Fc⁻, Fv1⁻, Fv2⁻) with the sign of q̇; 0 at rest."""
    p = AsymmetricParams(*EXAMPLES["asymmetric"])
    pos, neg = StaticParams(3.0, 10.0, 0.4), StaticParams(3.6, 12.0, 0.3)
    np.testing.assert_allclose(p.steady_state(V[V > 0]), pos.steady_state(V[V > 0]), rtol=1e-15)
    np.testing.assert_allclose(p.steady_state(V[V < 0]), neg.steady_state(V[V < 0]), rtol=1e-15)
    assert p.steady_state(np.array([0.0]))[0] == 0.0
    assert p.steady_state(-0.5) < -pos.steady_state(0.5)  # more friction in the negative direction


def test_asymmetric_model_in_bcfe_toml(tmp_path):
    """An asymmetric joint is written to and read from bcfe.toml; a bad value names its key."""
    from bcfe_tools.config import default_config, load_config, save_config

    cfg = default_config("indy7")
    fr = dict(cfg.friction)
    fr["joint2"] = AsymmetricParams(*EXAMPLES["asymmetric"])
    path = save_config(cfg.replace(friction=fr), tmp_path / "bcfe.toml")
    assert 'model = "asymmetric"' in path.read_text() and "Fv2_neg = 0.3" in path.read_text()
    assert load_config(path).friction["joint2"] == fr["joint2"]
    path.write_text(path.read_text().replace("Fv2_neg = 0.3", "Fv2_neg = 0.0"))
    with pytest.raises(ConfigError, match=r"key 'friction.joint2.Fv2_neg': out of range value 0 \(expected > 0\)"):
        load_config(path)
