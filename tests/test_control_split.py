"""The λ law of eq. (10): properties of split_compensation (hypothesis) and of the α·w bound."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from bcfe_tools.control import alpha_bound, split_compensation

N = st.integers(1, 8)
finite = st.floats(-1e4, 1e4, allow_nan=False, allow_infinity=False)
nonneg = st.floats(0.0, 1e4, allow_nan=False, allow_infinity=False)


@st.composite
def tau_and_bound(draw, bound_elems=nonneg):
    n = draw(N)
    tau = draw(arrays(np.float64, n, elements=finite))
    bound = draw(arrays(np.float64, n, elements=bound_elems))
    return tau, bound


@settings(max_examples=300, deadline=None)
@given(tau_and_bound())
def test_real_share_never_exceeds_the_bound(tb):
    """|to_real_i| ≤ bound_i for every joint."""
    tau, bound = tb
    to_real, _ = split_compensation(tau, bound)
    assert np.all(np.abs(to_real) <= bound)


@settings(max_examples=300, deadline=None)
@given(tau_and_bound())
def test_shares_sum_to_the_auxiliary_input(tb):
    """to_real + to_nominal = tau_a (to rounding of one subtraction)."""
    tau, bound = tb
    to_real, to_nominal = split_compensation(tau, bound)
    np.testing.assert_allclose(to_real + to_nominal, tau, rtol=1e-15, atol=1e-12)


@settings(max_examples=300, deadline=None)
@given(tau_and_bound())
def test_within_the_bound_all_goes_to_the_real_plant(tb):
    """Where |tau_a_i| ≤ bound_i, to_real_i = tau_a_i exactly and to_nominal_i = 0 (λ_i = 0)."""
    tau, bound = tb
    to_real, to_nominal = split_compensation(tau, bound)
    inside = np.abs(tau) <= bound
    assert np.array_equal(to_real[inside], tau[inside])
    assert np.all(to_nominal[inside] == 0)


@settings(max_examples=300, deadline=None)
@given(tau_and_bound())
def test_signs_are_preserved(tb):
    """Both shares have the sign of tau_a (or are zero)."""
    tau, bound = tb
    to_real, to_nominal = split_compensation(tau, bound)
    assert np.all(to_real * tau >= 0)
    assert np.all(to_nominal * tau >= 0)


@settings(max_examples=300, deadline=None)
@given(tau_and_bound())
def test_lambda_matches_the_paper_formula(tb):
    """λ_i = 0 inside the bound and 1 − f_i/|tau_a_i| outside, as printed after eq. (10)."""
    tau, bound = tb
    split = split_compensation(tau, bound)
    outside = np.abs(tau) > bound
    expected = np.where(outside, 1 - bound / np.where(outside, np.abs(tau), 1.0), 0.0)
    np.testing.assert_allclose(split.lam, expected, rtol=1e-9, atol=1e-12)
    assert np.all((split.lam >= 0) & (split.lam <= 1))


@settings(max_examples=100, deadline=None)
@given(arrays(np.float64, st.integers(1, 8), elements=finite))
def test_zero_bound_sends_nothing_to_the_real_plant(tau):
    """A zero bound gives to_real = 0 and to_nominal = tau_a (the estimator, Λ = I)."""
    to_real, to_nominal = split_compensation(tau, np.zeros_like(tau))
    assert np.all(to_real == 0)
    assert np.array_equal(to_nominal, tau)


@settings(max_examples=100, deadline=None)
@given(arrays(np.float64, st.integers(1, 8), elements=finite))
def test_infinite_bound_is_plain_nric(tau):
    """An infinite bound gives to_real = tau_a and to_nominal = 0 (Λ = 0)."""
    to_real, to_nominal = split_compensation(tau, np.full_like(tau, np.inf))
    assert np.array_equal(to_real, tau)
    assert np.all(to_nominal == 0)


@pytest.mark.parametrize("bad", [-1.0, np.nan])
def test_negative_or_nan_bound_is_rejected(bad):
    """A negative or NaN bound raises ValueError naming the requirement."""
    with pytest.raises(ValueError, match="≥ 0"):
        split_compensation(np.ones(3), np.array([1.0, bad, 1.0]))


def test_alpha_bound_is_the_papers_weighting():
    """α·w uses w = (1, 1, 1, 0.5, 0.5, 0.5) on six joints."""
    np.testing.assert_array_equal(alpha_bound(15.0, 6), [15, 15, 15, 7.5, 7.5, 7.5])
