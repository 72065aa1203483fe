"""The numba pieces of the tick agree with independent implementations (pinocchio, numpy)."""
from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bcfe_tools.config import BoundTable
from bcfe_tools.control import _kernels as kern
from bcfe_tools.control.feedforward import friction_feedforward, pack_friction
from bcfe_tools.friction import MODELS, StaticParams
from bcfe_tools.friction.kernel import friction_ff


def _rotations(rng, k):
    out = [np.eye(3), pin.exp3(np.array([np.pi, 0, 0])), pin.exp3(np.array([0, 0, np.pi - 1e-7]))]
    for _ in range(k):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = rng.choice([rng.uniform(0, np.pi), rng.uniform(0, 1e-6), np.pi - rng.uniform(0, 1e-3)])
        out.append(pin.exp3(axis * angle))
    return out


def test_log3_matches_pinocchio():
    """The kernel's SO(3) log agrees with pin.log3 for 500 seeded rotations, near 0 and π included."""
    rng = np.random.default_rng(5)
    out = np.empty(3)
    for R in _rotations(rng, 500):
        kern.log3(R, out)
        ref = pin.log3(R)
        if np.linalg.norm(ref) > np.pi - 1e-6:  # at π, ±axis are the same rotation
            np.testing.assert_allclose(pin.exp3(out), R, atol=1e-9)
        else:
            np.testing.assert_allclose(out, ref, atol=1e-9)


def test_cholesky_solve_matches_numpy():
    """Cholesky factor and solve reproduce numpy.linalg.solve and sqrt(det A) on random SPD systems."""
    rng = np.random.default_rng(6)
    for m in (1, 3, 6):
        B = rng.normal(size=(m, m))
        A = B @ B.T + m * np.eye(m)
        b = rng.normal(size=m)
        L, x = np.zeros((m, m)), np.empty(m)
        w = kern.cholesky(A, L)
        kern.cho_solve(L, b, x)
        np.testing.assert_allclose(x, np.linalg.solve(A, b), rtol=1e-10)
        np.testing.assert_allclose(w, np.sqrt(np.linalg.det(A)), rtol=1e-10)


def test_cholesky_flags_an_indefinite_matrix():
    """A matrix with a negative eigenvalue returns −1 (not positive definite)."""
    assert kern.cholesky(np.diag([1.0, -1.0]), np.zeros((2, 2))) == -1.0


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(0.0, 5.0), min_size=1, max_size=6, unique=True),
       st.lists(st.floats(0.0, 100.0), min_size=6, max_size=6),
       st.floats(0.0, 10.0))
def test_bound_interpolation_matches_bound_table(vel, vals, x):
    """The kernel's piecewise-linear bound equals BoundTable.evaluate (numpy.interp), flat outside."""
    vel = np.sort(np.asarray(vel))
    tab = BoundTable(vel, np.asarray(vals[: len(vel)]))
    B = np.vstack([tab.velocity, tab.value])  # one joint: breakpoints row, values row
    assert kern.interp_bound(B, len(vel), 0, x) == pytest.approx(float(tab.evaluate(x)), rel=1e-12, abs=1e-12)


def test_friction_kernel_matches_the_friction_laws():
    """The kernel's feed-forward of every registered model (its example in
    tests/test_friction_models.py) equals the numpy friction laws; a joint without a model gets 0."""
    from test_friction_models import EXAMPLES

    fr = {name: MODELS[name].unflatten(EXAMPLES[name]) for name in MODELS} | {"none": None}
    names = tuple(fr)
    codes, par = pack_friction(fr, names)
    width = 0.01
    for v in np.linspace(-0.5, 0.5, 101):
        ref = friction_feedforward(np.full(len(names), v), fr, names, width)
        got = [friction_ff(codes[i], par[:, i], v, width) for i in range(len(names))]
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12)
        assert got[-1] == 0.0
    # far from zero the smoothing is gone: the law itself
    assert friction_feedforward(np.full(len(names), 0.3), fr, names, width)[0] == pytest.approx(
        float(fr["static"].steady_state(0.3)), rel=1e-9)


def test_feedforward_is_continuous_through_zero_velocity():
    """The smoothed sign makes τ̂_f pass through 0 at q̇ = 0 with no jump larger than the width allows."""
    fr = {"a": StaticParams(20.0, 111.0, 0.52)}
    v = np.linspace(-1e-3, 1e-3, 201)
    f = np.array([friction_feedforward(np.array([x]), fr, ("a",), 0.01)[0] for x in v])
    assert f[100] == 0.0
    slope = 20.0 / 0.01 + 111.0 / 0.52  # Fc/width + Fv1/Fv2 [N m s/rad]
    assert np.max(np.abs(np.diff(f))) <= slope * (v[1] - v[0])
