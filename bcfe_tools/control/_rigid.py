"""numba rigid-body terms of the controller tick: M(q), C(q, q̇) q̇ + g(q), the TCP pose, its
Jacobian and J̇ q̇ — what the tick otherwise gets from seven pinocchio calls, computed inside
the tick's one compiled call (the Python round trips of those calls would be half the
tick).

Scope: a kinematic tree of revolute joints (pinocchio's JointModelRX/RY/RZ and
JointModelRevoluteUnaligned, one coordinate each), which is every arm bcfe loads (locked
joints are fixed frames; their links' inertias are already merged into the parent joint by
pinocchio). :func:`pack` refuses anything else and the controller then keeps pinocchio.
The numbers agree with pinocchio's ``crba``, ``nonLinearEffects``, ``getFrameJacobian`` and
``getFrameClassicalAcceleration`` (LOCAL_WORLD_ALIGNED) to rounding
(``tests/test_control_rigid.py``); eq. (1) of the paper:
    M(q) q̈ + C(q, q̇) q̇ + g(q) = τ.

Algorithms, in world coordinates (every vector below is in the base frame):
- forward kinematics with q̈ = 0, per joint i with parent λ, joint-frame axis a_i:
      R_i = R_λ R_pl,i Rot(a_i, q_i),  o_i = o_λ + R_λ t_pl,i,  z_i = R_i a_i,
      ω_i = ω_λ + z_i q̇_i,  α_i = α_λ + (ω_λ × z_i) q̇_i,
      a_o,i = a_o,λ + α_λ × r + ω_λ × (ω_λ × r),  r = o_i − o_λ  (classical acceleration of o_i)
- C q̇ + g by Newton–Euler with q̈ = 0 and the base accelerated by −g: per body the COM
  acceleration a_c = a_o + α × c + ω × (ω × c) − g (c the COM lever in world axes), force
  f = m a_c, moment about the COM I α + ω × (I ω); summed over each subtree as moments about
  the base origin N and forces F; b_i = z_i · (N_i − o_i × F_i).
- M by the composite-rigid-body algorithm (Featherstone 2008, ch. 6) with the composite
  inertias (mass m, first moment h, rotational inertia I_O, all about the base origin):
  joint j's unit twist (z_j, o_j × z_j) gives the composite momentum L = m v_O + z_j × h,
  H_O = I_O z_j + h × v_O, and M_ij = z_i · H_O + (o_i × z_i) · L for i = j and every
  ancestor i of j; M_jj += armature_j (the rotor's reflected inertia, as pinocchio adds it).
- the TCP frame (parent joint f, placement R_pl, t_pl): R = R_f R_pl, p = o_f + R_f t_pl;
  Jacobian columns [z_i × (p − o_i); z_i] for the ancestors i of f (0 elsewhere); J̇ q̇ =
  [a_o,f + α_f × r + ω_f × (ω_f × r); α_f], r = p − o_f.

The model array RB (n + 1, NCOL): row j < n joint j's constants (C_ columns) and the tick's
scratch (W_ columns); row n the TCP frame and the gravity vector (G_ columns). SI units:
rad, m, kg, kg m², m/s².
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

# joint rows: constants
C_PARENT = 0          # parent joint index (−1: the base)
C_RPL = 1             # 9: rotation of the joint placement (parent joint frame → joint frame), row-major
C_TPL = 10            # 3: translation of the joint placement [m]
C_AXIS = 13           # 3: unit rotation axis in the joint frame
C_MASS = 16           # link mass [kg] (fixed children merged)
C_LEVER = 17          # 3: COM in the joint frame [m]
C_INERTIA = 20        # 9: rotational inertia about the COM, joint axes [kg m²], row-major
C_ARMATURE = 29       # reflected rotor inertia [kg m²]
# joint rows: scratch of one evaluation
W_R = 30              # 9: world rotation of the joint frame
W_O = 39              # 3: joint origin [m]
W_Z = 42              # 3: joint axis in world axes
W_OMEGA = 45          # 3: angular velocity [rad/s]
W_ALPHA = 48          # 3: angular acceleration at q̈ = 0 [rad/s²]
W_VO = 51             # 3: velocity of the joint origin [m/s]
W_AO = 54             # 3: classical acceleration of the joint origin at q̈ = 0, without gravity [m/s²]
W_CM = 57             # composite mass of the subtree [kg]
W_CH = 58             # 3: composite first moment Σ m c [kg m]
W_CI = 61             # 9: composite rotational inertia about the base origin [kg m²]
W_F = 70              # 3: subtree force [N]
W_N = 73              # 3: subtree moment about the base origin [N m]
NCOL = 76
# last row: the TCP frame and gravity
G_FRAME_PARENT = 0    # the TCP frame's parent joint index
G_RPL = 1             # 9: frame placement rotation in its joint's frame, row-major
G_TPL = 10            # 3: frame placement translation [m]
G_GRAVITY = 13        # 3: gravity [m/s²] (pinocchio's model.gravity.linear)

_REVOLUTE_AXES = {"JointModelRX": (1.0, 0.0, 0.0), "JointModelRY": (0.0, 1.0, 0.0),
                  "JointModelRZ": (0.0, 0.0, 1.0)}


def supported(model) -> str | None:
    """None if :func:`pack` can represent the pinocchio ``model``, else why not."""
    if model.nq != model.nv:
        return f"nq = {model.nq} ≠ nv = {model.nv}"
    for i in range(1, model.njoints):
        j = model.joints[i]
        if j.shortname() not in _REVOLUTE_AXES and j.shortname() != "JointModelRevoluteUnaligned":
            return f"joint '{model.names[i]}' is a {j.shortname()}"
        if j.idx_v != i - 1:
            return f"joint '{model.names[i]}' has velocity index {j.idx_v}, expected {i - 1}"
    return None


def pack(model, frame_id: int) -> np.ndarray:
    """The RB array (n + 1, NCOL) of a pinocchio ``model`` and its TCP frame ``frame_id``.

    Raises ValueError when the model is outside :func:`supported`'s scope.
    """
    why = supported(model)
    if why is not None:
        raise ValueError(f"numba rigid-body terms do not cover this model: {why}")
    n = model.nv
    RB = np.zeros((n + 1, NCOL))
    for i in range(1, model.njoints):
        r = RB[i - 1]
        j = model.joints[i]
        r[C_PARENT] = model.parents[i] - 1
        pl = model.jointPlacements[i]
        r[C_RPL:C_RPL + 9] = np.asarray(pl.rotation).reshape(-1)
        r[C_TPL:C_TPL + 3] = pl.translation
        ax = _REVOLUTE_AXES.get(j.shortname())
        r[C_AXIS:C_AXIS + 3] = ax if ax is not None else np.asarray(j.axis, float) / np.linalg.norm(j.axis)
        I = model.inertias[i]
        r[C_MASS] = I.mass
        r[C_LEVER:C_LEVER + 3] = I.lever
        r[C_INERTIA:C_INERTIA + 9] = np.asarray(I.inertia).reshape(-1)
        r[C_ARMATURE] = model.armature[i - 1]
    f = model.frames[frame_id]
    g = RB[n]
    g[G_FRAME_PARENT] = f.parentJoint - 1
    g[G_RPL:G_RPL + 9] = np.asarray(f.placement.rotation).reshape(-1)
    g[G_TPL:G_TPL + 3] = f.placement.translation
    g[G_GRAVITY:G_GRAVITY + 3] = model.gravity.linear
    if g[G_FRAME_PARENT] < 0:
        raise ValueError(f"numba rigid-body terms: frame '{f.name}' is attached to the base")
    return RB


def packed(model, frame_id: int) -> np.ndarray | None:
    """:func:`pack`'s RB array, or None where the numba terms cannot represent the model (out of
    :func:`supported`'s scope, or the frame attached to the base): the caller keeps pinocchio."""
    if supported(model) is not None:
        return None
    try:
        return pack(model, frame_id)
    except ValueError:
        return None


@njit(cache=True)
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True)
def rigid_body(RB, q, v, frame, M, b, J, Jdq, p, R):
    """M(q) (n, n) [kg m²], b = C(q, q̇) q̇ + g(q) (n,) [N m] at q [rad], q̇ = v [rad/s]; with
    ``frame`` also the TCP position p (3,) [m], rotation R (3, 3), Jacobian J (6, n) and
    J̇ q̇ (6,) [m/s², rad/s²] (LOCAL_WORLD_ALIGNED, linear first). Writes RB's scratch
    columns; allocates nothing."""
    n = q.shape[0]
    gx, gy, gz = RB[n, G_GRAVITY], RB[n, G_GRAVITY + 1], RB[n, G_GRAVITY + 2]
    # forward pass: kinematics, body forces, composite inertias of the bodies alone
    for j in range(n):
        r = RB[j]
        par = int(r[C_PARENT])
        ax, ay, az = r[C_AXIS], r[C_AXIS + 1], r[C_AXIS + 2]
        c = math.cos(q[j])
        s = math.sin(q[j])
        t1 = 1.0 - c
        # Rot(a, q) by Rodrigues
        q00 = c + ax * ax * t1
        q01 = ax * ay * t1 - az * s
        q02 = ax * az * t1 + ay * s
        q10 = ay * ax * t1 + az * s
        q11 = c + ay * ay * t1
        q12 = ay * az * t1 - ax * s
        q20 = az * ax * t1 - ay * s
        q21 = az * ay * t1 + ax * s
        q22 = c + az * az * t1
        # local rotation L = R_pl Rot(a, q)
        L00 = r[C_RPL] * q00 + r[C_RPL + 1] * q10 + r[C_RPL + 2] * q20
        L01 = r[C_RPL] * q01 + r[C_RPL + 1] * q11 + r[C_RPL + 2] * q21
        L02 = r[C_RPL] * q02 + r[C_RPL + 1] * q12 + r[C_RPL + 2] * q22
        L10 = r[C_RPL + 3] * q00 + r[C_RPL + 4] * q10 + r[C_RPL + 5] * q20
        L11 = r[C_RPL + 3] * q01 + r[C_RPL + 4] * q11 + r[C_RPL + 5] * q21
        L12 = r[C_RPL + 3] * q02 + r[C_RPL + 4] * q12 + r[C_RPL + 5] * q22
        L20 = r[C_RPL + 6] * q00 + r[C_RPL + 7] * q10 + r[C_RPL + 8] * q20
        L21 = r[C_RPL + 6] * q01 + r[C_RPL + 7] * q11 + r[C_RPL + 8] * q21
        L22 = r[C_RPL + 6] * q02 + r[C_RPL + 7] * q12 + r[C_RPL + 8] * q22
        tx, ty, tz = r[C_TPL], r[C_TPL + 1], r[C_TPL + 2]
        if par < 0:
            r[W_R] = L00
            r[W_R + 1] = L01
            r[W_R + 2] = L02
            r[W_R + 3] = L10
            r[W_R + 4] = L11
            r[W_R + 5] = L12
            r[W_R + 6] = L20
            r[W_R + 7] = L21
            r[W_R + 8] = L22
            ox, oy, oz = tx, ty, tz
            pwx = pwy = pwz = 0.0
            pax = pay = paz = 0.0
            pvx = pvy = pvz = 0.0
            pox = poy = poz = 0.0
            rx, ry, rz = ox, oy, oz
            vox, voy, voz = 0.0, 0.0, 0.0
            aox, aoy, aoz = 0.0, 0.0, 0.0
        else:
            pr = RB[par]
            P00, P01, P02 = pr[W_R], pr[W_R + 1], pr[W_R + 2]
            P10, P11, P12 = pr[W_R + 3], pr[W_R + 4], pr[W_R + 5]
            P20, P21, P22 = pr[W_R + 6], pr[W_R + 7], pr[W_R + 8]
            r[W_R] = P00 * L00 + P01 * L10 + P02 * L20
            r[W_R + 1] = P00 * L01 + P01 * L11 + P02 * L21
            r[W_R + 2] = P00 * L02 + P01 * L12 + P02 * L22
            r[W_R + 3] = P10 * L00 + P11 * L10 + P12 * L20
            r[W_R + 4] = P10 * L01 + P11 * L11 + P12 * L21
            r[W_R + 5] = P10 * L02 + P11 * L12 + P12 * L22
            r[W_R + 6] = P20 * L00 + P21 * L10 + P22 * L20
            r[W_R + 7] = P20 * L01 + P21 * L11 + P22 * L21
            r[W_R + 8] = P20 * L02 + P21 * L12 + P22 * L22
            pox, poy, poz = pr[W_O], pr[W_O + 1], pr[W_O + 2]
            rx = P00 * tx + P01 * ty + P02 * tz
            ry = P10 * tx + P11 * ty + P12 * tz
            rz = P20 * tx + P21 * ty + P22 * tz
            ox, oy, oz = pox + rx, poy + ry, poz + rz
            pwx, pwy, pwz = pr[W_OMEGA], pr[W_OMEGA + 1], pr[W_OMEGA + 2]
            pax, pay, paz = pr[W_ALPHA], pr[W_ALPHA + 1], pr[W_ALPHA + 2]
            pvx, pvy, pvz = pr[W_VO], pr[W_VO + 1], pr[W_VO + 2]
            cx, cy, cz = _cross(pwx, pwy, pwz, rx, ry, rz)
            vox, voy, voz = pvx + cx, pvy + cy, pvz + cz
            ex, ey, ez = _cross(pax, pay, paz, rx, ry, rz)
            fx, fy, fz = _cross(pwx, pwy, pwz, cx, cy, cz)
            aox = pr[W_AO] + ex + fx
            aoy = pr[W_AO + 1] + ey + fy
            aoz = pr[W_AO + 2] + ez + fz
        R00, R01, R02 = r[W_R], r[W_R + 1], r[W_R + 2]
        R10, R11, R12 = r[W_R + 3], r[W_R + 4], r[W_R + 5]
        R20, R21, R22 = r[W_R + 6], r[W_R + 7], r[W_R + 8]
        zx = R00 * ax + R01 * ay + R02 * az
        zy = R10 * ax + R11 * ay + R12 * az
        zz = R20 * ax + R21 * ay + R22 * az
        vj = v[j]
        wx, wy, wz = pwx + zx * vj, pwy + zy * vj, pwz + zz * vj
        cx, cy, cz = _cross(pwx, pwy, pwz, zx, zy, zz)
        alx, aly, alz = pax + cx * vj, pay + cy * vj, paz + cz * vj
        r[W_O], r[W_O + 1], r[W_O + 2] = ox, oy, oz
        r[W_Z], r[W_Z + 1], r[W_Z + 2] = zx, zy, zz
        r[W_OMEGA], r[W_OMEGA + 1], r[W_OMEGA + 2] = wx, wy, wz
        r[W_ALPHA], r[W_ALPHA + 1], r[W_ALPHA + 2] = alx, aly, alz
        r[W_VO], r[W_VO + 1], r[W_VO + 2] = vox, voy, voz
        r[W_AO], r[W_AO + 1], r[W_AO + 2] = aox, aoy, aoz
        # the body: COM lever in world axes, inertia in world axes
        m = r[C_MASS]
        lx, ly, lz = r[C_LEVER], r[C_LEVER + 1], r[C_LEVER + 2]
        clx = R00 * lx + R01 * ly + R02 * lz
        cly = R10 * lx + R11 * ly + R12 * lz
        clz = R20 * lx + R21 * ly + R22 * lz
        # I_w = R I_c Rᵀ: first T = R I_c, then T Rᵀ
        T00 = R00 * r[C_INERTIA] + R01 * r[C_INERTIA + 3] + R02 * r[C_INERTIA + 6]
        T01 = R00 * r[C_INERTIA + 1] + R01 * r[C_INERTIA + 4] + R02 * r[C_INERTIA + 7]
        T02 = R00 * r[C_INERTIA + 2] + R01 * r[C_INERTIA + 5] + R02 * r[C_INERTIA + 8]
        T10 = R10 * r[C_INERTIA] + R11 * r[C_INERTIA + 3] + R12 * r[C_INERTIA + 6]
        T11 = R10 * r[C_INERTIA + 1] + R11 * r[C_INERTIA + 4] + R12 * r[C_INERTIA + 7]
        T12 = R10 * r[C_INERTIA + 2] + R11 * r[C_INERTIA + 5] + R12 * r[C_INERTIA + 8]
        T20 = R20 * r[C_INERTIA] + R21 * r[C_INERTIA + 3] + R22 * r[C_INERTIA + 6]
        T21 = R20 * r[C_INERTIA + 1] + R21 * r[C_INERTIA + 4] + R22 * r[C_INERTIA + 7]
        T22 = R20 * r[C_INERTIA + 2] + R21 * r[C_INERTIA + 5] + R22 * r[C_INERTIA + 8]
        I00 = T00 * R00 + T01 * R01 + T02 * R02
        I01 = T00 * R10 + T01 * R11 + T02 * R12
        I02 = T00 * R20 + T01 * R21 + T02 * R22
        I11 = T10 * R10 + T11 * R11 + T12 * R12
        I12 = T10 * R20 + T11 * R21 + T12 * R22
        I22 = T20 * R20 + T21 * R21 + T22 * R22
        # Newton–Euler with q̈ = 0, gravity as a base acceleration −g
        ex, ey, ez = _cross(alx, aly, alz, clx, cly, clz)
        hx, hy, hz = _cross(wx, wy, wz, clx, cly, clz)
        fx, fy, fz = _cross(wx, wy, wz, hx, hy, hz)
        fx = m * (aox + ex + fx - gx)
        fy = m * (aoy + ey + fy - gy)
        fz = m * (aoz + ez + fz - gz)
        Iwx = I00 * wx + I01 * wy + I02 * wz
        Iwy = I01 * wx + I11 * wy + I12 * wz
        Iwz = I02 * wx + I12 * wy + I22 * wz
        gwx, gwy, gwz = _cross(wx, wy, wz, Iwx, Iwy, Iwz)
        nx = I00 * alx + I01 * aly + I02 * alz + gwx
        ny = I01 * alx + I11 * aly + I12 * alz + gwy
        nz = I02 * alx + I12 * aly + I22 * alz + gwz
        px, py, pz = ox + clx, oy + cly, oz + clz  # COM [m]
        mx, my, mz = _cross(px, py, pz, fx, fy, fz)
        r[W_F], r[W_F + 1], r[W_F + 2] = fx, fy, fz
        r[W_N], r[W_N + 1], r[W_N + 2] = mx + nx, my + ny, mz + nz
        # composite inertia of the body alone, about the base origin
        r[W_CM] = m
        r[W_CH], r[W_CH + 1], r[W_CH + 2] = m * px, m * py, m * pz
        pp = px * px + py * py + pz * pz
        r[W_CI] = I00 + m * (pp - px * px)
        r[W_CI + 1] = I01 - m * px * py
        r[W_CI + 2] = I02 - m * px * pz
        r[W_CI + 3] = I01 - m * px * py
        r[W_CI + 4] = I11 + m * (pp - py * py)
        r[W_CI + 5] = I12 - m * py * pz
        r[W_CI + 6] = I02 - m * px * pz
        r[W_CI + 7] = I12 - m * py * pz
        r[W_CI + 8] = I22 + m * (pp - pz * pz)
    # backward pass: subtree sums, b, and M column by column (entries of non-ancestors stay 0)
    for i in range(n):
        for j in range(n):
            M[i, j] = 0.0
    for j in range(n - 1, -1, -1):
        r = RB[j]
        ox, oy, oz = r[W_O], r[W_O + 1], r[W_O + 2]
        zx, zy, zz = r[W_Z], r[W_Z + 1], r[W_Z + 2]
        Fx, Fy, Fz = r[W_F], r[W_F + 1], r[W_F + 2]
        mx, my, mz = _cross(ox, oy, oz, Fx, Fy, Fz)
        b[j] = zx * (r[W_N] - mx) + zy * (r[W_N + 1] - my) + zz * (r[W_N + 2] - mz)
        # composite momentum of joint j's unit twist (ω = z_j, v_O = o_j × z_j)
        cm = r[W_CM]
        hx, hy, hz = r[W_CH], r[W_CH + 1], r[W_CH + 2]
        vx, vy, vz = _cross(ox, oy, oz, zx, zy, zz)
        ax_, ay_, az_ = _cross(zx, zy, zz, hx, hy, hz)
        Lx, Ly, Lz = cm * vx + ax_, cm * vy + ay_, cm * vz + az_
        bx, by, bz = _cross(hx, hy, hz, vx, vy, vz)
        Hx = r[W_CI] * zx + r[W_CI + 1] * zy + r[W_CI + 2] * zz + bx
        Hy = r[W_CI + 3] * zx + r[W_CI + 4] * zy + r[W_CI + 5] * zz + by
        Hz = r[W_CI + 6] * zx + r[W_CI + 7] * zy + r[W_CI + 8] * zz + bz
        i = j
        while i >= 0:
            ri = RB[i]
            uix, uiy, uiz = ri[W_Z], ri[W_Z + 1], ri[W_Z + 2]
            six, siy, siz = _cross(ri[W_O], ri[W_O + 1], ri[W_O + 2], uix, uiy, uiz)
            mij = uix * Hx + uiy * Hy + uiz * Hz + six * Lx + siy * Ly + siz * Lz
            M[i, j] = mij
            M[j, i] = mij
            i = int(ri[C_PARENT])
        M[j, j] += r[C_ARMATURE]
        par = int(r[C_PARENT])
        if par >= 0:
            pr = RB[par]
            for k in range(3):
                pr[W_F + k] += r[W_F + k]
                pr[W_N + k] += r[W_N + k]
                pr[W_CH + k] += r[W_CH + k]
            for k in range(9):
                pr[W_CI + k] += r[W_CI + k]
            pr[W_CM] += cm
    if not frame:
        return
    g = RB[n]
    f = int(g[G_FRAME_PARENT])
    rf = RB[f]
    for a in range(3):
        for c in range(3):
            R[a, c] = (rf[W_R + 3 * a] * g[G_RPL + c] + rf[W_R + 3 * a + 1] * g[G_RPL + 3 + c]
                       + rf[W_R + 3 * a + 2] * g[G_RPL + 6 + c])
        p[a] = rf[W_O + a] + (rf[W_R + 3 * a] * g[G_TPL] + rf[W_R + 3 * a + 1] * g[G_TPL + 1]
                              + rf[W_R + 3 * a + 2] * g[G_TPL + 2])
    for j in range(n):
        for k in range(6):
            J[k, j] = 0.0
    i = f
    while i >= 0:
        ri = RB[i]
        zx, zy, zz = ri[W_Z], ri[W_Z + 1], ri[W_Z + 2]
        cx, cy, cz = _cross(zx, zy, zz, p[0] - ri[W_O], p[1] - ri[W_O + 1], p[2] - ri[W_O + 2])
        J[0, i], J[1, i], J[2, i] = cx, cy, cz
        J[3, i], J[4, i], J[5, i] = zx, zy, zz
        i = int(ri[C_PARENT])
    rx, ry, rz = p[0] - rf[W_O], p[1] - rf[W_O + 1], p[2] - rf[W_O + 2]
    wx, wy, wz = rf[W_OMEGA], rf[W_OMEGA + 1], rf[W_OMEGA + 2]
    alx, aly, alz = rf[W_ALPHA], rf[W_ALPHA + 1], rf[W_ALPHA + 2]
    ex, ey, ez = _cross(alx, aly, alz, rx, ry, rz)
    cx, cy, cz = _cross(wx, wy, wz, rx, ry, rz)
    hx, hy, hz = _cross(wx, wy, wz, cx, cy, cz)
    Jdq[0] = rf[W_AO] + ex + hx
    Jdq[1] = rf[W_AO + 1] + ey + hy
    Jdq[2] = rf[W_AO + 2] + ez + hz
    Jdq[3], Jdq[4], Jdq[5] = alx, aly, alz


@njit(cache=True)
def inverse_dynamics_block(RB, Q, DQ, DDQ, out, M, b, J, Jdq, p, R):
    """τ = M(q) q̈ + C(q, q̇) q̇ + g(q) [N m] of every row of (T, n) arrays Q, DQ, DDQ
    [rad, rad/s, rad/s²] into ``out`` (T, n), from :func:`rigid_body` (M, b, J … scratch)."""
    T, n = Q.shape
    for k in range(T):
        rigid_body(RB, Q[k], DQ[k], False, M, b, J, Jdq, p, R)
        for i in range(n):
            s = b[i]
            for j in range(n):
                s += M[i, j] * DDQ[k, j]
            out[k, i] = s


def inverse_dynamics_rows(rb, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
    """RNEA τ = M q̈ + C q̇ + g [N m] of every row of (T, n) arrays [rad, rad/s, rad/s²] of a
    :class:`~bcfe_tools.dynamics.RigidBody`: one compiled call (:func:`inverse_dynamics_block`,
    ≈3× pinocchio's per-row call on the Indy7) where :func:`packed` represents the model, else
    pinocchio row by row."""
    RB = packed(rb.model, rb.tcp_id)
    if RB is None:
        return rb.inverse_dynamics_batch(q, dq, ddq)
    n = rb.n
    out = np.empty((np.shape(q)[0], n))
    inverse_dynamics_block(RB, *(np.ascontiguousarray(a, dtype=float) for a in (q, dq, ddq)), out,
                           np.zeros((n, n)), np.zeros(n), np.zeros((6, n)), np.zeros(6), np.zeros(3),
                           np.zeros((3, 3)))
    return out
