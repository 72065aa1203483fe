"""The pose term of the bound: the friction a joint meets away from its sweep pose.

The identification sweeps one pose per joint at constant velocity, and its residuals are
what the statistical table g_i bounds (:mod:`.fit`). A motion in other poses meets two
friction effects the sweep cannot show (docs/identify.md, pose bias flag):

- the load-dependent Coulomb level k |τ_L|: the plateau fits took k·L̄ (L̄ the sweep's mean
  link-side load, ``pose_bias.load``) into Fc, so at a load |τ_L| the model is off by
  k (|τ_L| − L̄), between −k L̄ and k (L_max − L̄) over the loads up to L_max;
- the reducer's position ripple: a joint swept about one position (``pose_bias.one_position``)
  measures the Coulomb level there, off its level elsewhere by up to ρ Fc.

Neither can be fitted from the one-pose data (both are functions of q_k there), so the term
takes the coefficients a real robot gives: k and ρ the typical harmonic-drive values identify
assumed for its pose bias flag (``pose_bias.assumed``: 2 % of the load, 4.5 % of Fc;
:data:`LOAD_COEFF` and :data:`RIPPLE` where the entry has none), L_max the largest
gravity load of the joint over its position range by the rigid-body model
(:func:`workspace_gravity_load`), L̄ and Fc from identify's ``pose_bias``:

    p_i = k · max(L_max,i − L̄_i, L̄_i)  +  ρ · Fc_i · [one_position_i]

added to the table after the margin: f_i(|q̇|) = margin · g_i(|q̇|) + p_i
(:func:`with_pose_term`). The inertial load (M q̈ + C q̇) is left out: at the paper's speeds it
is a small share of the gravity load. An unmodelled payload is not in L_max.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

#: Load-dependent Coulomb friction of a harmonic drive as a share of the transmitted load [-]:
#: identify's typical value (``bcfe_tools.identify.pose_bias.TYPICAL_LOAD_COEFF``; the layers keep
#: bounds from importing identify, tests/test_bounds_pose.py keeps the two equal).
LOAD_COEFF = 0.02
#: The reducer's position ripple of the Coulomb level, share of Fc [-] (identify's ``TYPICAL_RIPPLE``).
RIPPLE = 0.045
#: Configurations sampled over the joints' position ranges for :func:`workspace_gravity_load`.
WORKSPACE_SAMPLES = 20000


class PoseTerm(NamedTuple):
    """One joint's pose term [N m] and what it was computed from.

    Attributes:
        load_term: k · max(L_max − L̄, L̄) [N m]; ripple_term: ρ · Fc where the sweep ran about
            one position, else 0 [N m]; load_max: L_max [N m]; sweep_load: L̄ [N m] (0: no
            ``pose_bias`` in identification.json); fc: the Coulomb level the ripple share
            applies to [N m]; one_position: the sweep ran about one position (None: unknown);
            load_coeff: k [-]; ripple: ρ [-].
    """

    load_term: float
    ripple_term: float
    load_max: float
    sweep_load: float
    fc: float
    one_position: bool | None
    load_coeff: float = LOAD_COEFF
    ripple: float = RIPPLE

    @property
    def value(self) -> float:
        """p_i = load_term + ripple_term [N m]."""
        return self.load_term + self.ripple_term


def workspace_gravity_load(robot, samples: int = WORKSPACE_SAMPLES, seed: int = 0) -> np.ndarray:
    """max over q of |g_i(q)| [N m], (n,): the rigid-body model's gravity torque at ``samples``
    configurations drawn uniformly (seeded) within the joints' position limits (±π where a joint
    has none). A sampled maximum: it approaches the true one from below (on the Indy7 the
    20 000-sample value is within 1 % of 200 000 samples')."""
    from bcfe_tools.control._rigid import inverse_dynamics_rows
    from bcfe_tools.dynamics import RigidBody

    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    q = np.random.default_rng(seed).uniform(lo, hi, size=(int(samples), robot.n))
    body = RigidBody(robot)
    zero = np.zeros_like(q)
    g = inverse_dynamics_rows(body, q, zero, zero)  # τ = g(q) at q̇ = q̈ = 0
    return np.max(np.abs(g), axis=0)


def pose_term(load_max: float, pose_bias: dict | None, fc: float) -> PoseTerm:
    """The pose term of one joint (module docstring): ``load_max`` L_max [N m], ``pose_bias``
    identify's entry for the joint (``load`` L̄ [N m], ``fc`` [N m], ``one_position``, and
    ``load_coeff``, ``ripple`` [-] where identify stated what it assumed; None: L̄ = 0 and no
    ripple part, the sweep's positions unknown), ``fc`` the model's Coulomb level used when
    ``pose_bias`` has none [N m]."""
    pb = pose_bias or {}
    load_coeff = float(pb.get("load_coeff", LOAD_COEFF))
    ripple = float(pb.get("ripple", RIPPLE))
    sweep = float(pb.get("load", 0.0))
    fc = float(pb.get("fc", fc))
    one = bool(pb["one_position"]) if "one_position" in pb else None
    lt = load_coeff * max(float(load_max) - sweep, sweep, 0.0)
    rt = ripple * abs(fc) if one else 0.0
    return PoseTerm(lt, rt, float(load_max), sweep, fc, one, load_coeff, ripple)


def with_pose_term(table, term: float):
    """``table`` (a :class:`~bcfe_tools.config.BoundTable`) + ``term`` [N m] at every speed."""
    from bcfe_tools.config import BoundTable

    return BoundTable(np.asarray(table.velocity, float), np.asarray(table.value, float) + float(term))
