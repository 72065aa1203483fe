"""Inverse dynamics of a whole log at once: RNEA over the rows of (T, n) arrays."""
from __future__ import annotations

import numpy as np

from bcfe_tools.control import _rigid
from bcfe_tools.dynamics import RigidBody


def inverse_dynamics_rows(rb: RigidBody, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
    """RNEA τ = M q̈ + C q̇ + g [N m] of every row of (T, n) arrays [rad, rad/s, rad/s²]: by the
    numba rigid-body terms the controller runs where they represent the model (one compiled
    call, ≈3× pinocchio's per-row call on the Indy7), else by pinocchio row by row."""
    if _rigid.supported(rb.model) is not None:
        return rb.inverse_dynamics_batch(q, dq, ddq)
    try:
        RB = _rigid.pack(rb.model, rb.tcp_id)
    except ValueError:  # a TCP frame the packed terms cannot hold (on the base)
        return rb.inverse_dynamics_batch(q, dq, ddq)
    n = rb.n
    out = np.empty((np.shape(q)[0], n))
    _rigid.inverse_dynamics_rows(RB, *(np.ascontiguousarray(a, dtype=float) for a in (q, dq, ddq)), out,
                                 np.zeros((n, n)), np.zeros(n), np.zeros((6, n)), np.zeros(6), np.zeros(3),
                                 np.zeros((3, 3)))
    return out
