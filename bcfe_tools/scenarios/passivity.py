"""Passivity evidence at the contact port (issue 12 §6): the energy the environment (plate
and push) exchanges with the robot from the first contact on, against the energy the robot
had stored at that moment.

    E(t) = ∫_{t0}^{t} F_ext · v dt

with F_ext the force the environment exerts on the robot at the TCP [N] (the plate's normal
force, world +z, and the push) and v the TCP velocity [m/s]. E > 0: the environment put
energy into the robot; E < 0: the robot delivered energy to the environment. The port is
passive only if the robot never delivers more than it had stored at t0,
E(t) ≥ −E_stored(t0) for all t, where E_stored = ½ q̇ᵀ M(q) q̇ (its kinetic energy, from the
measured q, q̇ and the rigid-body model; gravity is compensated, so its potential is not
available at the port; the controller's virtual impedance energy at t0 is ½ eᵀ K_d e with
e ≈ 0 before the first contact and is not counted). Limits: the plate's tangential
(friction) force is not in the trace, so the sliding work on the plate is left out (it can
only take energy from the robot); v is the TCP's, the contact point's differs by the
held-fixed orientation only.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

#: Plate force above which the tool counts as in contact [N] (as the interaction windows).
CONTACT_N = 1.0


class PortEnergy(NamedTuple):
    """t0_s: first contact [s] (None: no contact); port_energy_min_j: min E(t) [J];
    port_energy_end_j: E at the end [J]; stored_energy_j: E_stored(t0) [J];
    passivity_margin_j = min E + E_stored [J] (≥ 0: passive at the port)."""

    t0_s: float | None
    port_energy_min_j: float | None
    port_energy_end_j: float | None
    stored_energy_j: float | None
    passivity_margin_j: float | None


def port_energy(t: np.ndarray, p: np.ndarray, plate_force: np.ndarray, push, q: np.ndarray,
                dq: np.ndarray, mass_matrix) -> PortEnergy:
    """E(t) of the module docstring for one run.

    t (T,) [s]; p (T, 3) TCP position [m]; plate_force (T,) normal force [N]; push: the
    scene's :class:`~bcfe_tools.plant.scene.Push` or None; q, dq (T, n) measured [rad],
    [rad/s]; mass_matrix: q → M(q) [kg m²].
    """
    f = np.zeros((len(t), 3))
    f[:, 2] = plate_force
    if push is not None:
        f += np.outer([push.scale(float(x)) for x in t], push.force)
    touching = (plate_force > CONTACT_N) | (np.linalg.norm(f, axis=1) > CONTACT_N)
    if len(t) < 3 or not touching.any():
        return PortEnergy(None, None, None, None, None)
    k0 = int(np.argmax(touching))
    v = np.gradient(p, t, axis=0)
    power = np.einsum("ij,ij->i", f, v)[k0:]
    tt = t[k0:]
    E = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(tt))])
    stored = 0.5 * float(dq[k0] @ mass_matrix(q[k0]) @ dq[k0])
    e_min = float(E.min())
    return PortEnergy(float(t[k0]), e_min, float(E[-1]), stored, e_min + stored)
