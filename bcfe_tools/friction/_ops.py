"""Backend dispatch: the same law evaluates on numpy arrays/floats or casadi SX/MX/DM."""
from __future__ import annotations

import numpy as np


def ops(x):
    """Return (exp, fabs, tanh, sqrt) for the backend of ``x``."""
    mod = type(x).__module__
    if mod.startswith("casadi"):
        import casadi as ca

        return ca.exp, ca.fabs, ca.tanh, ca.sqrt
    return np.exp, np.abs, np.tanh, np.sqrt


def smooth_sign(x, eps: float):
    """sign(x) smoothed as tanh(x/eps); eps [rad/s] -> 0 gives sign. Used only inside NLPs."""
    _, _, tanh, _ = ops(x)
    return tanh(x / eps)
