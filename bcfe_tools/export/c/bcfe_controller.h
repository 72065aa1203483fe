/*
 * bcfe_controller.h -- the bounded NRIC controller tick of bcfe as a C99 library.
 *
 * What it computes, per tick, from the measured joint positions q [rad] and velocities
 * dq [rad/s] only (the paper's Fig. 2; equations of "Bounded Compensation with Friction
 * Estimation ..."):
 *
 *   tau_c   = eq. (7) (joint space) or eq. (8) (task space, with the null-space posture
 *             task for arms with more than 6 joints) on the nominal state (q_n, dq_n)
 *   e_rn    = q_n - q
 *   tau_a   = (K + 1/gamma^2)(de_rn + Kp e_rn + KI int e_rn)               eq. (3)
 *   to_real = clip(tau_a, +-f_i(|dq_i|)),  to_nominal = tau_a - to_real    eq. (10)
 *   tau     = sat(tau_c + tau_ff(dq) + to_real)
 *   nominal plant M(q_n) ddq_n + b = tau_c - to_nominal (semi-implicit Euler over dt)
 *
 * It is the same arithmetic, in the same order, as bcfe's numba tick
 * (bcfe_tools/control/_kernels.py, _rigid.py, friction/kernel.py); bcfe's tests compile
 * this file and compare it tick by tick against that kernel in closed loop.
 *
 * Units: SI throughout (rad, rad/s, rad/s^2, m, m/s, N m, kg, kg m^2, s). Matrices are
 * row-major and packed with the arm's joint count n as stride: M[i*n + j], J[k*n + j].
 * Torques are joint-side (after the gear), positive in the joint's positive direction.
 *
 * Rules: no allocation, no global state, no I/O; one bcfe_ctrl per controller instance
 * (it holds a copy of its parameters and all scratch memory). Depends on libm only.
 */
#ifndef BCFE_CONTROLLER_H
#define BCFE_CONTROLLER_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#ifndef BCFE_MAX_JOINTS
#define BCFE_MAX_JOINTS 12      /* largest arm an instance holds (compile with -D to change) */
#endif
#ifndef BCFE_MAX_BOUND_ROWS
#define BCFE_MAX_BOUND_ROWS 64  /* longest bound table f_i(|dq|) */
#endif
#define BCFE_FRICTION_PARAMS 6  /* parameters per joint of any friction model */

#define BCFE_BLOCK_MAGIC 1111705157.0 /* first entry of a parameter block ("BCFE") */
#define BCFE_BLOCK_VERSION 1.0

/* Friction models of the feed-forward (bcfe.toml's [friction.<joint>] model). */
enum {
    BCFE_FRICTION_NONE = 0,       /* no feed-forward */
    BCFE_FRICTION_STATIC = 1,     /* s (Fc + Fv1 (1 - exp(-|v|/Fv2)))        p = Fc, Fv1, Fv2 */
    BCFE_FRICTION_LUGRE = 2,      /* s (Fc + (Fs - Fc) exp(-(v/vs)^2)) + s2 v p = Fc, Fs, vs, s0, s1, s2 */
    BCFE_FRICTION_ASYMMETRIC = 3  /* static law with per-direction parameters  p = Fc+, Fv1+, Fv2+, Fc-, Fv1-, Fv2- */
};                                /* s = tanh(v / sign_width) */

/* Codes of a tick (bcfe_ctrl_step_*). 0: a normal tick. 1..5: the fault latched on this tick
 * (same numbers as bcfe_tools.control.plausibility and _kernels.NONFINITE_RESULT).
 * BCFE_HOLD: the fault was latched earlier; tau is the hold command. Negative: misuse. */
enum {
    BCFE_OK = 0,
    BCFE_NON_FINITE = 1,        /* t, q or dq not finite */
    BCFE_Q_RANGE = 2,           /* q beyond the joint range by more than 0.5 rad */
    BCFE_DQ_LIMIT = 3,          /* |dq| beyond 3 x the velocity limit */
    BCFE_TARGET = 4,            /* target not finite, out of reach (10 m), too fast, or R no rotation */
    BCFE_SHAPE = 5,             /* (Python only: an input of the wrong shape; C takes arrays of n) */
    BCFE_NONFINITE_RESULT = 6,  /* the computation gave a non-finite torque or state */
    BCFE_HOLD = 7,
    BCFE_E_NOT_RESET = -1,      /* step before a successful reset */
    BCFE_E_ARGUMENT = -2,       /* NULL pointer or non-finite reset state */
    BCFE_E_TASK_SPACE = -3,     /* task space needs at least 6 joints */
    BCFE_E_NO_MODEL = -4,       /* the parameters carry no rigid-body model */
    BCFE_E_SAMPLING = -5,       /* dt (K + 1/gamma^2) / m_eff >= 2 at the reset pose: unstable */
    BCFE_E_BLOCK = -6           /* parameter block rejected (bcfe_params_load) */
};

/* One joint's rigid body (pinocchio's joint placement and link inertia; bcfe_tools.control._rigid). */
typedef struct {
    int parent;          /* parent joint index, -1 for the base */
    double rpl[9];       /* rotation parent joint frame -> joint frame, row-major */
    double tpl[3];       /* translation of the placement [m] */
    double axis[3];      /* unit rotation axis in the joint frame */
    double mass;         /* [kg] */
    double lever[3];     /* centre of mass in the joint frame [m] */
    double inertia[9];   /* rotational inertia about the centre of mass, joint axes [kg m^2] */
    double armature;     /* reflected rotor inertia added to M_jj [kg m^2] */
} bcfe_body;

/* The parameters of one controller: the packed config (bcfe_params_load fills it). */
typedef struct {
    int n;                                   /* joints */
    int bound_rows_max;                      /* columns used in bound_v / bound_f */
    int has_model;                           /* 1: model below is set (rigid terms, hold gravity) */
    int compensate;                          /* 1: nominal plant, eq. (3), feed-forward; 0: eq. (7)/(8) alone on the measurement */
    int ff_velocity;                         /* feed-forward evaluated at 0: measured dq, 1: nominal dq_n */
    double dt;                               /* control period [s] */
    double sign_width;                       /* feed-forward sign smoothing tanh(v / width) [rad/s] */
    double manip_threshold;                  /* manipulability sqrt(det J J^T) below which eq. (8) is damped */
    double mu2_max;                          /* damping mu^2 at zero manipulability */
    double aux_gain[BCFE_MAX_JOINTS];        /* K + 1/gamma^2 [N m s/rad] */
    double nric_kp[BCFE_MAX_JOINTS];         /* eq. (3) Kp [1/s] */
    double nric_ki[BCFE_MAX_JOINTS];         /* eq. (3) KI [1/s^2] */
    double torque_limit[BCFE_MAX_JOINTS];    /* |tau| limit [N m] */
    double friction[BCFE_MAX_JOINTS][BCFE_FRICTION_PARAMS];
    int friction_code[BCFE_MAX_JOINTS];      /* BCFE_FRICTION_* */
    double joint_kp[BCFE_MAX_JOINTS];        /* eq. (7) k_p [1/s^2] (also the posture task) */
    double joint_kv[BCFE_MAX_JOINTS];        /* eq. (7) k_v [1/s] */
    int bound_rows[BCFE_MAX_JOINTS];         /* rows of joint i's bound table */
    double bound_v[BCFE_MAX_JOINTS][BCFE_MAX_BOUND_ROWS]; /* |dq| breakpoints [rad/s], ascending */
    double bound_f[BCFE_MAX_JOINTS][BCFE_MAX_BOUND_ROWS]; /* f_i [N m]; flat outside, may be +inf */
    double q_lo[BCFE_MAX_JOINTS];            /* lowest plausible measured q [rad] */
    double q_hi[BCFE_MAX_JOINTS];            /* highest plausible measured q [rad] */
    double dq_max[BCFE_MAX_JOINTS];          /* largest plausible |dq| [rad/s] */
    double task_md[6], task_kd[6], task_bd[6]; /* eq. (8) diagonals over x, y, z, rx, ry, rz */
    /* the feed-forward's temperature law ([temperature.<joint>]; bcfe_ctrl_set_temperature) */
    int temp_has[BCFE_MAX_JOINTS];           /* 1: joint i follows the motor temperature */
    double temp_a_coulomb[BCFE_MAX_JOINTS];  /* [1/K] */
    double temp_a_viscous[BCFE_MAX_JOINTS];  /* [1/K] */
    double temp_t_ref[BCFE_MAX_JOINTS];      /* [deg C], where friction_ref holds */
    int temp_kind[BCFE_MAX_JOINTS][BCFE_FRICTION_PARAMS]; /* 0 kept, 1 Coulomb-like, 2 viscous-like */
    double friction_ref[BCFE_MAX_JOINTS][BCFE_FRICTION_PARAMS]; /* friction parameters at t_ref */
    bcfe_body body[BCFE_MAX_JOINTS];         /* the rigid-body model (has_model) */
    int frame_parent;                        /* TCP frame's joint */
    double frame_rpl[9], frame_tpl[3];       /* TCP placement in that joint's frame */
    double gravity[3];                       /* [m/s^2], e.g. (0, 0, -9.81) */
} bcfe_params;

/* Rigid-body terms at the controlled state (bcfe_ctrl_dynamics_state), given by the caller
 * to the bcfe_ctrl_step_* functions or computed by bcfe_rigid_terms. Row-major, stride n. */
typedef struct {
    double M[BCFE_MAX_JOINTS * BCFE_MAX_JOINTS]; /* mass matrix M(q) [kg m^2], M[i*n+j] */
    double b[BCFE_MAX_JOINTS];                   /* C(q, dq) dq + g(q) [N m] */
    double J[6 * BCFE_MAX_JOINTS];               /* TCP Jacobian, world-aligned, linear rows first, J[k*n+j] */
    double Jdq[6];                               /* dJ/dt dq [m/s^2, rad/s^2] (classical acceleration at ddq = 0) */
    double p[3];                                 /* TCP position [m] */
    double R[9];                                 /* TCP rotation, row-major */
} bcfe_rigid;

typedef struct {
    double p[3];   /* desired TCP position [m] */
    double R[9];   /* desired orientation, row-major */
    double v[6];   /* desired velocity (linear [m/s], angular [rad/s]); zeros: eq. (8) as printed */
    double a[6];   /* desired acceleration [m/s^2, rad/s^2] */
} bcfe_task_target;

typedef struct {
    double q[BCFE_MAX_JOINTS];    /* [rad] */
    double dq[BCFE_MAX_JOINTS];   /* [rad/s] */
    double ddq[BCFE_MAX_JOINTS];  /* [rad/s^2] */
} bcfe_joint_target;

/* Per-joint scratch of the rigid-body algorithm. */
typedef struct {
    double R[9], o[3], z[3], w[3], al[3], vo[3], ao[3];
    double cm, ch[3], ci[9], f[3], nm[3];
} bcfe_rigid_work;

/* One controller instance. Read the diagnostics below; write nothing. */
typedef struct {
    bcfe_params p;
    int ready, fault, fault_code;
    /* state */
    double qn[BCFE_MAX_JOINTS], dqn[BCFE_MAX_JOINTS], integral[BCFE_MAX_JOINTS], q_good[BCFE_MAX_JOINTS];
    double posture[BCFE_MAX_JOINTS];  /* null-space posture q_post [rad]: the reset configuration */
    /* the last tick [N m] (bcfe_tools.control.Diagnostics) */
    double tau[BCFE_MAX_JOINTS], tau_c[BCFE_MAX_JOINTS], tau_a[BCFE_MAX_JOINTS], to_real[BCFE_MAX_JOINTS];
    double to_nominal[BCFE_MAX_JOINTS], bound[BCFE_MAX_JOINTS], tau_ff[BCFE_MAX_JOINTS];
    double hold[BCFE_MAX_JOINTS];     /* hold command after a fault: sat(g(q_good)) */
    /* scratch */
    double next_tau[BCFE_MAX_JOINTS], next_tn[BCFE_MAX_JOINTS], next_qn[BCFE_MAX_JOINTS];
    double next_dqn[BCFE_MAX_JOINTS], qdd[BCFE_MAX_JOINTS];
    double A[36], L[36], e[6], acc[6], eo[3], Re[9];
    double Ln[BCFE_MAX_JOINTS * BCFE_MAX_JOINTS];
    double Lm[BCFE_MAX_JOINTS * BCFE_MAX_JOINTS], y[BCFE_MAX_JOINTS], Z[BCFE_MAX_JOINTS * 6];
    double col[BCFE_MAX_JOINTS], A6[36], s6[6], LA[36];
    bcfe_rigid rb;
    bcfe_rigid_work rw[BCFE_MAX_JOINTS];
} bcfe_ctrl;

/* Parameter block: the flat array of doubles `bcfe export` writes (bcfe_params_<robot>.h
 * holds it as a constant; bcfe_params_<robot>.bin the same numbers, float64 little-endian).
 * Returns BCFE_OK or BCFE_E_BLOCK; *bad_index (if not NULL) gets the first rejected entry. */
size_t bcfe_block_length(int n, int bound_rows_max, int has_model);
int bcfe_params_load(bcfe_params *out, const double *block, size_t length, size_t *bad_index);

/* Life cycle. init copies the parameters (they may be freed afterwards). reset starts the
 * nominal plant at the measured state (dq NULL: zero), clears the integral and a fault. */
int bcfe_ctrl_init(bcfe_ctrl *c, const bcfe_params *p);
int bcfe_ctrl_reset(bcfe_ctrl *c, const double *q, const double *dq);

/* The state the rigid-body terms of the next tick are evaluated at: (q_n, dq_n) with
 * compensation, else the measurement (q, dq) itself. */
void bcfe_ctrl_dynamics_state(const bcfe_ctrl *c, const double *q, const double *dq,
                              const double **q_state, const double **dq_state);

/* One tick with the caller's rigid-body terms at bcfe_ctrl_dynamics_state (task space needs
 * M, b, J, Jdq, p, R; joint space M and b). Writes tau [N m] (n). Returns a tick code. */
int bcfe_ctrl_step_task(bcfe_ctrl *c, const bcfe_rigid *rb, double t, const double *q, const double *dq,
                        const bcfe_task_target *target, double *tau);
int bcfe_ctrl_step_joint(bcfe_ctrl *c, const bcfe_rigid *rb, double t, const double *q, const double *dq,
                         const bcfe_joint_target *target, double *tau);

/* One tick with the rigid-body terms computed from the parameters' model (has_model). */
int bcfe_ctrl_step_task_model(bcfe_ctrl *c, double t, const double *q, const double *dq,
                              const bcfe_task_target *target, double *tau);
int bcfe_ctrl_step_joint_model(bcfe_ctrl *c, double t, const double *q, const double *dq,
                               const bcfe_joint_target *target, double *tau);

/* Take the feed-forward at the measured motor temperatures temp [deg C] (n values; NULL: at
 * each joint's t_ref) for the joints with a temperature law: Coulomb-like parameters x
 * max(1 + a_coulomb (T - t_ref), 0.1), viscous-like x max(1 + a_viscous (T - t_ref), 0.1); a
 * non-finite temperature keeps that joint at t_ref. No-op without compensation. Not for
 * every tick: the motors' thermal time constant is minutes (bcfe's loop calls it every 0.1 s). */
void bcfe_ctrl_set_temperature(bcfe_ctrl *c, const double *temp);

/* After a fault: replace the hold command by sat(g) with the caller's gravity torque g [N m]
 * at bcfe_ctrl_hold_state (needed when the parameters carry no model). */
void bcfe_ctrl_set_hold(bcfe_ctrl *c, const double *g);
const double *bcfe_ctrl_hold_state(const bcfe_ctrl *c);

/* The last tick's quantities (n values each; bcfe_tools.control.Diagnostics), live. */
enum {
    BCFE_SIG_TAU = 0,        /* command sent to the robot, after saturation [N m] */
    BCFE_SIG_TAU_C = 1,      /* nominal controller, eq. (7)/(8) [N m] */
    BCFE_SIG_TAU_A = 2,      /* auxiliary input, eq. (3) [N m] */
    BCFE_SIG_TO_REAL = 3,    /* (I - Lambda) tau_a, the share the robot receives [N m] */
    BCFE_SIG_TO_NOMINAL = 4, /* Lambda tau_a [N m] */
    BCFE_SIG_BOUND = 5,      /* f_i(|dq_i|) of this tick [N m] */
    BCFE_SIG_TAU_FF = 6,     /* friction feed-forward [N m] */
    BCFE_SIG_Q_N = 7,        /* nominal position after the tick [rad] */
    BCFE_SIG_DQ_N = 8        /* nominal velocity after the tick [rad/s] */
};
const double *bcfe_ctrl_signal(const bcfe_ctrl *c, int which);
/* 0 without a fault, else the code that latched it (1..5). */
int bcfe_ctrl_fault(const bcfe_ctrl *c);

/* Rigid-body terms of the model at q [rad], dq [rad/s]; with_frame: also p, R, J, Jdq.
 * work: n entries of scratch. Same algorithms as bcfe_tools.control._rigid. */
void bcfe_rigid_terms(const bcfe_params *p, const double *q, const double *dq, int with_frame,
                      bcfe_rigid *out, bcfe_rigid_work *work);

/* Friction feed-forward of one joint [N m] at velocity v [rad/s]. */
double bcfe_friction_ff(int code, const double *par, double v, double sign_width);

/* A short English text for a tick or error code. */
const char *bcfe_strerror(int code);

/* sizeof of the structs, for bindings that allocate them (ctypes). */
size_t bcfe_sizeof_ctrl(void);
size_t bcfe_sizeof_params(void);
size_t bcfe_sizeof_rigid(void);
int bcfe_max_joints(void);
int bcfe_max_bound_rows(void);

#ifdef __cplusplus
}
#endif
#endif /* BCFE_CONTROLLER_H */
