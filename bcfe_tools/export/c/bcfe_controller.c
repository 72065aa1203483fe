/*
 * bcfe_controller.c -- see bcfe_controller.h. Each function names the numba kernel it
 * mirrors (bcfe_tools/control/_kernels.py, _rigid.py, plausibility.py and the friction models); the
 * arithmetic is written in the same order so that both round alike (compile without
 * -ffast-math; FMA contraction is switched off below).
 */
/* No fused multiply-add contraction, whatever the -std or -march (GCC contracts a*b + c in
 * its GNU modes on FMA targets, clang by default): the numba tick does not contract. */
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#elif defined(__GNUC__)
#pragma GCC optimize("fp-contract=off")
#endif

#include "bcfe_controller.h"

#include <math.h>

/* plausibility limits of targets (bcfe_tools.control.plausibility) */
#define BCFE_P_REACH 10.0
#define BCFE_V_MAX 10.0
#define BCFE_ROT_TOL 1e-3 /* largest |(R R^T - I)_ij| of a target orientation (plausibility.ROT_TOL) */
#define BCFE_A_MAX 1e4
#define BCFE_PI 3.14159265358979323846

/* Python's max(a, b) / min(a, b) (also numba's): the second argument only if it compares. */
static double py_max(double a, double b) { return b > a ? b : a; }
static double py_min(double a, double b) { return b < a ? b : a; }

/* ---- friction feed-forward (friction/kernel.py friction_ff and each model's kernel) ---- */
double bcfe_friction_ff(int code, const double *p, double v, double width)
{
    double s, r;
    if (code == BCFE_FRICTION_NONE)
        return 0.0;
    s = tanh(v / width);
    switch (code) {
    case BCFE_FRICTION_STATIC:
        return s * (p[0] + p[1] * (1.0 - exp(-fabs(v) / p[2])));
    case BCFE_FRICTION_LUGRE:
        r = v / p[2];
        return s * (p[0] + (p[1] - p[0]) * exp(-r * r)) + p[5] * v;
    case BCFE_FRICTION_ASYMMETRIC:
        if (v > 0.0)
            return s * (p[0] + p[1] * (1.0 - exp(-v / p[2])));
        return s * (p[3] + p[4] * (1.0 - exp(v / p[5])));
    default:
        return NAN;
    }
}

/* ---- linear algebra (_kernels.cholesky, cho_solve), row-major with stride m ---- */
static double cholesky(const double *A, double *L, int m)
{
    int i, j, k;
    double prod = 1.0, s, ljj;
    for (j = 0; j < m; ++j) {
        s = A[j * m + j];
        for (k = 0; k < j; ++k)
            s -= L[j * m + k] * L[j * m + k];
        if (!(s > 0.0))
            return -1.0;
        ljj = sqrt(s);
        L[j * m + j] = ljj;
        prod *= ljj;
        for (i = j + 1; i < m; ++i) {
            s = A[i * m + j];
            for (k = 0; k < j; ++k)
                s -= L[i * m + k] * L[j * m + k];
            L[i * m + j] = s / ljj;
        }
    }
    return prod;
}

static void cho_solve(const double *L, const double *b, double *x, int m)
{
    int i, k;
    double s;
    for (i = 0; i < m; ++i) {
        s = b[i];
        for (k = 0; k < i; ++k)
            s -= L[i * m + k] * x[k];
        x[i] = s / L[i * m + i];
    }
    for (i = m - 1; i >= 0; --i) {
        s = x[i];
        for (k = i + 1; k < m; ++k)
            s -= L[k * m + i] * x[k];
        x[i] = s / L[i * m + i];
    }
}

/* _kernels.log3: rotation vector of R (row-major). */
static void log3(const double *R, double *out)
{
    double c = 0.5 * (R[0] + R[4] + R[8] - 1.0);
    double vx, vy, vz, th, k, d, b00, b11, b22, a0, a1, a2, nrm;
    c = py_min(1.0, py_max(-1.0, c));
    vx = R[7] - R[5];
    vy = R[2] - R[6];
    vz = R[3] - R[1];
    th = atan2(0.5 * sqrt(vx * vx + vy * vy + vz * vz), c);
    if (th < 1e-5) {
        k = 0.5 + th * th / 12.0;
        out[0] = k * vx;
        out[1] = k * vy;
        out[2] = k * vz;
    } else if (BCFE_PI - th < 1e-3) {
        d = 1.0 - c;
        b00 = (R[0] - c) / d;
        b11 = (R[4] - c) / d;
        b22 = (R[8] - c) / d;
        if (b00 >= b11 && b00 >= b22) {
            a0 = sqrt(py_max(b00, 0.0));
            a1 = 0.5 * (R[1] + R[3]) / d / a0;
            a2 = 0.5 * (R[2] + R[6]) / d / a0;
        } else if (b11 >= b22) {
            a1 = sqrt(py_max(b11, 0.0));
            a0 = 0.5 * (R[1] + R[3]) / d / a1;
            a2 = 0.5 * (R[5] + R[7]) / d / a1;
        } else {
            a2 = sqrt(py_max(b22, 0.0));
            a0 = 0.5 * (R[2] + R[6]) / d / a2;
            a1 = 0.5 * (R[5] + R[7]) / d / a2;
        }
        if (a0 * vx + a1 * vy + a2 * vz < 0.0) {
            a0 = -a0;
            a1 = -a1;
            a2 = -a2;
        }
        nrm = sqrt(a0 * a0 + a1 * a1 + a2 * a2);
        out[0] = th * a0 / nrm;
        out[1] = th * a1 / nrm;
        out[2] = th * a2 / nrm;
    } else {
        k = th / (2.0 * sin(th));
        out[0] = k * vx;
        out[1] = k * vy;
        out[2] = k * vz;
    }
}

/* ---- plausibility (plausibility.py) ---- */
static int tick_input_code(const bcfe_params *P, double t, const double *q, const double *dq)
{
    int i, n = P->n;
    if (!isfinite(t))
        return BCFE_NON_FINITE;
    for (i = 0; i < n; ++i)
        if (!(isfinite(q[i]) && isfinite(dq[i])))
            return BCFE_NON_FINITE;
    for (i = 0; i < n; ++i) {
        if (q[i] < P->q_lo[i] || q[i] > P->q_hi[i])
            return BCFE_Q_RANGE;
        if (fabs(dq[i]) > P->dq_max[i])
            return BCFE_DQ_LIMIT;
    }
    return BCFE_OK;
}

static int task_target_code(const bcfe_task_target *g)
{
    int i, j, k;
    double s = 0.0;
    const double *R = g->R;
    double det;
    for (i = 0; i < 3; ++i) {
        if (!isfinite(g->p[i]))
            return BCFE_TARGET;
        s += g->p[i] * g->p[i];
        for (j = 0; j < 3; ++j) { /* R R^T = I within BCFE_ROT_TOL (also catches NaN, zeros, all ones) */
            double d = R[3 * i] * R[3 * j] + R[3 * i + 1] * R[3 * j + 1] + R[3 * i + 2] * R[3 * j + 2]
                       - (i == j ? 1.0 : 0.0);
            if (!(fabs(d) <= BCFE_ROT_TOL))
                return BCFE_TARGET;
        }
    }
    det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6])
          + R[2] * (R[3] * R[7] - R[4] * R[6]);
    if (!(det > 0.0)) /* a reflection is no rotation */
        return BCFE_TARGET;
    if (s > BCFE_P_REACH * BCFE_P_REACH)
        return BCFE_TARGET;
    for (k = 0; k < 6; ++k)
        if (!(fabs(g->v[k]) <= BCFE_V_MAX && fabs(g->a[k]) <= BCFE_A_MAX))
            return BCFE_TARGET;
    return BCFE_OK;
}

static int joint_target_code(const bcfe_params *P, const bcfe_joint_target *g)
{
    int i;
    for (i = 0; i < P->n; ++i)
        if (!(P->q_lo[i] <= g->q[i] && g->q[i] <= P->q_hi[i] && fabs(g->dq[i]) <= P->dq_max[i]
              && fabs(g->ddq[i]) <= BCFE_A_MAX))
            return BCFE_TARGET;
    return BCFE_OK;
}

/* ---- nominal controllers ---- */

/* _kernels.task_qdd: eq. (8) acceleration, damped near singularities. */
static void task_qdd(bcfe_ctrl *c, const bcfe_rigid *rb, const double *dq_n, const bcfe_task_target *g)
{
    const bcfe_params *P = &c->p;
    int n = P->n, i, j, k;
    const double *J = rb->J, *R = rb->R, *Rd = g->R;
    double *e = c->e, *Re = c->Re, *eo = c->eo, *acc = c->acc, *A = c->A, *L = c->L;
    double pdot, s, w, mu2, d, w0 = P->manip_threshold;
    for (i = 0; i < 3; ++i) {
        e[i] = g->p[i] - rb->p[i];
        for (j = 0; j < 3; ++j)
            Re[3 * i + j] = Rd[3 * i + 0] * R[3 * j + 0] + Rd[3 * i + 1] * R[3 * j + 1] + Rd[3 * i + 2] * R[3 * j + 2];
    }
    log3(Re, eo);
    e[3] = eo[0];
    e[4] = eo[1];
    e[5] = eo[2];
    for (k = 0; k < 6; ++k) {
        pdot = 0.0;
        for (j = 0; j < n; ++j)
            pdot += J[k * n + j] * dq_n[j];
        acc[k] = g->a[k] + (P->task_kd[k] * e[k] + P->task_bd[k] * (g->v[k] - pdot)) / P->task_md[k] - rb->Jdq[k];
    }
    for (i = 0; i < 6; ++i)
        for (k = 0; k <= i; ++k) {
            s = 0.0;
            for (j = 0; j < n; ++j)
                s += J[i * n + j] * J[k * n + j];
            A[i * 6 + k] = s;
            A[k * 6 + i] = s;
        }
    w = cholesky(A, L, 6);
    mu2 = 0.0;
    if (w < w0) {
        d = 1.0 - py_max(w, 0.0) / w0;
        mu2 = P->mu2_max * (d * d);
        for (i = 0; i < 6; ++i)
            A[i * 6 + i] += mu2;
        cholesky(A, L, 6);
    }
    cho_solve(L, acc, acc, 6);
    for (j = 0; j < n; ++j) {
        s = 0.0;
        for (k = 0; k < 6; ++k)
            s += J[k * n + j] * acc[k];
        c->qdd[j] = s;
    }
}

/* _kernels.null_space_qdd: the dynamically consistent posture task of a redundant arm. */
static void null_space_qdd(bcfe_ctrl *c, const bcfe_rigid *rb, const double *q, const double *dq)
{
    const bcfe_params *P = &c->p;
    int n = P->n, i, k, a, b;
    const double *J = rb->J;
    double *L = c->Lm, *y = c->y, *Z = c->Z, *col = c->col, *A = c->A6, *s = c->s6, *LA = c->LA, acc;
    for (i = 0; i < n * n; ++i)
        L[i] = 0.0;
    if (cholesky(rb->M, L, n) < 0.0)
        return;
    for (i = 0; i < n; ++i)
        y[i] = -P->joint_kp[i] * (q[i] - c->posture[i]) - P->joint_kv[i] * dq[i];
    for (k = 0; k < 6; ++k) {
        for (i = 0; i < n; ++i)
            col[i] = J[k * n + i];
        cho_solve(L, col, col, n);
        for (i = 0; i < n; ++i)
            Z[i * 6 + k] = col[i];
    }
    for (a = 0; a < 6; ++a) {
        acc = 0.0;
        for (i = 0; i < n; ++i)
            acc += J[a * n + i] * y[i];
        s[a] = acc;
        for (b = 0; b < 6; ++b) {
            acc = 0.0;
            for (i = 0; i < n; ++i)
                acc += J[a * n + i] * Z[i * 6 + b];
            A[a * 6 + b] = acc;
        }
    }
    for (i = 0; i < 36; ++i)
        LA[i] = 0.0;
    if (cholesky(A, LA, 6) <= 0.0)
        return;
    cho_solve(LA, s, s, 6);
    for (i = 0; i < n; ++i) {
        acc = y[i];
        for (k = 0; k < 6; ++k)
            acc -= Z[i * 6 + k] * s[k];
        c->qdd[i] += acc;
    }
}

/* _kernels.joint_qdd: eq. (7). */
static void joint_qdd(bcfe_ctrl *c, const double *q_n, const double *dq_n, const bcfe_joint_target *g)
{
    const bcfe_params *P = &c->p;
    int i;
    for (i = 0; i < P->n; ++i)
        c->qdd[i] = g->ddq[i] + P->joint_kv[i] * (g->dq[i] - dq_n[i]) + P->joint_kp[i] * (g->q[i] - q_n[i]);
}

/* _kernels.interp_bound: f_i(x), piecewise linear, flat outside (as numpy.interp). */
static double interp_bound(const bcfe_params *P, int i, double x)
{
    int m = P->bound_rows[i], k;
    const double *v = P->bound_v[i], *f = P->bound_f[i];
    double x0, s;
    if (m == 1 || x <= v[0])
        return f[0];
    if (x >= v[m - 1])
        return f[m - 1];
    k = 1;
    while (v[k] < x)
        ++k;
    x0 = v[k - 1];
    s = (x - x0) / (v[k] - x0);
    return f[k - 1] + s * (f[k] - f[k - 1]);
}

/* _kernels.finish: eq. (3), the lambda law of eq. (10), feed-forward, saturation, nominal step. */
static int finish(bcfe_ctrl *c, const double *M, const double *bv, const double *q, const double *dq)
{
    const bcfe_params *P = &c->p;
    int n = P->n, i, j, compensate = P->compensate;
    double dt = P->dt, width = P->sign_width;
    double *tau = c->next_tau, *tn = c->next_tn, *qdd = c->qdd;
    double tc, e, de, integ, ta, f, tr, v_ff, ff, lim, t;
    for (i = 0; i < n; ++i) {
        tc = bv[i];
        for (j = 0; j < n; ++j)
            tc += M[i * n + j] * qdd[j];
        c->tau_c[i] = tc;
        if (!compensate) {
            tau[i] = tc;
            tn[i] = 0.0;
            continue;
        }
        e = c->qn[i] - q[i];
        de = c->dqn[i] - dq[i];
        integ = c->integral[i] + e * dt;
        ta = P->aux_gain[i] * (de + P->nric_kp[i] * e + P->nric_ki[i] * integ); /* eq. (3) */
        f = interp_bound(P, i, fabs(dq[i]));
        tr = py_min(py_max(ta, -f), f); /* lambda law: |to_real| <= f */
        v_ff = P->ff_velocity == 0 ? dq[i] : c->dqn[i];
        ff = bcfe_friction_ff(P->friction_code[i], P->friction[i], v_ff, width);
        tau[i] = tc + ff + tr;
        tn[i] = ta - tr;
        c->tau_a[i] = ta;
        c->to_real[i] = tr;
        c->to_nominal[i] = ta - tr;
        c->bound[i] = f;
        c->tau_ff[i] = ff;
    }
    for (i = 0; i < n; ++i) {
        lim = P->torque_limit[i];
        t = py_min(py_max(tau[i], -lim), lim);
        if (!isfinite(t))
            return BCFE_NONFINITE_RESULT;
        tau[i] = t;
    }
    if (!compensate) {
        for (i = 0; i < n; ++i) {
            c->tau[i] = tau[i];
            c->qn[i] = q[i];
            c->dqn[i] = dq[i];
            c->q_good[i] = q[i];
        }
        return BCFE_OK;
    }
    /* nominal plant: ddq_n = ddq - M^-1 to_nominal */
    if (cholesky(M, c->Ln, n) < 0.0)
        return BCFE_NONFINITE_RESULT;
    cho_solve(c->Ln, tn, tn, n);
    for (i = 0; i < n; ++i) {
        c->next_dqn[i] = c->dqn[i] + dt * (qdd[i] - tn[i]);
        c->next_qn[i] = c->qn[i] + dt * c->next_dqn[i];
        if (!(isfinite(c->next_dqn[i]) && isfinite(c->next_qn[i])))
            return BCFE_NONFINITE_RESULT;
    }
    for (i = 0; i < n; ++i) {
        c->integral[i] += (c->qn[i] - q[i]) * dt;
        c->dqn[i] = c->next_dqn[i];
        c->qn[i] = c->next_qn[i];
        c->q_good[i] = q[i];
        c->tau[i] = tau[i];
    }
    return BCFE_OK;
}

/* ---- rigid-body terms (_rigid.rigid_body) ---- */
#define CROSS(a0, a1, a2, b0, b1, b2, r0, r1, r2) \
    do { r0 = (a1) * (b2) - (a2) * (b1); r1 = (a2) * (b0) - (a0) * (b2); r2 = (a0) * (b1) - (a1) * (b0); } while (0)

void bcfe_rigid_terms(const bcfe_params *P, const double *q, const double *v, int frame, bcfe_rigid *out,
                      bcfe_rigid_work *W)
{
    int n = P->n, j, i, k, a, cc, par, f;
    double gx = P->gravity[0], gy = P->gravity[1], gz = P->gravity[2];
    double *M = out->M, *b = out->b;
    for (j = 0; j < n; ++j) {
        const bcfe_body *r = &P->body[j];
        bcfe_rigid_work *w = &W[j];
        const double *rp = r->rpl, *I = r->inertia;
        double ax = r->axis[0], ay = r->axis[1], az = r->axis[2];
        double c = cos(q[j]), s = sin(q[j]), t1 = 1.0 - c;
        double q00, q01, q02, q10, q11, q12, q20, q21, q22;
        double L00, L01, L02, L10, L11, L12, L20, L21, L22, tx, ty, tz;
        double ox, oy, oz, pwx, pwy, pwz, pax, pay, paz, pvx, pvy, pvz;
        double rx, ry, rz, vox, voy, voz, aox, aoy, aoz, cx, cy, cz, ex, ey, ez, fx, fy, fz;
        double R00, R01, R02, R10, R11, R12, R20, R21, R22, zx, zy, zz, vj, wx, wy, wz, alx, aly, alz;
        double m, lx, ly, lz, clx, cly, clz;
        double T00, T01, T02, T10, T11, T12, T20, T21, T22, I00, I01, I02, I11, I12, I22;
        double hx, hy, hz, Iwx, Iwy, Iwz, gwx, gwy, gwz, nx, ny, nz, px, py, pz, mx, my, mz, pp;
        par = r->parent;
        q00 = c + ax * ax * t1;
        q01 = ax * ay * t1 - az * s;
        q02 = ax * az * t1 + ay * s;
        q10 = ay * ax * t1 + az * s;
        q11 = c + ay * ay * t1;
        q12 = ay * az * t1 - ax * s;
        q20 = az * ax * t1 - ay * s;
        q21 = az * ay * t1 + ax * s;
        q22 = c + az * az * t1;
        L00 = rp[0] * q00 + rp[1] * q10 + rp[2] * q20;
        L01 = rp[0] * q01 + rp[1] * q11 + rp[2] * q21;
        L02 = rp[0] * q02 + rp[1] * q12 + rp[2] * q22;
        L10 = rp[3] * q00 + rp[4] * q10 + rp[5] * q20;
        L11 = rp[3] * q01 + rp[4] * q11 + rp[5] * q21;
        L12 = rp[3] * q02 + rp[4] * q12 + rp[5] * q22;
        L20 = rp[6] * q00 + rp[7] * q10 + rp[8] * q20;
        L21 = rp[6] * q01 + rp[7] * q11 + rp[8] * q21;
        L22 = rp[6] * q02 + rp[7] * q12 + rp[8] * q22;
        tx = r->tpl[0];
        ty = r->tpl[1];
        tz = r->tpl[2];
        if (par < 0) {
            w->R[0] = L00; w->R[1] = L01; w->R[2] = L02;
            w->R[3] = L10; w->R[4] = L11; w->R[5] = L12;
            w->R[6] = L20; w->R[7] = L21; w->R[8] = L22;
            ox = tx; oy = ty; oz = tz;
            pwx = pwy = pwz = 0.0;
            pax = pay = paz = 0.0;
            vox = voy = voz = 0.0;
            aox = aoy = aoz = 0.0;
        } else {
            const bcfe_rigid_work *pr = &W[par];
            double P00 = pr->R[0], P01 = pr->R[1], P02 = pr->R[2];
            double P10 = pr->R[3], P11 = pr->R[4], P12 = pr->R[5];
            double P20 = pr->R[6], P21 = pr->R[7], P22 = pr->R[8];
            w->R[0] = P00 * L00 + P01 * L10 + P02 * L20;
            w->R[1] = P00 * L01 + P01 * L11 + P02 * L21;
            w->R[2] = P00 * L02 + P01 * L12 + P02 * L22;
            w->R[3] = P10 * L00 + P11 * L10 + P12 * L20;
            w->R[4] = P10 * L01 + P11 * L11 + P12 * L21;
            w->R[5] = P10 * L02 + P11 * L12 + P12 * L22;
            w->R[6] = P20 * L00 + P21 * L10 + P22 * L20;
            w->R[7] = P20 * L01 + P21 * L11 + P22 * L21;
            w->R[8] = P20 * L02 + P21 * L12 + P22 * L22;
            rx = P00 * tx + P01 * ty + P02 * tz;
            ry = P10 * tx + P11 * ty + P12 * tz;
            rz = P20 * tx + P21 * ty + P22 * tz;
            ox = pr->o[0] + rx;
            oy = pr->o[1] + ry;
            oz = pr->o[2] + rz;
            pwx = pr->w[0]; pwy = pr->w[1]; pwz = pr->w[2];
            pax = pr->al[0]; pay = pr->al[1]; paz = pr->al[2];
            pvx = pr->vo[0]; pvy = pr->vo[1]; pvz = pr->vo[2];
            CROSS(pwx, pwy, pwz, rx, ry, rz, cx, cy, cz);
            vox = pvx + cx; voy = pvy + cy; voz = pvz + cz;
            CROSS(pax, pay, paz, rx, ry, rz, ex, ey, ez);
            CROSS(pwx, pwy, pwz, cx, cy, cz, fx, fy, fz);
            aox = pr->ao[0] + ex + fx;
            aoy = pr->ao[1] + ey + fy;
            aoz = pr->ao[2] + ez + fz;
        }
        R00 = w->R[0]; R01 = w->R[1]; R02 = w->R[2];
        R10 = w->R[3]; R11 = w->R[4]; R12 = w->R[5];
        R20 = w->R[6]; R21 = w->R[7]; R22 = w->R[8];
        zx = R00 * ax + R01 * ay + R02 * az;
        zy = R10 * ax + R11 * ay + R12 * az;
        zz = R20 * ax + R21 * ay + R22 * az;
        vj = v[j];
        wx = pwx + zx * vj; wy = pwy + zy * vj; wz = pwz + zz * vj;
        CROSS(pwx, pwy, pwz, zx, zy, zz, cx, cy, cz);
        alx = pax + cx * vj; aly = pay + cy * vj; alz = paz + cz * vj;
        w->o[0] = ox; w->o[1] = oy; w->o[2] = oz;
        w->z[0] = zx; w->z[1] = zy; w->z[2] = zz;
        w->w[0] = wx; w->w[1] = wy; w->w[2] = wz;
        w->al[0] = alx; w->al[1] = aly; w->al[2] = alz;
        w->vo[0] = vox; w->vo[1] = voy; w->vo[2] = voz;
        w->ao[0] = aox; w->ao[1] = aoy; w->ao[2] = aoz;
        m = r->mass;
        lx = r->lever[0]; ly = r->lever[1]; lz = r->lever[2];
        clx = R00 * lx + R01 * ly + R02 * lz;
        cly = R10 * lx + R11 * ly + R12 * lz;
        clz = R20 * lx + R21 * ly + R22 * lz;
        T00 = R00 * I[0] + R01 * I[3] + R02 * I[6];
        T01 = R00 * I[1] + R01 * I[4] + R02 * I[7];
        T02 = R00 * I[2] + R01 * I[5] + R02 * I[8];
        T10 = R10 * I[0] + R11 * I[3] + R12 * I[6];
        T11 = R10 * I[1] + R11 * I[4] + R12 * I[7];
        T12 = R10 * I[2] + R11 * I[5] + R12 * I[8];
        T20 = R20 * I[0] + R21 * I[3] + R22 * I[6];
        T21 = R20 * I[1] + R21 * I[4] + R22 * I[7];
        T22 = R20 * I[2] + R21 * I[5] + R22 * I[8];
        I00 = T00 * R00 + T01 * R01 + T02 * R02;
        I01 = T00 * R10 + T01 * R11 + T02 * R12;
        I02 = T00 * R20 + T01 * R21 + T02 * R22;
        I11 = T10 * R10 + T11 * R11 + T12 * R12;
        I12 = T10 * R20 + T11 * R21 + T12 * R22;
        I22 = T20 * R20 + T21 * R21 + T22 * R22;
        CROSS(alx, aly, alz, clx, cly, clz, ex, ey, ez);
        CROSS(wx, wy, wz, clx, cly, clz, hx, hy, hz);
        CROSS(wx, wy, wz, hx, hy, hz, fx, fy, fz);
        fx = m * (aox + ex + fx - gx);
        fy = m * (aoy + ey + fy - gy);
        fz = m * (aoz + ez + fz - gz);
        Iwx = I00 * wx + I01 * wy + I02 * wz;
        Iwy = I01 * wx + I11 * wy + I12 * wz;
        Iwz = I02 * wx + I12 * wy + I22 * wz;
        CROSS(wx, wy, wz, Iwx, Iwy, Iwz, gwx, gwy, gwz);
        nx = I00 * alx + I01 * aly + I02 * alz + gwx;
        ny = I01 * alx + I11 * aly + I12 * alz + gwy;
        nz = I02 * alx + I12 * aly + I22 * alz + gwz;
        px = ox + clx; py = oy + cly; pz = oz + clz;
        CROSS(px, py, pz, fx, fy, fz, mx, my, mz);
        w->f[0] = fx; w->f[1] = fy; w->f[2] = fz;
        w->nm[0] = mx + nx; w->nm[1] = my + ny; w->nm[2] = mz + nz;
        w->cm = m;
        w->ch[0] = m * px; w->ch[1] = m * py; w->ch[2] = m * pz;
        pp = px * px + py * py + pz * pz;
        w->ci[0] = I00 + m * (pp - px * px);
        w->ci[1] = I01 - m * px * py;
        w->ci[2] = I02 - m * px * pz;
        w->ci[3] = I01 - m * px * py;
        w->ci[4] = I11 + m * (pp - py * py);
        w->ci[5] = I12 - m * py * pz;
        w->ci[6] = I02 - m * px * pz;
        w->ci[7] = I12 - m * py * pz;
        w->ci[8] = I22 + m * (pp - pz * pz);
    }
    for (i = 0; i < n * n; ++i)
        M[i] = 0.0;
    for (j = n - 1; j >= 0; --j) {
        bcfe_rigid_work *w = &W[j];
        double ox = w->o[0], oy = w->o[1], oz = w->o[2], zx = w->z[0], zy = w->z[1], zz = w->z[2];
        double mx, my, mz, cm, hx, hy, hz, vx, vy, vz, ax_, ay_, az_, Lx, Ly, Lz, bx, by, bz, Hx, Hy, Hz;
        CROSS(ox, oy, oz, w->f[0], w->f[1], w->f[2], mx, my, mz);
        b[j] = zx * (w->nm[0] - mx) + zy * (w->nm[1] - my) + zz * (w->nm[2] - mz);
        cm = w->cm;
        hx = w->ch[0]; hy = w->ch[1]; hz = w->ch[2];
        CROSS(ox, oy, oz, zx, zy, zz, vx, vy, vz);
        CROSS(zx, zy, zz, hx, hy, hz, ax_, ay_, az_);
        Lx = cm * vx + ax_; Ly = cm * vy + ay_; Lz = cm * vz + az_;
        CROSS(hx, hy, hz, vx, vy, vz, bx, by, bz);
        Hx = w->ci[0] * zx + w->ci[1] * zy + w->ci[2] * zz + bx;
        Hy = w->ci[3] * zx + w->ci[4] * zy + w->ci[5] * zz + by;
        Hz = w->ci[6] * zx + w->ci[7] * zy + w->ci[8] * zz + bz;
        i = j;
        while (i >= 0) {
            const bcfe_rigid_work *ri = &W[i];
            double uix = ri->z[0], uiy = ri->z[1], uiz = ri->z[2], six, siy, siz, mij;
            CROSS(ri->o[0], ri->o[1], ri->o[2], uix, uiy, uiz, six, siy, siz);
            mij = uix * Hx + uiy * Hy + uiz * Hz + six * Lx + siy * Ly + siz * Lz;
            M[i * n + j] = mij;
            M[j * n + i] = mij;
            i = P->body[i].parent;
        }
        M[j * n + j] += P->body[j].armature;
        par = P->body[j].parent;
        if (par >= 0) {
            bcfe_rigid_work *pr = &W[par];
            for (k = 0; k < 3; ++k) {
                pr->f[k] += w->f[k];
                pr->nm[k] += w->nm[k];
                pr->ch[k] += w->ch[k];
            }
            for (k = 0; k < 9; ++k)
                pr->ci[k] += w->ci[k];
            pr->cm += cm;
        }
    }
    if (!frame)
        return;
    f = P->frame_parent;
    {
        const bcfe_rigid_work *rf = &W[f];
        const double *gr = P->frame_rpl, *gt = P->frame_tpl;
        double *p = out->p, *R = out->R, *J = out->J, *Jdq = out->Jdq;
        double rx, ry, rz, wx, wy, wz, alx, aly, alz, ex, ey, ez, cx, cy, cz, hx, hy, hz;
        for (a = 0; a < 3; ++a) {
            for (cc = 0; cc < 3; ++cc)
                R[3 * a + cc] = (rf->R[3 * a] * gr[cc] + rf->R[3 * a + 1] * gr[3 + cc] + rf->R[3 * a + 2] * gr[6 + cc]);
            p[a] = rf->o[a] + (rf->R[3 * a] * gt[0] + rf->R[3 * a + 1] * gt[1] + rf->R[3 * a + 2] * gt[2]);
        }
        for (i = 0; i < 6 * n; ++i)
            J[i] = 0.0;
        i = f;
        while (i >= 0) {
            const bcfe_rigid_work *ri = &W[i];
            double zx = ri->z[0], zy = ri->z[1], zz = ri->z[2];
            CROSS(zx, zy, zz, p[0] - ri->o[0], p[1] - ri->o[1], p[2] - ri->o[2], cx, cy, cz);
            J[0 * n + i] = cx; J[1 * n + i] = cy; J[2 * n + i] = cz;
            J[3 * n + i] = zx; J[4 * n + i] = zy; J[5 * n + i] = zz;
            i = P->body[i].parent;
        }
        rx = p[0] - rf->o[0]; ry = p[1] - rf->o[1]; rz = p[2] - rf->o[2];
        wx = rf->w[0]; wy = rf->w[1]; wz = rf->w[2];
        alx = rf->al[0]; aly = rf->al[1]; alz = rf->al[2];
        CROSS(alx, aly, alz, rx, ry, rz, ex, ey, ez);
        CROSS(wx, wy, wz, rx, ry, rz, cx, cy, cz);
        CROSS(wx, wy, wz, cx, cy, cz, hx, hy, hz);
        Jdq[0] = rf->ao[0] + ex + hx;
        Jdq[1] = rf->ao[1] + ey + hy;
        Jdq[2] = rf->ao[2] + ez + hz;
        Jdq[3] = alx; Jdq[4] = aly; Jdq[5] = alz;
    }
}

/* ---- life cycle ---- */
static void zero(double *x, int m)
{
    int i;
    for (i = 0; i < m; ++i)
        x[i] = 0.0;
}

int bcfe_ctrl_init(bcfe_ctrl *c, const bcfe_params *p)
{
    if (c == NULL || p == NULL || p->n < 1 || p->n > BCFE_MAX_JOINTS)
        return BCFE_E_ARGUMENT;
    c->p = *p;
    c->ready = 0;
    c->fault = 0;
    c->fault_code = BCFE_OK;
    return BCFE_OK;
}

int bcfe_ctrl_reset(bcfe_ctrl *c, const double *q, const double *dq)
{
    const bcfe_params *P;
    int n, i, j;
    if (c == NULL || q == NULL)
        return BCFE_E_ARGUMENT;
    P = &c->p;
    n = P->n;
    for (i = 0; i < n; ++i)
        if (!isfinite(q[i]) || (dq != NULL && !isfinite(dq[i])))
            return BCFE_E_ARGUMENT;
    zero(c->y, n); /* zero velocity */
    if (P->compensate && P->has_model) { /* checks.check_sampling: dt (K + 1/gamma^2) / m_eff < 2 */
        bcfe_rigid_terms(P, q, c->y, 0, &c->rb, c->rw);
        if (cholesky(c->rb.M, c->Ln, n) < 0.0)
            return BCFE_E_SAMPLING;
        for (i = 0; i < n; ++i) {
            for (j = 0; j < n; ++j)
                c->col[j] = i == j ? 1.0 : 0.0;
            cho_solve(c->Ln, c->col, c->col, n);
            if (!(P->dt * P->aux_gain[i] * c->col[i] < 2.0)) /* m_eff = 1 / (M^-1)_ii */
                return BCFE_E_SAMPLING;
        }
    }
    zero(c->integral, n);
    zero(c->tau, n);
    zero(c->tau_c, n);
    zero(c->tau_a, n);
    zero(c->to_real, n);
    zero(c->to_nominal, n);
    zero(c->bound, n);
    zero(c->tau_ff, n);
    zero(c->hold, n);
    for (i = 0; i < n; ++i) {
        c->qn[i] = q[i];
        c->dqn[i] = dq == NULL ? 0.0 : dq[i];
        c->q_good[i] = q[i];
        c->posture[i] = q[i];
    }
    c->fault = 0;
    c->fault_code = BCFE_OK;
    c->ready = 1;
    return BCFE_OK;
}

void bcfe_ctrl_dynamics_state(const bcfe_ctrl *c, const double *q, const double *dq, const double **qs,
                              const double **vs)
{
    *qs = c->p.compensate ? c->qn : q;
    *vs = c->p.compensate ? c->dqn : dq;
}

const double *bcfe_ctrl_signal(const bcfe_ctrl *c, int which)
{
    switch (which) {
    case BCFE_SIG_TAU: return c->tau;
    case BCFE_SIG_TAU_C: return c->tau_c;
    case BCFE_SIG_TAU_A: return c->tau_a;
    case BCFE_SIG_TO_REAL: return c->to_real;
    case BCFE_SIG_TO_NOMINAL: return c->to_nominal;
    case BCFE_SIG_BOUND: return c->bound;
    case BCFE_SIG_TAU_FF: return c->tau_ff;
    case BCFE_SIG_Q_N: return c->qn;
    case BCFE_SIG_DQ_N: return c->dqn;
    default: return NULL;
    }
}

int bcfe_ctrl_fault(const bcfe_ctrl *c) { return c->fault ? c->fault_code : BCFE_OK; }

const double *bcfe_ctrl_hold_state(const bcfe_ctrl *c) { return c->q_good; }

void bcfe_ctrl_set_hold(bcfe_ctrl *c, const double *g)
{
    int i;
    double lim;
    for (i = 0; i < c->p.n; ++i) {
        lim = c->p.torque_limit[i];
        c->hold[i] = py_min(py_max(g[i], -lim), lim);
        c->tau[i] = c->hold[i];
    }
}

/* BoundedNric.set_temperature (feedforward.friction_at_temperature, FrictionModel.at_temperature) */
void bcfe_ctrl_set_temperature(bcfe_ctrl *c, const double *temp)
{
    bcfe_params *P = &c->p;
    int i, k;
    double dT, fc, fv;
    if (!P->compensate)
        return;
    for (i = 0; i < P->n; ++i) {
        for (k = 0; k < BCFE_FRICTION_PARAMS; ++k)
            P->friction[i][k] = P->friction_ref[i][k];
        if (!P->temp_has[i] || temp == NULL || !isfinite(temp[i]))
            continue;
        dT = temp[i] - P->temp_t_ref[i];
        fc = py_max(1.0 + P->temp_a_coulomb[i] * dT, 0.1);
        fv = py_max(1.0 + P->temp_a_viscous[i] * dT, 0.1);
        for (k = 0; k < BCFE_FRICTION_PARAMS; ++k)
            if (P->temp_kind[i][k] == 1)
                P->friction[i][k] = P->friction_ref[i][k] * fc;
            else if (P->temp_kind[i][k] == 2)
                P->friction[i][k] = P->friction_ref[i][k] * fv;
    }
}

/* BoundedNric._enter_fault: latch, hold sat(g(q_good)), clear the last tick's quantities. */
static void enter_fault(bcfe_ctrl *c, int code)
{
    int n = c->p.n;
    c->fault = 1;
    c->fault_code = code;
    zero(c->tau_c, n);
    zero(c->tau_a, n);
    zero(c->to_real, n);
    zero(c->to_nominal, n);
    zero(c->bound, n);
    zero(c->tau_ff, n);
    zero(c->hold, n);
    if (c->p.has_model) {
        zero(c->y, n);
        bcfe_rigid_terms(&c->p, c->q_good, c->y, 0, &c->rb, c->rw);
        bcfe_ctrl_set_hold(c, c->rb.b);
    } else {
        bcfe_ctrl_set_hold(c, c->hold); /* zeros until the caller gives g(q_good) */
    }
}

static int begin(bcfe_ctrl *c, const double *q, const double *dq, const void *target, double *tau)
{
    int i;
    if (c == NULL || q == NULL || dq == NULL || target == NULL || tau == NULL)
        return BCFE_E_ARGUMENT;
    if (!c->ready)
        return BCFE_E_NOT_RESET;
    if (c->fault) {
        for (i = 0; i < c->p.n; ++i)
            tau[i] = c->hold[i];
        return BCFE_HOLD;
    }
    return BCFE_OK;
}

static int end(bcfe_ctrl *c, int code, double *tau)
{
    int i;
    if (code != BCFE_OK)
        enter_fault(c, code);
    for (i = 0; i < c->p.n; ++i)
        tau[i] = c->fault ? c->hold[i] : c->tau[i];
    return code;
}

/* _kernels.tick_task */
static int tick_task(bcfe_ctrl *c, const bcfe_rigid *rb, double t, const double *q, const double *dq,
                     const bcfe_task_target *g)
{
    int code = tick_input_code(&c->p, t, q, dq);
    const double *dq_c;
    if (code != BCFE_OK)
        return code;
    code = task_target_code(g);
    if (code != BCFE_OK)
        return code;
    dq_c = c->p.compensate ? c->dqn : dq;
    task_qdd(c, rb, dq_c, g);
    if (c->p.n > 6)
        null_space_qdd(c, rb, c->p.compensate ? c->qn : q, dq_c);
    return finish(c, rb->M, rb->b, q, dq);
}

/* _kernels.tick_joint */
static int tick_joint(bcfe_ctrl *c, const bcfe_rigid *rb, double t, const double *q, const double *dq,
                      const bcfe_joint_target *g)
{
    int code = tick_input_code(&c->p, t, q, dq);
    if (code != BCFE_OK)
        return code;
    code = joint_target_code(&c->p, g);
    if (code != BCFE_OK)
        return code;
    if (c->p.compensate)
        joint_qdd(c, c->qn, c->dqn, g);
    else
        joint_qdd(c, q, dq, g);
    return finish(c, rb->M, rb->b, q, dq);
}

int bcfe_ctrl_step_task(bcfe_ctrl *c, const bcfe_rigid *rb, double t, const double *q, const double *dq,
                        const bcfe_task_target *target, double *tau)
{
    int code = begin(c, q, dq, target, tau);
    if (code != BCFE_OK)
        return code;
    if (rb == NULL)
        return BCFE_E_ARGUMENT;
    if (c->p.n < 6)
        return BCFE_E_TASK_SPACE;
    return end(c, tick_task(c, rb, t, q, dq, target), tau);
}

int bcfe_ctrl_step_joint(bcfe_ctrl *c, const bcfe_rigid *rb, double t, const double *q, const double *dq,
                         const bcfe_joint_target *target, double *tau)
{
    int code = begin(c, q, dq, target, tau);
    if (code != BCFE_OK)
        return code;
    if (rb == NULL)
        return BCFE_E_ARGUMENT;
    return end(c, tick_joint(c, rb, t, q, dq, target), tau);
}

int bcfe_ctrl_step_task_model(bcfe_ctrl *c, double t, const double *q, const double *dq,
                              const bcfe_task_target *target, double *tau)
{
    const double *qs, *vs;
    int code = begin(c, q, dq, target, tau);
    if (code != BCFE_OK)
        return code;
    if (!c->p.has_model)
        return BCFE_E_NO_MODEL;
    if (c->p.n < 6)
        return BCFE_E_TASK_SPACE;
    bcfe_ctrl_dynamics_state(c, q, dq, &qs, &vs);
    bcfe_rigid_terms(&c->p, qs, vs, 1, &c->rb, c->rw);
    return end(c, tick_task(c, &c->rb, t, q, dq, target), tau);
}

int bcfe_ctrl_step_joint_model(bcfe_ctrl *c, double t, const double *q, const double *dq,
                               const bcfe_joint_target *target, double *tau)
{
    const double *qs, *vs;
    int code = begin(c, q, dq, target, tau);
    if (code != BCFE_OK)
        return code;
    if (!c->p.has_model)
        return BCFE_E_NO_MODEL;
    bcfe_ctrl_dynamics_state(c, q, dq, &qs, &vs);
    bcfe_rigid_terms(&c->p, qs, vs, 0, &c->rb, c->rw);
    return end(c, tick_joint(c, &c->rb, t, q, dq, target), tau);
}

/* ---- the parameter block ----
 * header (11): magic, version, n, m (bound rows max), has_model, compensate, ff_velocity,
 *              dt, sign_width, manip_threshold, mu2_max
 * joints (17 rows x n, row-major): aux_gain, nric_kp, nric_ki, torque_limit, friction[0..5],
 *              joint_kp, joint_kv, friction_code, bound_rows, q_lo, q_hi, dq_max
 * bounds (2n x m): n rows of breakpoints, then n rows of values
 * task gains (18): M_d, K_d, B_d
 * temperature (10 per joint): has a law, a_coulomb, a_viscous, t_ref, kind of each friction parameter (6)
 * model (has_model; 30 per joint): parent, rpl[9], tpl[3], axis[3], mass, lever[3], inertia[9], armature
 *       then 16: frame parent, frame rpl[9], frame tpl[3], gravity[3]
 */
#define BLOCK_HEADER 11
#define BLOCK_JOINT_ROWS 17
#define BLOCK_TASK 18
#define BLOCK_TEMP 10
#define BLOCK_BODY 30
#define BLOCK_FRAME 16

size_t bcfe_block_length(int n, int m, int has_model)
{
    size_t un = (size_t)n, um = (size_t)m;
    return BLOCK_HEADER + BLOCK_JOINT_ROWS * un + 2 * un * um + BLOCK_TASK + BLOCK_TEMP * un
        + (has_model ? BLOCK_BODY * un + BLOCK_FRAME : 0);
}

static int is_int_in(double x, int lo, int hi) { return x >= lo && x <= hi && x == floor(x); }

#define REJECT(k) do { if (bad_index != NULL) *bad_index = (k); return BCFE_E_BLOCK; } while (0)

int bcfe_params_load(bcfe_params *P, const double *B, size_t length, size_t *bad_index)
{
    int n, m, i, k, r;
    size_t o, jo, bo, to, mo, idx;
    if (P == NULL || B == NULL || length < BLOCK_HEADER)
        REJECT(0);
    if (B[0] != BCFE_BLOCK_MAGIC)
        REJECT(0);
    if (B[1] != BCFE_BLOCK_VERSION)
        REJECT(1);
    if (!is_int_in(B[2], 1, BCFE_MAX_JOINTS))
        REJECT(2);
    if (!is_int_in(B[3], 1, BCFE_MAX_BOUND_ROWS))
        REJECT(3);
    if (!is_int_in(B[4], 0, 1))
        REJECT(4);
    n = (int)B[2];
    m = (int)B[3];
    P->n = n;
    P->bound_rows_max = m;
    P->has_model = (int)B[4];
    if (length != bcfe_block_length(n, m, P->has_model))
        REJECT(length < bcfe_block_length(n, m, P->has_model) ? length : bcfe_block_length(n, m, P->has_model));
    if (!is_int_in(B[5], 0, 1))
        REJECT(5);
    if (!is_int_in(B[6], 0, 1))
        REJECT(6);
    P->compensate = (int)B[5];
    P->ff_velocity = (int)B[6];
    P->dt = B[7];
    P->sign_width = B[8];
    P->manip_threshold = B[9];
    P->mu2_max = B[10];
    if (!(isfinite(P->dt) && P->dt > 0.0))
        REJECT(7);
    if (!(isfinite(P->sign_width) && P->sign_width > 0.0))
        REJECT(8);
    if (!(isfinite(P->manip_threshold) && P->manip_threshold > 0.0))
        REJECT(9);
    if (!(isfinite(P->mu2_max) && P->mu2_max >= 0.0))
        REJECT(10);
    jo = BLOCK_HEADER;
    for (r = 0; r < BLOCK_JOINT_ROWS; ++r)
        for (i = 0; i < n; ++i) {
            idx = jo + (size_t)r * n + i;
            if (!isfinite(B[idx]))
                REJECT(idx);
        }
#define JROW(r, i) B[jo + (size_t)(r) * n + (i)]
    for (i = 0; i < n; ++i) {
        P->aux_gain[i] = JROW(0, i);
        P->nric_kp[i] = JROW(1, i);
        P->nric_ki[i] = JROW(2, i);
        P->torque_limit[i] = JROW(3, i);
        for (k = 0; k < BCFE_FRICTION_PARAMS; ++k)
            P->friction[i][k] = JROW(4 + k, i);
        P->joint_kp[i] = JROW(10, i);
        P->joint_kv[i] = JROW(11, i);
        if (!is_int_in(JROW(12, i), 0, 3))
            REJECT(jo + 12 * (size_t)n + i);
        P->friction_code[i] = (int)JROW(12, i);
        if (!is_int_in(JROW(13, i), 1, m))
            REJECT(jo + 13 * (size_t)n + i);
        P->bound_rows[i] = (int)JROW(13, i);
        P->q_lo[i] = JROW(14, i);
        P->q_hi[i] = JROW(15, i);
        P->dq_max[i] = JROW(16, i);
        if (!(P->aux_gain[i] >= 0.0))
            REJECT(jo + i);
        if (!(P->torque_limit[i] > 0.0))
            REJECT(jo + 3 * (size_t)n + i);
        if (!(P->q_lo[i] < P->q_hi[i]))
            REJECT(jo + 15 * (size_t)n + i);
        if (!(P->dq_max[i] > 0.0))
            REJECT(jo + 16 * (size_t)n + i);
    }
#undef JROW
    bo = jo + BLOCK_JOINT_ROWS * (size_t)n;
    for (i = 0; i < n; ++i)
        for (k = 0; k < m; ++k) {
            size_t iv = bo + (size_t)i * m + k, iF = bo + ((size_t)n + i) * m + k;
            P->bound_v[i][k] = B[iv];
            P->bound_f[i][k] = B[iF];
            if (k < P->bound_rows[i]) {
                if (!(isfinite(B[iv]) && B[iv] >= 0.0) || (k > 0 && !(B[iv] > B[iv - 1])))
                    REJECT(iv);
                if (!(B[iF] >= 0.0)) /* +inf allowed (plain NRIC), NaN not */
                    REJECT(iF);
            }
        }
    to = bo + 2 * (size_t)n * m;
    for (k = 0; k < 6; ++k) {
        P->task_md[k] = B[to + k];
        P->task_kd[k] = B[to + 6 + k];
        P->task_bd[k] = B[to + 12 + k];
        if (!(isfinite(P->task_md[k]) && P->task_md[k] > 0.0))
            REJECT(to + k);
        if (!(isfinite(P->task_kd[k]) && P->task_kd[k] >= 0.0))
            REJECT(to + 6 + k);
        if (!(isfinite(P->task_bd[k]) && P->task_bd[k] >= 0.0))
            REJECT(to + 12 + k);
    }
    o = to + BLOCK_TASK;
    for (i = 0; i < n; ++i) {
        const double *b = B + o + (size_t)i * BLOCK_TEMP;
        size_t at = o + (size_t)i * BLOCK_TEMP;
        if (!is_int_in(b[0], 0, 1))
            REJECT(at);
        P->temp_has[i] = (int)b[0];
        P->temp_a_coulomb[i] = b[1];
        P->temp_a_viscous[i] = b[2];
        P->temp_t_ref[i] = b[3];
        for (k = 1; k < 4; ++k)
            if (!isfinite(b[k]))
                REJECT(at + k);
        for (k = 0; k < BCFE_FRICTION_PARAMS; ++k) {
            if (!is_int_in(b[4 + k], 0, 2))
                REJECT(at + 4 + k);
            P->temp_kind[i][k] = (int)b[4 + k];
            P->friction_ref[i][k] = P->friction[i][k];
        }
    }
    mo = o + BLOCK_TEMP * (size_t)n;
    P->frame_parent = 0;
    for (k = 0; k < 3; ++k)
        P->gravity[k] = 0.0;
    if (!P->has_model)
        return BCFE_OK;
    for (o = mo; o < length; ++o)
        if (!isfinite(B[o]))
            REJECT(o);
    for (i = 0; i < n; ++i) {
        const double *b = B + mo + (size_t)i * BLOCK_BODY;
        bcfe_body *body = &P->body[i];
        if (!is_int_in(b[0], -1, i - 1))
            REJECT(mo + (size_t)i * BLOCK_BODY);
        body->parent = (int)b[0];
        for (k = 0; k < 9; ++k)
            body->rpl[k] = b[1 + k];
        for (k = 0; k < 3; ++k) {
            body->tpl[k] = b[10 + k];
            body->axis[k] = b[13 + k];
            body->lever[k] = b[17 + k];
        }
        body->mass = b[16];
        for (k = 0; k < 9; ++k)
            body->inertia[k] = b[20 + k];
        body->armature = b[29];
        if (!(body->mass >= 0.0))
            REJECT(mo + (size_t)i * BLOCK_BODY + 16);
    }
    o = mo + (size_t)n * BLOCK_BODY;
    if (!is_int_in(B[o], 0, n - 1))
        REJECT(o);
    P->frame_parent = (int)B[o];
    for (k = 0; k < 9; ++k)
        P->frame_rpl[k] = B[o + 1 + k];
    for (k = 0; k < 3; ++k) {
        P->frame_tpl[k] = B[o + 10 + k];
        P->gravity[k] = B[o + 13 + k];
    }
    return BCFE_OK;
}

const char *bcfe_strerror(int code)
{
    switch (code) {
    case BCFE_OK: return "ok";
    case BCFE_NON_FINITE: return "fault: non-finite time or measurement";
    case BCFE_Q_RANGE: return "fault: a joint measured beyond its plausible range (joint range +- 0.5 rad)";
    case BCFE_DQ_LIMIT: return "fault: a joint measured faster than 3 x its velocity limit";
    case BCFE_TARGET: return "fault: implausible target (non-finite, out of reach, too fast, or R no rotation)";
    case BCFE_NONFINITE_RESULT: return "fault: non-finite controller result";
    case BCFE_HOLD: return "fault latched earlier: holding sat(g(q_good)) until reset";
    case BCFE_E_NOT_RESET: return "step before a successful reset";
    case BCFE_E_ARGUMENT: return "NULL pointer, bad joint count or non-finite reset state";
    case BCFE_E_TASK_SPACE: return "task-space control (eq. 8) needs at least 6 joints";
    case BCFE_E_NO_MODEL: return "the parameters carry no rigid-body model";
    case BCFE_E_SAMPLING: return "dt (K + 1/gamma^2) / m_eff >= 2 at the reset pose: the sampled loop of eq. (3) is unstable";
    case BCFE_E_BLOCK: return "parameter block rejected";
    default: return "unknown code";
    }
}

size_t bcfe_sizeof_ctrl(void) { return sizeof(bcfe_ctrl); }
size_t bcfe_sizeof_params(void) { return sizeof(bcfe_params); }
size_t bcfe_sizeof_rigid(void) { return sizeof(bcfe_rigid); }
int bcfe_max_joints(void) { return BCFE_MAX_JOINTS; }
int bcfe_max_bound_rows(void) { return BCFE_MAX_BOUND_ROWS; }
