"""Backend dispatch: the same law evaluates on numpy arrays/floats or casadi SX/MX/DM."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np

_NUMPY = SimpleNamespace(exp=np.exp, expm1=np.expm1, fabs=np.abs, tanh=np.tanh, sqrt=np.sqrt, sign=np.sign,
                         where=np.where)


def is_casadi(*xs) -> bool:
    """True when any argument is a casadi SX/MX/DM."""
    return any(type(x).__module__.startswith("casadi") for x in xs)


def backend(*xs) -> SimpleNamespace:
    """exp, expm1, fabs, tanh, sqrt, sign, where for the backend of the arguments (casadi if any is)."""
    if is_casadi(*xs):
        import casadi as ca

        return SimpleNamespace(exp=ca.exp, expm1=ca.expm1, fabs=ca.fabs, tanh=ca.tanh, sqrt=ca.sqrt, sign=ca.sign,
                               where=ca.if_else)
    return _NUMPY
