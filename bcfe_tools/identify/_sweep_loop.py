"""The simulated sweep's ticks as one compiled call per block (:func:`run_ticks`): the sweep
controller's law, the plant's control period and the recording of the logged signals into
preallocated rows, MuJoCo's ``mj_step`` called by address.

Per tick, from the measurement (q, q̇) [rad, rad/s] and g(q) [N m] (the numba rigid-body
terms at q̇ = 0, :func:`bcfe_tools.control._rigid.rigid_body`), one of three laws
(:mod:`.sweep`, :class:`.tuning.PlateauLoop`):

- ``PID``: τ = g + Kp e + Kd ė, τ_k += I + J_kk q̈_ref, I += Ki e_k dt, I → −I at a reversal
  of q̇_ref (the plateaus and the damping check's probes);
- ``PD``: τ = g + Kp (q_ref − q) − Kd q̇ (moves, holds);
- ``RELEASE``: the PD, with τ_k = g_k + the presliding torque ramp.

then :func:`bcfe_tools.plant._kernels.plant_step` (the kernel :meth:`Plant.step` calls) and
the measurement's row of t, q, q̇, τ, temperature. The Python loop of :mod:`.sweep` computes
the same laws with the same g (:class:`Gravity`) in the same order, so both loops give the
same numbers (tests/test_identify_sweep_loop.py).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from bcfe_tools.control import _rigid
from bcfe_tools.plant import _kernels as pk

PID, PD, RELEASE = 0, 1, 2
# LS (float64): the PID's integral I [N m] and the reference's last non-zero direction [-]
LS_INTEG, LS_DIR = 0, 1
# PST (float64): Plant.counters(): [tick, noise row, ...]
ST_TICK, ST_NOISE = 0, 1
# return status of run_ticks
DONE, BAD_COMMAND = 0, 1


class Gravity:
    """g(q) [N m] (n,) of a pinocchio model from :func:`bcfe_tools.control._rigid.rigid_body`
    at q̇ = 0 (agrees with pinocchio's ``computeGeneralizedGravity`` to rounding). ``RB`` and
    the scratch arrays are what :func:`run_ticks` takes; calling the object returns a new array."""

    def __init__(self, model, frame_id: int) -> None:
        self.RB = _rigid.pack(model, frame_id)
        n = model.nv
        self.zero = np.zeros(n)
        self.M, self.g = np.zeros((n, n)), np.zeros(n)
        self.J, self.Jdq, self.p, self.R = np.zeros((6, n)), np.zeros(6), np.zeros(3), np.zeros((3, 3))

    @classmethod
    def of(cls, rb) -> "Gravity | None":
        """The numba gravity of a :class:`~bcfe_tools.dynamics.RigidBody`, or None where
        :func:`~bcfe_tools.control._rigid.packed` cannot represent its model."""
        return None if _rigid.packed(rb.model, rb.tcp_id) is None else cls(rb.model, rb.tcp_id)

    def scratch(self) -> tuple:
        return self.RB, self.zero, self.M, self.g, self.J, self.Jdq, self.p, self.R

    def __call__(self, q: np.ndarray) -> np.ndarray:
        q = np.ascontiguousarray(q, dtype=float)
        _rigid.rigid_body(self.RB, q, self.zero, False, self.M, self.g, self.J, self.Jdq, self.p, self.R)
        return self.g.copy()


@njit(cache=True)
def run_ticks(j0, j1, mode, k, qref, dqref, ddqref, ramp, q_ref, kp, kd, ki, jk, LS,
              RB, zero, M, g, J, Jdq, p, R, tau,
              PP, PF, PS, noise, delay, meas, MJ, PST,
              row0, T, Q, DQ, TAU, TEMP, aux):
    """Ticks j0 … j1 − 1 of a phase (its reference rows qref, dqref, ddqref [rad, rad/s,
    rad/s²] of joint k, the ramp [N m] for RELEASE) → (j, status): the first tick not done and
    DONE, or BAD_COMMAND (the plant got a non-finite command in tick j − 1).

    q_ref (n,) [rad]: the held reference of every joint (entry k replaced by qref[j] under PID
    and PD); kp, kd (n,), ki, jk: the gains and J_kk; LS: the PID's state, updated. meas (1, 4,
    n): the current measurement, replaced by each plant step's; PST: the plant's counters (the
    noise block must hold a row for every tick). Tick j records row row0 + j of T, Q, DQ, TAU,
    TEMP (after the step) and, under PID, |τ_k − g_k| [N m] into aux.
    """
    n = q_ref.shape[0]
    dtc = PF[pk.F_DTC]
    tick = int(PST[ST_TICK])
    for j in range(j0, j1):
        qm = meas[0, 0]
        dqm = meas[0, 1]
        _rigid.rigid_body(RB, qm, zero, False, M, g, J, Jdq, p, R)
        if mode == PID:
            q_ref[k] = qref[j]
            dq_r = dqref[j]
            d = np.sign(dq_r)
            if d != 0 and LS[LS_DIR] != 0 and d != LS[LS_DIR]:
                LS[LS_INTEG] = -LS[LS_INTEG]
            if d != 0:
                LS[LS_DIR] = d
            LS[LS_INTEG] += ki * (q_ref[k] - qm[k]) * dtc
            for i in range(n):
                de = -dqm[i]
                if i == k:
                    de += dq_r
                tau[i] = g[i] + kp[i] * (q_ref[i] - qm[i]) + kd[i] * de
            tau[k] += LS[LS_INTEG] + jk * ddqref[j]
            aux[row0 + j] = abs(tau[k] - g[k])
        else:
            if mode == PD:
                q_ref[k] = qref[j]
            for i in range(n):
                tau[i] = g[i] + kp[i] * (q_ref[i] - qm[i]) - kd[i] * dqm[i]
            if mode == RELEASE:
                tau[k] = g[k] + ramp[j]
        kn = int(PST[ST_NOISE])
        PST[ST_NOISE] = kn + 1
        bad = pk.plant_step(tau, PP, PF, PS, noise, kn, delay, meas, 0, MJ)
        tick += 1
        PST[ST_TICK] = tick
        r = row0 + j
        T[r] = tick * dtc
        for i in range(n):
            Q[r, i] = meas[0, 0, i]
            DQ[r, i] = meas[0, 1, i]
            TAU[r, i] = meas[0, 2, i]
            TEMP[r, i] = meas[0, 3, i]
        if bad:
            return j + 1, BAD_COMMAND
    return j1, DONE
