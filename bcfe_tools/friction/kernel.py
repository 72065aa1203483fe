"""The friction laws in the tick's (numba) form: :func:`friction_ff` evaluates joint i's
model from its kernel code and its (N_KERNEL_PARAMS,) numbers (``model.kernel_params``).

Each model holds its ``kernel(p, v, s)`` in plain Python (``math`` only). The bundled
models' kernels are compiled here into :func:`friction_ff` (cached on disk); a dispatch over
every registered model, models registered from outside bcfe included, is built by
:func:`friction_ff_for` (compiled in the process, not cached: the tick's kernels are then
recompiled around it, :func:`bcfe_tools.control._kernels.evaluate_models`).
tests/test_friction_models.py checks every registered model against its numpy law.
"""
from __future__ import annotations

import math
from collections.abc import Iterable

from numba import njit

from bcfe_tools.friction import asymmetric, lugre, static

NONE = 0  # kernel code of "no feed-forward"
_static = njit(cache=True)(static.kernel)
_lugre = njit(cache=True)(lugre.kernel)
_asymmetric = njit(cache=True)(asymmetric.kernel)
BUNDLED_CODES = frozenset((static.MODEL.kernel_code, lugre.MODEL.kernel_code, asymmetric.MODEL.kernel_code))


@njit(cache=True)
def friction_ff(code, p, v, width):
    """Friction feed-forward τ̂_f [N m] at velocity v [rad/s], sign smoothed as tanh(v/width);
    ``code`` a model's kernel_code (0: none), ``p`` its kernel parameters; NaN for a code
    it does not know (the tick then latches a fault)."""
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


def friction_ff_for(models: Iterable) -> object:
    """A :func:`friction_ff` (same signature, same result for the bundled models) that
    dispatches to every model of ``models`` (:class:`~bcfe_tools.friction.FrictionModel`) by
    its ``kernel_code``: one ``if code == …`` per model, generated and compiled here."""
    ns = {"math": math, "NONE": NONE}
    lines = ["def friction_ff(code, p, v, width):", "    if code == NONE:", "        return 0.0",
             "    s = math.tanh(v / width)"]
    for m in sorted(models, key=lambda m: m.kernel_code):
        ns[f"_k{m.kernel_code}"] = njit(m.kernel)
        lines += [f"    if code == {int(m.kernel_code)}:", f"        return _k{m.kernel_code}(p, v, s)"]
    lines.append("    return math.nan")
    exec("\n".join(lines), ns)  # noqa: S102 - the source above, from kernel codes (ints) only
    return njit(ns["friction_ff"])
