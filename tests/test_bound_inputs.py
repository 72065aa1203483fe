"""D14: the bound is never NaN or negative, whatever α or |q̇| it is given."""
from __future__ import annotations

import math

import numpy as np
import pytest

from bcfe_tools.config.controller import BoundTable, evaluate_bounds
from bcfe_tools.control import alpha_bound
from bcfe_tools.errors import ConfigError


@pytest.mark.parametrize("alpha", [math.nan, -1.0, -math.inf])
def test_alpha_bound_refuses_nan_and_negative(alpha):
    """alpha_bound(nan) and alpha_bound(-1) raise ConfigError instead of returning NaN or negative bounds."""
    with pytest.raises(ConfigError, match="alpha"):
        alpha_bound(alpha, 6)


def test_alpha_bound_allows_zero_and_infinity():
    """α = 0 (the estimator) and α = ∞ (plain NRIC) are valid bounds."""
    assert np.all(alpha_bound(0.0, 6) == 0) and np.all(np.isinf(alpha_bound(math.inf, 6)))
    np.testing.assert_array_equal(alpha_bound(10.0, 6), [10, 10, 10, 5, 5, 5])


def test_bound_table_at_unknown_or_negative_speed():
    """evaluate(nan) is the table's smallest bound (conservative), a negative speed counts as its magnitude."""
    t = BoundTable(np.array([0.0, 1.0]), np.array([5.0, 2.0]))
    assert t.evaluate(math.nan) == 2.0 and t.evaluate(-0.5) == t.evaluate(0.5) == 3.5
    np.testing.assert_array_equal(t.evaluate(np.array([math.nan, 0.5, -2.0])), [2.0, 3.5, 2.0])
    np.testing.assert_array_equal(evaluate_bounds((t, t), np.array([math.nan, 0.0])), [2.0, 5.0])
