"""Numba kernels of the plant's control-rate path: ground-truth friction, thermal state, sensors.

Everything per control period happens in one compiled call, :func:`plant_step`, on
preallocated arrays (no Python-level numpy in the loop); per plant step it runs

- :func:`friction_pre` linearises the friction over the coming step in the next velocity,
  τ_f = τ0 + D q̇_{k+1}, writes τ_cmd,sat − τ0 into ``qfrc_applied`` and D into
  ``dof_damping`` so that MuJoCo's implicit integrator treats the stiff part implicitly
  (backward Euler; the bristle spring σ0 and damper σ1 are stable at any step size).
- :func:`friction_post` completes the exact bristle update with the velocity the step
  produced, updates the temperature and the load torque, and (once per control period)
  produces the measurement,

around MuJoCo's C ``mj_step``, called from the kernel by its address (:func:`mj_step_address`;
the Python binding's call is the fallback where the library cannot be located).

Row layouts of the parameter array ``P`` (NP, n), the state array ``S`` (NS, n) and the
scalar array ``F`` are fixed by the constants below and filled by :mod:`.plant`.
"""
from __future__ import annotations

import ctypes
import glob
import os

import numpy as np
from llvmlite import ir
from numba import carray, njit, types
from numba.extending import intrinsic

# --- P rows: parameters per joint (constant during a run) ---
P_FC, P_FS, P_VS, P_S0, P_S1, P_S2 = 0, 1, 2, 3, 4, 5
P_KLOAD, P_R1, P_PH1, P_R2, P_PH2 = 6, 7, 8, 9, 10
P_ATC, P_ATV, P_TREF, P_RTH, P_ETH, P_CU, P_TAMB = 11, 12, 13, 14, 15, 16, 17
P_EFF, P_ENC, P_ARM = 18, 19, 20
P_LOADB = 21   # per-step weight 1 − exp(−h/τ_lag) of the load torque's first-order lag [-]
NP = 22

# --- S rows: state per joint ---
S_Z, S_T, S_LOAD, S_QMPREV, S_DQF = 0, 1, 2, 3, 4
S_E, S_PHI, S_TAU0, S_D, S_TAUSAT, S_TAUF = 5, 6, 7, 8, 9, 10
S_FSMAX = 11   # this step's largest Stribeck level Fs' [N m] (bound of σ0|z|)
NS = 12

# --- N rows: a tick's noise [SI units], drawn in seeded blocks (ticks, NN, n) by the plant ---
N_DRIVE, N_TAU, N_ENC = 0, 1, 2   # applied-torque ripple [N m], torque reading [N m], encoder [rad]
NN = 3

# --- F: scalars ---
(F_H, F_BETA, F_LOAD, F_RIPPLE, F_THERMAL, F_FRICTION, F_SENSORS, F_LATENCY, F_TRES, F_DTC,
 F_DIDX) = range(11)
NF = 11   # F_LATENCY: delay [ticks]; F_DIDX: next slot of the delay ring buffer


@njit(cache=True, fastmath=False)
def friction_pre(tau_cmd, P, F, S, qpos, qvel, qfrc_applied, dof_damping, noise, k):
    """Saturate τ_cmd [N m], add the drive's current-loop ripple ``noise[k, N_DRIVE]`` [N m]
    (the torque the motor really produces); linearise LuGre over the step; write
    qfrc_applied, dof_damping.

    LuGre with the step's bristle rate a = σ0|q̇_k|/g(q̇_k) frozen at the step's starting
    velocity (exact exponential update). A predicted velocity q̇_k + h q̈_{k−1} here is more
    accurate in open-loop transients but drives a numerical limit cycle in slow closed-loop
    motion (velocity ripple ~40 % at 0.02 rad/s that vanishes with 8 substeps), so it is not used:
        z_{k+1} = z e^{−ah} + q̇_{k+1} h φ,  φ = (1 − e^{−ah})/(ah)
        τ_f = σ0 z_{k+1} + σ1 (z_{k+1} − z)/h + σ2 q̇_{k+1} = τ0 + D q̇_{k+1}
    with the Stribeck level g = Fc' + (Fs' − Fc') exp(−(q̇/vs)²) where
        Fc' = Fc (1 + ripple(q)) c_T + k_load |τ_load|,  Fs' likewise,
        ripple(q) = r1 sin(q + φ1) + r2 sin(2q + φ2),  c_T = 1 − α_c (T − T_ref),
        σ2' = σ2 (1 − α_v (T − T_ref)).
    After the step |z| is kept within Fs'/σ0, the invariant set of the LuGre ODE (it only
    acts when a step is under-resolved, i.e. q̇ changes a lot within one step).
    Returns the number of non-finite commands (0 normally; they are applied as 0).
    """
    n = tau_cmd.shape[0]
    h = F[F_H]
    bad = 0
    for i in range(n):
        lim = P[P_EFF, i]
        u = tau_cmd[i]
        if not np.isfinite(u):
            bad += 1
            u = 0.0
        if u > lim:
            u = lim
        elif u < -lim:
            u = -lim
        u += noise[k, N_DRIVE, i]
        S[S_TAUSAT, i] = u
        if F[F_FRICTION] == 0.0:
            S[S_TAU0, i] = 0.0
            S[S_D, i] = 0.0
            qfrc_applied[i] = u
            dof_damping[i] = 0.0
            continue
        q = qpos[i]
        v = qvel[i]
        scale = 1.0
        if F[F_RIPPLE] != 0.0:
            scale += P[P_R1, i] * np.sin(q + P[P_PH1, i]) + P[P_R2, i] * np.sin(2.0 * q + P[P_PH2, i])
        s2 = P[P_S2, i]
        if F[F_THERMAL] != 0.0:
            dT = S[S_T, i] - P[P_TREF, i]
            scale *= 1.0 - P[P_ATC, i] * dT
            s2 *= 1.0 - P[P_ATV, i] * dT
        extra = 0.0
        if F[F_LOAD] != 0.0:
            extra = P[P_KLOAD, i] * abs(S[S_LOAD, i])
        fc = P[P_FC, i] * scale + extra
        fs = P[P_FS, i] * scale + extra
        r = v / P[P_VS, i]
        g = fc + (fs - fc) * np.exp(-r * r)
        s0 = P[P_S0, i]
        s1 = P[P_S1, i]
        ah = s0 * abs(v) / g * h
        S[S_FSMAX, i] = fs if fs > fc else fc
        e = np.exp(-ah)
        if ah > 1e-8:
            phi = (1.0 - e) / ah
        else:
            phi = 1.0 - 0.5 * ah
        z = S[S_Z, i]
        tau0 = z * (s0 * e + s1 * (e - 1.0) / h)
        D = (s0 * h + s1) * phi + s2
        S[S_E, i] = e
        S[S_PHI, i] = phi
        S[S_TAU0, i] = tau0
        S[S_D, i] = D
        qfrc_applied[i] = u - tau0
        dof_damping[i] = D
    return bad


@njit(cache=True, fastmath=False)
def friction_post(P, F, S, qpos, qvel, qacc, noise, k, delay, sense, out):
    """Finish the step: bristle state, applied friction, load torque, temperature; then,
    if ``sense``, the measurement into ``out`` (4, n): q, dq, tau, temp.

    noise: the block of noise (ticks, NN, n), row k this tick's: encoder noise [rad] added
    before quantisation, torque reading noise [N m]. delay: ring buffer (L, 4, n) of the last L undelayed measurements
    (L = F[F_LATENCY] ≥ 1; unused when the latency is 0).
    """
    n = qvel.shape[0]
    h = F[F_H]
    for i in range(n):
        v1 = qvel[i]
        tauf = S[S_TAU0, i] + S[S_D, i] * v1
        S[S_TAUF, i] = tauf
        if F[F_FRICTION] != 0.0:
            z = S[S_Z, i] * S[S_E, i] + v1 * h * S[S_PHI, i]
            zmax = S[S_FSMAX, i] / P[P_S0, i]   # LuGre keeps σ0|z| ≤ max g = Fs'
            if z > zmax:
                z = zmax
            elif z < -zmax:
                z = -zmax
            S[S_Z, i] = z
            # link-side load carried by the reducer, τ_cmd − τ_f − J_rotor q̈ [N m], through a
            # first-order lag (exact update): the load-dependent Coulomb feeds back on the load it
            # takes from the previous step, and unlagged that loop limit-cycles
            S[S_LOAD, i] += P[P_LOADB, i] * (S[S_TAUSAT, i] - tauf - P[P_ARM, i] * qacc[i] - S[S_LOAD, i])
            if F[F_THERMAL] != 0.0:
                u = S[S_TAUSAT, i]
                power = abs(tauf * v1) + P[P_CU, i] * u * u                     # [W]
                tss = P[P_TAMB, i] + P[P_RTH, i] * power                         # [°C]
                S[S_T, i] = tss + (S[S_T, i] - tss) * P[P_ETH, i]
    if not sense:
        return
    for i in range(n):
        if F[F_SENSORS] != 0.0:
            step = P[P_ENC, i]
            qm = np.floor((qpos[i] + noise[k, N_ENC, i]) / step + 0.5) * step
            raw = (qm - S[S_QMPREV, i]) / F[F_DTC]
            S[S_QMPREV, i] = qm
            S[S_DQF, i] += F[F_BETA] * (raw - S[S_DQF, i])
            tm = S[S_T, i]
            res = F[F_TRES]
            if res > 0.0:
                tm = np.floor(tm / res + 0.5) * res
            cur_q, cur_dq, cur_tau, cur_temp = qm, S[S_DQF, i], S[S_TAUSAT, i] + noise[k, N_TAU, i], tm
        else:
            cur_q, cur_dq, cur_tau, cur_temp = qpos[i], qvel[i], S[S_TAUSAT, i], S[S_T, i]
        if F[F_LATENCY] != 0.0:
            j = int(F[F_DIDX])
            out[0, i] = delay[j, 0, i]
            out[1, i] = delay[j, 1, i]
            out[2, i] = delay[j, 2, i]
            out[3, i] = delay[j, 3, i]
            delay[j, 0, i] = cur_q
            delay[j, 1, i] = cur_dq
            delay[j, 2, i] = cur_tau
            delay[j, 3, i] = cur_temp
        else:
            out[0, i] = cur_q
            out[1, i] = cur_dq
            out[2, i] = cur_tau
            out[3, i] = cur_temp
    if F[F_LATENCY] != 0.0:
        j = int(F[F_DIDX]) + 1
        F[F_DIDX] = 0.0 if j >= int(F[F_LATENCY]) else float(j)


@intrinsic
def _call_c(typingctx, fn, a, b):
    """Call the C function ``void fn(void*, void*)`` at address ``fn`` with the addresses a, b."""
    sig = types.void(types.uintp, types.uintp, types.uintp)

    def codegen(context, builder, signature, args):
        vp = ir.IntType(8).as_pointer()
        f = builder.inttoptr(args[0], ir.FunctionType(ir.VoidType(), [vp, vp]).as_pointer())
        builder.call(f, [builder.inttoptr(args[1], vp), builder.inttoptr(args[2], vp)])
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _f64_ptr(typingctx, addr):
    """The address ``addr`` (an integer) as a float64 pointer, for :func:`numba.carray`."""
    sig = types.CPointer(types.float64)(types.int64)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], ir.DoubleType().as_pointer())

    return sig, codegen


# --- MJ: int64 (MJ_LEN,): the address of mj_step, of the mjModel, of the mjData, then of the
# mjData/mjModel buffers the kernels use (each n float64: qpos, qvel, qacc, qfrc_applied,
# dof_damping; valid for the life of that mjData/mjModel), the joint count n and the plant
# steps per control period. One int64 array instead of seven arguments: each argument of a
# numba call costs ~0.06-0.1 µs to dispatch.
MJ_STEP, MJ_MODEL, MJ_DATA, MJ_QPOS, MJ_QVEL, MJ_QACC, MJ_QFRC, MJ_DAMP, MJ_N, MJ_SUBSTEPS = range(10)
MJ_LEN = 10


def mj_pack(step_address: int, model, data, substeps: int) -> np.ndarray:
    """The MJ array of a MuJoCo model/data pair (see MJ_...); the buffers must be C-contiguous
    float64 of length nv (hinge joints only: nq = nv)."""
    bufs = (data.qpos, data.qvel, data.qacc, data.qfrc_applied, model.dof_damping)
    n = model.nv
    for b in bufs:
        if b.dtype != np.float64 or not b.flags.c_contiguous or b.shape != (n,):
            raise ValueError("MuJoCo buffer layout unexpected for the fused plant step")
    return np.array([step_address, model._address, data._address, *(b.ctypes.data for b in bufs), n, substeps],
                    dtype=np.int64)


@njit(cache=True, fastmath=False)
def plant_step(tau_cmd, P, F, S, noise, k, delay, outs, j, MJ):
    """One control period of MJ[MJ_SUBSTEPS] plant steps: :func:`friction_pre`, MuJoCo's
    ``mj_step`` (C, at MJ[MJ_STEP] on the model and data at MJ[MJ_MODEL], MJ[MJ_DATA]),
    :func:`friction_post`; the measurement of the last step into ``outs[j]`` (4, n) (a block
    of measurements the plant hands out row by row). The MuJoCo arrays
    are that mjData's (and mjModel's) buffers at the MJ addresses. Returns the number of
    non-finite commands (summed over the steps).
    """
    n = MJ[MJ_N]
    qpos = carray(_f64_ptr(MJ[MJ_QPOS]), n)
    qvel = carray(_f64_ptr(MJ[MJ_QVEL]), n)
    qacc = carray(_f64_ptr(MJ[MJ_QACC]), n)
    qfrc_applied = carray(_f64_ptr(MJ[MJ_QFRC]), n)
    dof_damping = carray(_f64_ptr(MJ[MJ_DAMP]), n)
    substeps = MJ[MJ_SUBSTEPS]
    out = outs[j]
    bad = 0
    for s in range(substeps):
        bad += friction_pre(tau_cmd, P, F, S, qpos, qvel, qfrc_applied, dof_damping, noise, k)
        _call_c(MJ[MJ_STEP], MJ[MJ_MODEL], MJ[MJ_DATA])
        friction_post(P, F, S, qpos, qvel, qacc, noise, k, delay, s == substeps - 1, out)
    return bad


def mj_step_address() -> int:
    """Address of the C ``mj_step`` of the MuJoCo library the ``mujoco`` package loaded, or 0
    where it cannot be located (the plant then calls ``mujoco.mj_step`` from Python).

    Called directly, a MuJoCo *error* inside a step (mju_error, e.g. its arena out of memory)
    ends the process as in C instead of raising ``mujoco.FatalError``; warnings (unstable
    simulation) are counted in the data as always (Plant.sim_warnings)."""
    import mujoco

    if not (hasattr(mujoco.MjModel, "_address") and hasattr(mujoco.MjData, "_address")):
        return 0
    return c_function_address("mj_step")


def c_function_address(name: str) -> int:
    """Address of the C function ``name`` in the MuJoCo library the ``mujoco`` package loaded
    (0: the library or the function not found)."""
    import mujoco

    here = os.path.dirname(mujoco.__file__)
    for pattern in ("libmujoco.so*", "libmujoco*.dylib", "mujoco.dll"):
        for path in sorted(glob.glob(os.path.join(here, pattern))):
            try:
                return int(ctypes.cast(getattr(ctypes.CDLL(path), name), ctypes.c_void_p).value or 0)
            except (OSError, AttributeError):
                continue
    return 0


@njit(cache=True)
def apply_push(force, p_tcp, p_com, xfrc):
    """xfrc_applied of the TCP's body: force [N] and its moment (p_tcp − p_com) × force [N m]."""
    rx = p_tcp[0] - p_com[0]
    ry = p_tcp[1] - p_com[1]
    rz = p_tcp[2] - p_com[2]
    xfrc[0] = force[0]
    xfrc[1] = force[1]
    xfrc[2] = force[2]
    xfrc[3] = ry * force[2] - rz * force[1]
    xfrc[4] = rz * force[0] - rx * force[2]
    xfrc[5] = rx * force[1] - ry * force[0]


_warm = False


def warm_up(n: int) -> None:
    """Load (or compile) the kernels once, so the first control tick is not the slow one."""
    global _warm
    if _warm:
        return
    P, S, F = np.ones((NP, n)), np.zeros((NS, n)), np.ones(NF)
    v = np.zeros(n)
    F[F_DIDX] = 0.0
    noise = np.zeros((1, NN, n))
    friction_pre(v, P, F, S, v.copy(), v.copy(), v.copy(), v.copy(), noise, 0)
    friction_post(P, F, S, v.copy(), v.copy(), v.copy(), noise, 0, np.zeros((1, 4, n)), True, np.empty((4, n)))
    apply_push(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(6))
    plant_step.compile((types.float64[::1], types.float64[:, ::1], types.float64[::1], types.float64[:, ::1],
                        types.float64[:, :, ::1], types.int64, types.float64[:, :, ::1], types.float64[:, :, ::1],
                        types.int64, types.int64[::1]))
    _warm = True
