"""numba kernels of the controller tick: everything after the pinocchio calls, in one call.

Every array is float64 in SI units; shapes use n = number of joints. The kernels trust
their inputs (the :class:`~bcfe_tools.control.nric.BoundedNric` constructor validated
them). Equation numbers refer to the paper. Arguments are packed into few arrays because
each argument of a numba call costs about 0.1 µs to dispatch.

Packed arrays, their rows named by the constants below (one prefix per array):
  P  (N_P_ROWS, n) per-joint constants (P_...): the eq. (3) gains, the torque limit, the
             friction feed-forward's kernel code and parameters, the eq. (7) gains, the bound
             table length m_i, the plausibility limits of the measurement.
  B  (2n, m) bound tables f_i(|q̇|): rows 0..n−1 breakpoints [rad/s], rows n..2n−1 values [N m].
  G  (4, 6)  rows G_MD, G_KD, G_BD: task gains of eq. (8); row G_SCALARS: the SC_... entries
             dt [s], sign width [rad/s], manipulability threshold w0, μ²_max, compensate flag
             (1: nominal plant, eq. (3) and feed-forward; 0: nominal controller on the
             measured state), feed-forward-at-nominal flag.
  X  (N_X_ROWS + n_work_rows(n), n) state, diagnostics of the last tick and work rows (X_...),
             the null-space posture q_post [rad] (X_POSTURE; arms with n > 6), then the
             tick's scratch matrices (W_...).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from bcfe_tools.control import plausibility
from bcfe_tools.control._rigid import rigid_body
from bcfe_tools.friction import N_KERNEL_PARAMS
from bcfe_tools.friction.kernel import BUNDLED_CODES, friction_ff

# Layouts (one prefix per array; rows unless noted):
# P (N_P_ROWS, n) per-joint constants
P_AUX_GAIN = 0        # K + 1/γ² [N m s/rad], the input gain of eq. (3)
P_NRIC_KP = 1         # eq. (3) Kp [1/s]
P_NRIC_KI = 2         # eq. (3) KI [1/s²]
P_TORQUE_LIMIT = 3    # |τ| limit [N m]
P_FRICTION = 4        # rows 4 .. 4 + N_KERNEL_PARAMS − 1: the feed-forward model's kernel_params
P_JOINT_KP = P_FRICTION + N_KERNEL_PARAMS  # eq. (7) k_p [1/s²]
P_JOINT_KV = P_JOINT_KP + 1                # eq. (7) k_v [1/s]
P_FRICTION_CODE = P_JOINT_KV + 1           # the model's kernel_code (0: no feed-forward)
P_BOUND_ROWS = P_FRICTION_CODE + 1         # bound table length m_i
P_LIMITS = P_BOUND_ROWS + 1                # 3 rows: plausible q low, high [rad], |q̇| max [rad/s] (plausibility.limits)
N_P_ROWS = P_LIMITS + 3
# X (N_X_ROWS, n): state, diagnostics of the last tick, then work rows of one tick
X_QN, X_DQN, X_INTEGRAL, X_Q_GOOD = range(4)                                  # q_n, q̇_n, ∫e_rn, last good q
X_TAU, X_TAU_C, X_TAU_A, X_TO_REAL, X_TO_NOMINAL, X_BOUND, X_TAU_FF = range(4, 11)  # [N m]
X_NEXT_TAU, X_NEXT_TO_NOMINAL, X_NEXT_QN, X_NEXT_DQN, X_QDD = range(11, 16)   # work rows
X_POSTURE = 16        # q_post [rad] of the null-space posture task (n > 6), set at reset
X_DQ_REF = 17         # reference joint velocity q̇_d [rad/s] of the tick (feed-forward mode 2), set by the caller
N_X_ROWS = 18
# then n_work_rows(n) scratch rows of the tick's matrices (so the tick allocates nothing),
# W_ offsets from X_WORK = N_X_ROWS; 6-wide blocks use the first 6 columns (task space: n ≥ 6)
W_A, W_L, W_E, W_ACC, W_EO, W_RE, W_LN = 0, 6, 12, 13, 14, 15, 18   # 6×6, 6×6, 6, 6, 3, 3×3, n×n
# then the rigid-body terms the *_rb ticks compute (:mod:`._rigid`), from W_LN + n: M (n rows),
# then at these offsets after M: b (1 row), J (6), J̇q̇ (1, 6 wide), p (1, 3 wide), R (3 rows, 3 wide)
DYN_B, DYN_J, DYN_JDQ, DYN_P, DYN_R, N_DYN = 0, 1, 7, 8, 9, 12


def n_work_rows(n: int) -> int:
    """Scratch rows after X's N_X_ROWS for an n-joint arm."""
    return W_LN + n + n + N_DYN


@njit(cache=True)
def _dyn_rows(X, n):
    """Views of the rigid-body rows of X: M (n, n), b (n,), J (6, n), J̇q̇ (6,), p (3,), R (3, 3)."""
    r0 = N_X_ROWS + W_LN + n
    r = r0 + n
    return (X[r0:r, :n], X[r + DYN_B], X[r + DYN_J:r + DYN_J + 6], X[r + DYN_JDQ, :6], X[r + DYN_P, :3],
            X[r + DYN_R:r + DYN_R + 3, :3])
# G (4, 6): rows G_MD, G_KD, G_BD (eq. 8 diagonals), row G_SCALARS holds the SC_ entries
G_MD, G_KD, G_BD, G_SCALARS = range(4)
SC_DT, SC_SIGN_WIDTH, SC_MANIP_THRESHOLD, SC_MU2_MAX, SC_COMPENSATE, SC_FF_NOMINAL = range(6)
# return codes: OK, a plausibility code (plausibility.NON_FINITE, Q_RANGE, DQ_LIMIT, TARGET, SHAPE), or:
OK = plausibility.OK
NONFINITE_RESULT = max(plausibility.NON_FINITE, plausibility.Q_RANGE, plausibility.DQ_LIMIT, plausibility.TARGET,
                       plausibility.SHAPE) + 1


@njit(cache=True)
def log3(R, out):
    """Rotation vector ω (3,) [rad] with exp([ω]×) = R, for a rotation matrix R (3, 3)."""
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    c = min(1.0, max(-1.0, c))
    vx = R[2, 1] - R[1, 2]
    vy = R[0, 2] - R[2, 0]
    vz = R[1, 0] - R[0, 1]
    th = math.atan2(0.5 * math.sqrt(vx * vx + vy * vy + vz * vz), c)  # accurate near 0 and π
    if th < 1e-5:  # θ/(2 sin θ) = 1/2 + θ²/12 + O(θ⁴)
        k = 0.5 + th * th / 12.0
        out[0] = k * vx
        out[1] = k * vy
        out[2] = k * vz
    elif math.pi - th < 1e-3:  # near π: axis from the symmetric part, sign from the skew part
        d = 1.0 - c
        b00 = (R[0, 0] - c) / d
        b11 = (R[1, 1] - c) / d
        b22 = (R[2, 2] - c) / d
        if b00 >= b11 and b00 >= b22:
            a0 = math.sqrt(max(b00, 0.0))
            a1 = 0.5 * (R[0, 1] + R[1, 0]) / d / a0
            a2 = 0.5 * (R[0, 2] + R[2, 0]) / d / a0
        elif b11 >= b22:
            a1 = math.sqrt(max(b11, 0.0))
            a0 = 0.5 * (R[0, 1] + R[1, 0]) / d / a1
            a2 = 0.5 * (R[1, 2] + R[2, 1]) / d / a1
        else:
            a2 = math.sqrt(max(b22, 0.0))
            a0 = 0.5 * (R[0, 2] + R[2, 0]) / d / a2
            a1 = 0.5 * (R[1, 2] + R[2, 1]) / d / a2
        if a0 * vx + a1 * vy + a2 * vz < 0.0:
            a0, a1, a2 = -a0, -a1, -a2
        nrm = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
        out[0] = th * a0 / nrm
        out[1] = th * a1 / nrm
        out[2] = th * a2 / nrm
    else:
        k = th / (2.0 * math.sin(th))
        out[0] = k * vx
        out[1] = k * vy
        out[2] = k * vz


@njit(cache=True)
def cholesky(A, L):
    """Lower Cholesky factor L of a symmetric positive definite A (reads the lower triangle).

    Returns the product of L's diagonal (= sqrt(det A)), or -1.0 if A is not positive definite.
    """
    m = A.shape[0]
    prod = 1.0
    for j in range(m):
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return -1.0
        ljj = math.sqrt(s)
        L[j, j] = ljj
        prod *= ljj
        for i in range(j + 1, m):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / ljj
    return prod


@njit(cache=True)
def cho_solve(L, b, x):
    """Solve (L Lᵀ) x = b in place of ``x`` (x may alias b)."""
    m = L.shape[0]
    for i in range(m):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * x[k]
        x[i] = s / L[i, i]
    for i in range(m - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, m):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]


@njit(cache=True)
def task_qdd(J, Jdq, p, R, dq_n, pd, Rd, vd, ad, TG, w0, mu2max, qdd, W):
    """Eq. (8) acceleration: q̈ = J⁻¹(p̈_cmd − J̇ q̇_n), damped near singularities.

    p̈_cmd = a_d + M_d⁻¹(K_d e_p + B_d (v_d − ṗ_n)), e_p = (p_d − p_n, log(R_d R_nᵀ)),
    ṗ_n = J q̇_n (world-aligned linear and angular velocity). With v_d = a_d = 0 this is
    eq. (8) as printed. J⁻¹ is applied as Jᵀ (J Jᵀ + μ² I)⁻¹ with μ² = 0 when the
    manipulability w = sqrt(det J Jᵀ) ≥ w0 and μ² = μ²_max (1 − w/w0)² below it
    (Nakamura and Hanafusa 1986). TG rows 0-2: M_d, K_d, B_d (6,). W: scratch rows
    (X[N_X_ROWS:], the W_ layout). Returns μ².
    """
    n = J.shape[1]
    e = W[W_E, :6]
    Re = W[W_RE:W_RE + 3, :3]
    for i in range(3):
        e[i] = pd[i] - p[i]
        for j in range(3):
            Re[i, j] = Rd[i, 0] * R[j, 0] + Rd[i, 1] * R[j, 1] + Rd[i, 2] * R[j, 2]
    eo = W[W_EO, :3]
    log3(Re, eo)
    e[3] = eo[0]
    e[4] = eo[1]
    e[5] = eo[2]
    acc = W[W_ACC, :6]
    for k in range(6):
        pdot = 0.0
        for j in range(n):
            pdot += J[k, j] * dq_n[j]
        acc[k] = ad[k] + (TG[G_KD, k] * e[k] + TG[G_BD, k] * (vd[k] - pdot)) / TG[G_MD, k] - Jdq[k]
    A = W[W_A:W_A + 6, :6]
    for i in range(6):
        for k in range(i + 1):
            s = 0.0
            for j in range(n):
                s += J[i, j] * J[k, j]
            A[i, k] = s
            A[k, i] = s
    L = W[W_L:W_L + 6, :6]  # cholesky writes the lower triangle, cho_solve reads only that
    w = cholesky(A, L)
    mu2 = 0.0
    if w < w0:
        mu2 = mu2max * (1.0 - max(w, 0.0) / w0) ** 2
        for i in range(6):
            A[i, i] += mu2
        cholesky(A, L)
    cho_solve(L, acc, acc)
    for j in range(n):
        s = 0.0
        for k in range(6):
            s += J[k, j] * acc[k]
        qdd[j] = s
    return mu2


@njit(cache=True)
def null_space_qdd(M, J, q, dq, qpost, P, qdd):
    """Add the null-space posture task of a redundant arm (n > 6) to the eq. (8) acceleration.

    y = −k_p (q − q_post) − k_v q̇ (the joint-space gains of eq. (7), [1/s²], [1/s]) is
    projected with the dynamically consistent null-space projector (Khatib 1987):
        q̈_null = (I − J̄ J) y,   J̄ = M⁻¹ Jᵀ (J M⁻¹ Jᵀ)⁻¹,
    i.e. the torque τ_null = M q̈_null = (I − Jᵀ J̄ᵀ) M y, which leaves the task acceleration
    J q̈ untouched (J J̄ = I). Without it the arm's self-motion is undamped.
    """
    n = q.shape[0]
    L = np.zeros((n, n))
    if cholesky(M, L) < 0.0:
        return
    y = np.empty(n)
    for i in range(n):
        y[i] = -P[P_JOINT_KP, i] * (q[i] - qpost[i]) - P[P_JOINT_KV, i] * dq[i]
    Z = np.empty((n, 6))  # M⁻¹ Jᵀ
    col = np.empty(n)
    for k in range(6):
        for i in range(n):
            col[i] = J[k, i]
        cho_solve(L, col, col)
        for i in range(n):
            Z[i, k] = col[i]
    A = np.empty((6, 6))  # J M⁻¹ Jᵀ
    s = np.empty(6)
    for a in range(6):
        acc = 0.0
        for i in range(n):
            acc += J[a, i] * y[i]
        s[a] = acc
        for b in range(6):
            acc = 0.0
            for i in range(n):
                acc += J[a, i] * Z[i, b]
            A[a, b] = acc
    LA = np.zeros((6, 6))
    if cholesky(A, LA) <= 0.0:
        return
    cho_solve(LA, s, s)
    for i in range(n):
        acc = y[i]
        for k in range(6):
            acc -= Z[i, k] * s[k]
        qdd[i] += acc


@njit(cache=True)
def joint_qdd(q_n, dq_n, qd, dqd, ddqd, P, qdd):
    """Eq. (7) acceleration: q̈ = q̈_d + k_v (q̇_d − q̇_n) + k_p (q_d − q_n)."""
    for i in range(q_n.shape[0]):
        qdd[i] = ddqd[i] + P[P_JOINT_KV, i] * (dqd[i] - dq_n[i]) + P[P_JOINT_KP, i] * (qd[i] - q_n[i])


@njit(cache=True)
def interp_bound(B, m, i, x):
    """f_i(x) from joint i's piecewise-linear table of m rows, flat outside (as numpy.interp).

    B rows 0..n−1 hold breakpoints, rows n..2n−1 the values (n = B.shape[0] // 2).
    """
    j = B.shape[0] // 2 + i
    if m == 1 or x <= B[i, 0]:
        return B[j, 0]
    if x >= B[i, m - 1]:
        return B[j, m - 1]
    k = 1
    while B[i, k] < x:
        k += 1
    x0 = B[i, k - 1]
    s = (x - x0) / (B[i, k] - x0)
    return B[j, k - 1] + s * (B[j, k] - B[j, k - 1])


@njit(cache=True)
def finish(M, b, qdd, q, dq, P, B, G, X):
    """Eq. (3), the λ law of eq. (10), the feed-forward, saturation and the nominal plant step.

    τ_c = M q̈ + b (eq. 7/8); e_rn = q_n − q_r; τ_a = Kc (ė_rn + Kp e_rn + P_NRIC_KI ∫e_rn);
    to_real = clip(τ_a, ±f(|q̇_r|)), to_nominal = τ_a − to_real; τ = sat(τ_c + τ̂_f + to_real);
    nominal plant M q̈_n + b = τ_c − to_nominal integrated by semi-implicit Euler.
    Without compensation (G[G_SCALARS, SC_COMPENSATE] = 0) τ = sat(τ_c) with τ_c from the measured state. Returns a code (OK, ...).
    The state rows of X change only when the code is OK. The measurement was checked (finite,
    plausible) by the caller.
    """
    n = q.shape[0]
    compensate = G[G_SCALARS, SC_COMPENSATE] != 0.0
    ff_mode = G[G_SCALARS, SC_FF_NOMINAL]  # feed-forward velocity: 0 measured, 1 nominal q̇_n, 2 reference q̇_d
    dt = G[G_SCALARS, SC_DT]
    width = G[G_SCALARS, SC_SIGN_WIDTH]
    tau = X[X_NEXT_TAU]
    tn = X[X_NEXT_TO_NOMINAL]
    for i in range(n):
        tc = b[i]
        for j in range(n):
            tc += M[i, j] * qdd[j]
        X[X_TAU_C, i] = tc
        if not compensate:
            tau[i] = tc
            tn[i] = 0.0
            continue
        e = X[X_QN, i] - q[i]  # e_rn = q_n - q_r [rad]
        de = X[X_DQN, i] - dq[i]
        integ = X[X_INTEGRAL, i] + e * dt
        ta = P[P_AUX_GAIN, i] * (de + P[P_NRIC_KP, i] * e + P[P_NRIC_KI, i] * integ)  # eq. (3)
        f = interp_bound(B, int(P[P_BOUND_ROWS, i]), i, abs(dq[i]))
        tr = min(max(ta, -f), f)  # λ law: |to_real| ≤ f
        v_ff = dq[i] if ff_mode == 0.0 else (X[X_DQN, i] if ff_mode == 1.0 else X[X_DQ_REF, i])
        ff = friction_ff(int(P[P_FRICTION_CODE, i]), P[P_FRICTION:P_FRICTION + N_KERNEL_PARAMS, i], v_ff, width)
        tau[i] = tc + ff + tr
        tn[i] = ta - tr
        X[X_TAU_A, i] = ta
        X[X_TO_REAL, i] = tr
        X[X_TO_NOMINAL, i] = ta - tr
        X[X_BOUND, i] = f
        X[X_TAU_FF, i] = ff
    for i in range(n):
        lim = P[P_TORQUE_LIMIT, i]
        t = min(max(tau[i], -lim), lim)
        if not math.isfinite(t):
            return NONFINITE_RESULT
        tau[i] = t
    if not compensate:
        for i in range(n):
            X[X_TAU, i] = tau[i]
            X[X_QN, i] = q[i]
            X[X_DQN, i] = dq[i]
            X[X_Q_GOOD, i] = q[i]
        return OK
    # nominal plant, eq. (10) second line in this sign convention: q̈_n = q̈ − M⁻¹ to_nominal
    L = X[N_X_ROWS + W_LN:N_X_ROWS + W_LN + n, :n]
    if cholesky(M, L) < 0.0:
        return NONFINITE_RESULT
    cho_solve(L, tn, tn)
    qn_new = X[X_NEXT_QN]
    dqn_new = X[X_NEXT_DQN]
    for i in range(n):
        dqn_new[i] = X[X_DQN, i] + dt * (qdd[i] - tn[i])
        qn_new[i] = X[X_QN, i] + dt * dqn_new[i]
        if not (math.isfinite(dqn_new[i]) and math.isfinite(qn_new[i])):
            return NONFINITE_RESULT
    for i in range(n):
        X[X_INTEGRAL, i] += (X[X_QN, i] - q[i]) * dt
        X[X_DQN, i] = dqn_new[i]
        X[X_QN, i] = qn_new[i]
        X[X_Q_GOOD, i] = q[i]
        X[X_TAU, i] = tau[i]
    return OK


@njit(cache=True)
def tick_task(M, b, J, Jdq, p, R, pd, Rd, vd, ad, t, q, dq, P, B, G, X):
    """One task-space tick (eq. 8 then :func:`finish`); pinocchio terms at the controlled state.

    The controlled state is (q_n, q̇_n) = X[X_QN], X[X_DQN], or the measured (q, q̇) without compensation.
    First the plausibility of the time t [s], the measurement and the target
    (:mod:`~bcfe_tools.control.plausibility`, limits in the P_LIMITS rows): an implausible
    one returns its code before anything is computed or changed.
    """
    code = plausibility.task_shape_code(P.shape[1], q, dq, pd, Rd, vd, ad)
    if code != plausibility.OK:
        return code
    code = plausibility.tick_input_code(t, q, dq, P[P_LIMITS:P_LIMITS + 3])
    if code != plausibility.OK:
        return code
    code = plausibility.task_target_code(pd, Rd, vd, ad)
    if code != plausibility.OK:
        return code
    qdd = X[X_QDD]
    dq_c = X[X_DQN] if G[G_SCALARS, SC_COMPENSATE] != 0.0 else dq
    task_qdd(J, Jdq, p, R, dq_c, pd, Rd, vd, ad, G, G[G_SCALARS, SC_MANIP_THRESHOLD], G[G_SCALARS, SC_MU2_MAX], qdd,
             X[N_X_ROWS:])
    if q.shape[0] > 6:  # redundant arm: null-space posture task (6-joint arms skip it)
        null_space_qdd(M, J, X[X_QN] if G[G_SCALARS, SC_COMPENSATE] != 0.0 else q, dq_c, X[X_POSTURE], P, qdd)
    return finish(M, b, qdd, q, dq, P, B, G, X)


@njit(cache=True)
def tick_joint(M, b, qd, dqd, ddqd, t, q, dq, P, B, G, X):
    """One joint-space tick (eq. 7 then :func:`finish`), after the plausibility checks of
    :func:`tick_task` (the joint-space target against the measurement's range rule)."""
    code = plausibility.joint_shape_code(P.shape[1], q, dq, qd, dqd, ddqd)
    if code != plausibility.OK:
        return code
    L = P[P_LIMITS:P_LIMITS + 3]
    code = plausibility.tick_input_code(t, q, dq, L)
    if code != plausibility.OK:
        return code
    code = plausibility.joint_target_code(qd, dqd, ddqd, L)
    if code != plausibility.OK:
        return code
    qdd = X[X_QDD]
    if G[G_SCALARS, SC_COMPENSATE] != 0.0:
        joint_qdd(X[X_QN], X[X_DQN], qd, dqd, ddqd, P, qdd)
    else:
        joint_qdd(q, dq, qd, dqd, ddqd, P, qdd)
    return finish(M, b, qdd, q, dq, P, B, G, X)


@njit(cache=True)
def rigid_terms(RB, q, dq, G, X, frame):
    """:func:`._rigid.rigid_body` at the controlled state (q_n, q̇_n), or the measured (q, q̇)
    without compensation, into X's rigid-body rows (:func:`_dyn_rows`) → their views."""
    M, b, J, Jdq, p, R = _dyn_rows(X, q.shape[0])
    if G[G_SCALARS, SC_COMPENSATE] != 0.0:
        rigid_body(RB, X[X_QN], X[X_DQN], frame, M, b, J, Jdq, p, R)
    else:
        rigid_body(RB, q, dq, frame, M, b, J, Jdq, p, R)
    return M, b, J, Jdq, p, R


@njit(cache=True)
def tick_task_rb(RB, pd, Rd, vd, ad, t, q, dq, P, B, G, X):
    """:func:`tick_task` with its rigid-body terms computed here (:func:`rigid_terms`, on the
    model array RB) instead of passed in from pinocchio: one compiled call per tick."""
    code = plausibility.task_shape_code(P.shape[1], q, dq, pd, Rd, vd, ad)  # before rigid_terms reads q
    if code != plausibility.OK:
        return code
    M, b, J, Jdq, p, R = rigid_terms(RB, q, dq, G, X, True)
    return tick_task(M, b, J, Jdq, p, R, pd, Rd, vd, ad, t, q, dq, P, B, G, X)


@njit(cache=True)
def tick_joint_rb(RB, qd, dqd, ddqd, t, q, dq, P, B, G, X):
    """:func:`tick_joint` with its M and b computed here (see :func:`tick_task_rb`)."""
    code = plausibility.joint_shape_code(P.shape[1], q, dq, qd, dqd, ddqd)  # before rigid_terms reads q
    if code != plausibility.OK:
        return code
    M, b, _, _, _, _ = rigid_terms(RB, q, dq, G, X, False)
    return tick_joint(M, b, qd, dqd, ddqd, t, q, dq, P, B, G, X)


TICK_KERNELS = ("finish", "tick_task", "tick_joint", "tick_task_rb", "tick_joint_rb")  # the tick's path to friction_ff
_evaluated = set(BUNDLED_CODES)  # kernel codes friction_ff evaluates
_BUNDLED = {name: globals()[name] for name in ("friction_ff", *TICK_KERNELS)}  # the cached, bundled-model kernels


def bundled_kernels() -> bool:
    """True while the tick runs its cached kernels (no :func:`evaluate_models` recompiled them):
    compiled code that calls :func:`tick_task_rb` by its compiled address (the scenario loop)
    sees only those."""
    return friction_ff is _BUNDLED["friction_ff"]


def bundled_models_only() -> None:
    """Back to the tick's cached kernels for the bundled models (after :func:`evaluate_models`)."""
    global _evaluated
    globals().update(_BUNDLED)
    _evaluated = set(BUNDLED_CODES)


def evaluate_models(codes) -> None:
    """Make the tick evaluate the friction models of kernel ``codes`` (0: none): where one is
    not a bundled model (registered from outside bcfe), :data:`friction_ff` becomes the
    dispatch over every registered model (:func:`~bcfe_tools.friction.kernel.friction_ff_for`)
    and the tick's kernels (:data:`TICK_KERNELS`) are compiled again around it, in this
    process (not cached: numba's cache would keep the compiled dispatch). ValueError for a
    code no registered model has."""
    global friction_ff, _evaluated
    from bcfe_tools.friction import MODELS
    from bcfe_tools.friction.kernel import friction_ff_for

    missing = {int(c) for c in codes} - _evaluated - {0}
    if not missing:
        return
    known = {m.kernel_code for m in MODELS.values()}
    if missing - known:
        raise ValueError(f"friction kernel code(s) {sorted(missing - known)} belong to no registered friction model")
    friction_ff = friction_ff_for(MODELS.values())
    g = globals()
    for name in TICK_KERNELS:  # each resolves the next (and friction_ff) from this module's globals
        g[name] = njit(g[name].py_func)
    _evaluated = set(known)
