"""The friction laws in the tick's (numba) form: :func:`friction_ff` evaluates joint i's
model from its kernel code and its (N_KERNEL_PARAMS,) numbers (``model.kernel_params``).

Each model module holds its ``kernel(p, v, s)`` in plain Python (``math`` only); it is
compiled here. A new model adds one ``elif`` below with its ``kernel_code``
(tests/test_friction_models.py checks every registered model against its numpy law).
"""
from __future__ import annotations

import math

from numba import njit

from bcfe_tools.friction import asymmetric, lugre, static

NONE = 0  # kernel code of "no feed-forward"
_static = njit(cache=True)(static.kernel)
_lugre = njit(cache=True)(lugre.kernel)
_asymmetric = njit(cache=True)(asymmetric.kernel)


@njit(cache=True)
def friction_ff(code, p, v, width):
    """Friction feed-forward τ̂_f [N m] at velocity v [rad/s], sign smoothed as tanh(v/width);
    ``code`` a model's kernel_code (0: none), ``p`` its kernel parameters."""
    if code == NONE:
        return 0.0
    s = math.tanh(v / width)
    if code == 1:
        return _static(p, v, s)
    if code == 2:
        return _lugre(p, v, s)
    if code == 3:
        return _asymmetric(p, v, s)
    return math.nan
