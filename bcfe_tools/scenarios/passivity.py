"""Passivity evidence at the contact port: the energy the environment (plate
and push) exchanges with the robot, against the energy the robot had stored when it began.

    E(t) = ∫_{t0}^{t} P dt,   P = Σ_contacts f_c · v_c + F_push · v_TCP

with f_c the full plate contact force on the robot (normal and friction) and v_c the
velocity of the robot body's point at the contact, F_push the push and v_TCP the velocity of
the point it acts on — :meth:`bcfe_tools.plant.Plant.port_power`, recorded per tick in
``Trace.port_power``. E > 0: the environment put energy into the robot; E < 0: the robot
delivered energy to the environment. A port is passive (for the storage S below) only if
E(t) ≥ −S(t0) for all t ≥ t0; ``*_margin_j`` = min E + S(t0).

S is the mechanical storage of the closed loop the controller shapes, ½ q̇ᵀM(q)q̇ + ½ eᵀΛ(q)K e
with K = M_d⁻¹K_d (kinetic energy, and the task-space spring of eq. (8) as the arm feels it:
the inverse dynamics make Λ(ë + M_d⁻¹B_d ė + M_d⁻¹K_d e) = F, with Λ = (J M⁻¹ Jᵀ)⁻¹ the TCP's
operational-space inertia and e = (p_d − p, log(R_d Rᵀ)) from the true pose), from the
measured q, q̇ and the rigid-body model. The NRIC's internal states (its integral, the nominal
plant) may hold more; a margin < 0 says the robot returned more than this storage.

Three ports are reported: the plate alone from the first plate contact (with its friction
part: sliding work the moving reference drives, which only the robot can supply), the push
alone from the push's start (the reference is constant then: the clean passivity test),
and both together from the first contact (``port_energy_*``, ``stored_energy_j``,
``passivity_margin_j``).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

#: Columns of ``Trace.port_power`` [W]: plate (all), plate's tangential (friction) part, push.
PLATE, PLATE_TANGENTIAL, PUSH = 0, 1, 2


class PortEnergy(NamedTuple):
    """One run's port energies [J] and times [s]; None where the port never engaged.

    t0_s: first contact of plate or push; port_energy_min_j / _end_j: min and final E of both
    ports from t0; stored_energy_j: S(t0); passivity_margin_j = min E + S(t0).
    plate_t0_s, plate_energy_min_j, plate_energy_end_j: the plate alone from its first
    contact; plate_friction_energy_j: the tangential (friction) part of plate_energy_end_j;
    plate_stored_energy_j, plate_passivity_margin_j: S and margin at plate_t0_s.
    push_t0_s … push_passivity_margin_j: the same for the push alone from its start.
    """

    t0_s: float | None
    port_energy_min_j: float | None
    port_energy_end_j: float | None
    stored_energy_j: float | None
    passivity_margin_j: float | None
    plate_t0_s: float | None = None
    plate_energy_min_j: float | None = None
    plate_energy_end_j: float | None = None
    plate_friction_energy_j: float | None = None
    plate_stored_energy_j: float | None = None
    plate_passivity_margin_j: float | None = None
    push_t0_s: float | None = None
    push_energy_min_j: float | None = None
    push_energy_end_j: float | None = None
    push_stored_energy_j: float | None = None
    push_passivity_margin_j: float | None = None


class _Port(NamedTuple):
    t0: float
    e_min: float
    e_end: float
    stored: float


def _port(t: np.ndarray, power: np.ndarray, stored, k_first: int | None) -> _Port | None:
    """E from the start of the step ending at tick ``k_first`` (power[k] is the mean power over
    (t[k-1], t[k]]), its min and end, and S at that start."""
    if k_first is None:
        return None
    k0 = max(k_first - 1, 0)
    E = np.concatenate([[0.0], np.cumsum(power[k0 + 1:] * np.diff(t[k0:]))])
    return _Port(float(t[k0]), float(E.min()), float(E[-1]), float(stored(k0)))


def _first(mask: np.ndarray) -> int | None:
    return int(np.argmax(mask)) if mask.any() else None


def port_energy(t: np.ndarray, port_power: np.ndarray, stored) -> PortEnergy:
    """The :class:`PortEnergy` of one run.

    t (T,) [s]; port_power (T, 3) [W] (columns :data:`PLATE`, :data:`PLATE_TANGENTIAL`,
    :data:`PUSH`; row k the mean over the step ending at t[k]); stored: tick k → S [J]
    (:func:`storage`).
    """
    t = np.asarray(t, dtype=float)
    P = np.asarray(port_power, dtype=float)
    if len(t) < 2:
        return PortEnergy(None, None, None, None, None)
    plate_on, push_on = P[:, PLATE] != 0.0, P[:, PUSH] != 0.0
    both = _port(t, P[:, PLATE] + P[:, PUSH], stored, _first(plate_on | push_on))
    plate = _port(t, P[:, PLATE], stored, _first(plate_on))
    push = _port(t, P[:, PUSH], stored, _first(push_on))
    out: dict = {}
    if both is not None:
        out.update(t0_s=both.t0, port_energy_min_j=both.e_min, port_energy_end_j=both.e_end,
                   stored_energy_j=both.stored, passivity_margin_j=both.e_min + both.stored)
    else:
        out.update(t0_s=None, port_energy_min_j=None, port_energy_end_j=None, stored_energy_j=None,
                   passivity_margin_j=None)
    if plate is not None:
        tan = _port(t, P[:, PLATE_TANGENTIAL], stored, _first(plate_on))
        out.update(plate_t0_s=plate.t0, plate_energy_min_j=plate.e_min, plate_energy_end_j=plate.e_end,
                   plate_friction_energy_j=tan.e_end, plate_stored_energy_j=plate.stored,
                   plate_passivity_margin_j=plate.e_min + plate.stored)
    if push is not None:
        out.update(push_t0_s=push.t0, push_energy_min_j=push.e_min, push_energy_end_j=push.e_end,
                   push_stored_energy_j=push.stored, push_passivity_margin_j=push.e_min + push.stored)
    return PortEnergy(**out)


def storage(body, K, q: np.ndarray, dq: np.ndarray, p: np.ndarray, R: np.ndarray,
            p_des: np.ndarray, R_des: np.ndarray):
    """tick k → S = ½ q̇ᵀMq̇ + ½ eᵀΛK e [J] (module docstring).

    body: a :class:`~bcfe_tools.dynamics.RigidBody`; K (6,) = M_d⁻¹K_d of eq. (8) [1/s²]; q, dq (T, n) measured; p (T, 3), R (T, 3, 3) true TCP pose; p_des (T, 3);
    R_des (3, 3).
    """
    from scipy.spatial.transform import Rotation

    K = np.asarray(K, dtype=float)

    def S(k: int) -> float:
        M = body.mass_matrix(q[k])
        J = body.tcp_jacobian(q[k])
        lam = np.linalg.pinv(J @ np.linalg.solve(M, J.T))
        e = np.concatenate([p_des[k] - p[k], Rotation.from_matrix(R_des @ R[k].T).as_rotvec()])
        return 0.5 * float(dq[k] @ M @ dq[k]) + 0.5 * float(e @ lam @ (K * e))

    return S
