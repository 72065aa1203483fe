"""The scenario loop's ticks as one compiled call per block (:func:`run_block`): target
look-up, the controller's task-space tick, the recording of every signal the metrics read
(TCP pose, plate force, port power: contacts read once per tick from MuJoCo's structs),
the push and the plant's control period, MuJoCo's C functions called by address.

Each piece is the kernel the Python loop of :func:`~bcfe_tools.scenarios.simulate.simulate`
calls (:func:`bcfe_tools.control._kernels.tick_task_rb`, :func:`bcfe_tools.plant._kernels.plant_step`,
:mod:`bcfe_tools.plant._contacts`), in the same order, so both loops give the same numbers.
"""
from __future__ import annotations

import numpy as np
from numba import carray, njit

from bcfe_tools.control import _kernels as ck
from bcfe_tools.plant import _contacts as pc
from bcfe_tools.plant import _kernels as pk

# PST (float64): the plant's counters the block advances
ST_TICK, ST_NOISE, ST_PUSH_ON, ST_PORT_TICK = range(4)
N_ST = 4
# PU (float64): the push (PU_ON = 0: none): its window (t0, t1) [s], start, duration, ramp [s], peak force [N]
PU_ON, PU_T0, PU_T1, PU_START, PU_DURATION, PU_RAMP, PU_FORCE = 0, 1, 2, 3, 4, 5, 6
N_PU = 9
# return status of run_block
DONE, CONTROLLER_CODE, BAD_COMMAND = 0, 1, 2


@njit(cache=True)
def push_scale(PU, t):
    """:meth:`bcfe_tools.plant.scene.Push.scale` of the packed push at t [s]."""
    s = t - PU[PU_START]
    if s <= 0 or s >= PU[PU_DURATION]:
        return 0.0
    ramp = PU[PU_RAMP]
    if ramp == 0:
        return 1.0
    return min(1.0, s / ramp, (PU[PU_DURATION] - s) / ramp)


@njit(cache=True)
def carray_qvel(MJ):
    """The plant's live q̇ (n,) from its MJ array."""
    return carray(pk._f64_ptr(MJ[pk.MJ_QVEL]), MJ[pk.MJ_N])


@njit(cache=True)
def run_block(k0, k1, steps, RB, CP, CB, CG, CX, Pg, Rg, Vg, Ag,
              PP, PF, PS, noise, delay, meas, MJ, CL, PST, PU, push_force, site_pos, com, xfrc,
              gid, geom_body, site, site_p, site_R, v_port, f6, jac, v_mid, pout, has_port,
              t, q, dq, tau, tau_a, to_real, bound, p, R, p_des, force, port):
    """Ticks k0 … k1 − 1 of a ``steps``-tick run (the plant steps after every tick but the
    run's last) → (k, status): the first tick not done and DONE, or CONTROLLER_CODE (tick k's
    controller code was not OK: nothing of tick k recorded, the controller's state unchanged)
    or BAD_COMMAND (the plant got a non-finite command in tick k − 1's period).

    meas (1, 4, n): the current measurement (q, q̇, τ, temperature), replaced by each plant
    step's; PST: the plant's tick, noise row, push flag and last port-power tick; the noise
    block must hold a row for every plant step of the block. Records row k of t … port
    (port only with ``has_port``, from tick 1).
    """
    n = CP.shape[1]
    dtc = PF[pk.F_DTC]
    tick = int(PST[ST_TICK])
    for k in range(k0, k1):
        tk = tick * dtc
        qm = meas[0, 0]
        dqm = meas[0, 1]
        code = ck.tick_task_rb(RB, Pg[k], Rg, Vg[k], Ag[k], tk, qm, dqm, CP, CB, CG, CX)
        if code != ck.OK:
            return k, CONTROLLER_CODE
        t[k] = tk
        for i in range(n):
            q[k, i] = qm[i]
            dq[k, i] = dqm[i]
            tau[k, i] = CX[ck.X_TAU, i]
            tau_a[k, i] = CX[ck.X_TAU_A, i]
            to_real[k, i] = CX[ck.X_TO_REAL, i]
            bound[k, i] = CX[ck.X_BOUND, i]
        pc.kinematics(MJ, CL)
        for i in range(3):
            p[k, i] = site_p[i]
            p_des[k, i] = Pg[k, i]
            for j in range(3):
                R[k, i, j] = site_R[i, j]
        with_port = has_port and k > 0
        pushing = False
        if with_port:
            if PU[PU_ON] != 0.0 and PST[ST_PUSH_ON] != 0.0:
                pushing = push_force[0] != 0.0 or push_force[1] != 0.0 or push_force[2] != 0.0
            if int(PST[ST_PORT_TICK]) != tick - 1:  # a missed step: the end velocity alone
                vq = carray_qvel(MJ)
                for i in range(n):
                    v_port[i] = vq[i]
        if gid >= 0 or with_port:  # the contacts read once for the plate force and the port power
            fk = pc.contact_reads(MJ, CL, gid, geom_body, site, v_port, push_force, pushing, with_port, f6, jac,
                                  v_mid, pout)
        else:
            fk = 0.0
        force[k] = fk if gid >= 0 else 0.0
        if with_port:
            PST[ST_PORT_TICK] = tick
            port[k, 0] = pout[0]
            port[k, 1] = pout[1]
            port[k, 2] = pout[2]
        if k + 1 >= steps:
            continue
        if PU[PU_ON] != 0.0 and (PST[ST_PUSH_ON] != 0.0 or PU[PU_T0] < tk < PU[PU_T1]):
            s = tk - PU[PU_START]
            if PST[ST_PUSH_ON] != 0.0 or not (s <= 0 or s >= PU[PU_DURATION]):
                scale = push_scale(PU, tk)
                PST[ST_PUSH_ON] = 1.0 if scale != 0.0 else 0.0
                for i in range(3):
                    push_force[i] = PU[PU_FORCE + i] * scale
                pk.apply_push(push_force, site_pos, com, xfrc)
        kn = int(PST[ST_NOISE])
        PST[ST_NOISE] = kn + 1
        bad = pk.plant_step(CX[ck.X_TAU], PP, PF, PS, noise, kn, delay, meas, 0, MJ)
        tick += 1
        PST[ST_TICK] = tick
        if bad:
            return k + 1, BAD_COMMAND
    return k1, DONE
