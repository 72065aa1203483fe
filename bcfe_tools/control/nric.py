"""The bounded NRIC controller (the paper's Fig. 2, eqs. (3), (7)/(8), (10)).

Per tick, from the measured (q_r, q̇_r) only:

    τ_c        = eq. (7) (joint space) or eq. (8) (task space) on the nominal state (q_n, q̇_n)
    e_rn       = q_n − q_r
    τ_a        = (K + I/γ²)(ė_rn + Kp e_rn + KI ∫e_rn)                        eq. (3)
    to_real    = (I − Λ) τ_a = clip(τ_a, ±f(|q̇_r|)),  to_nominal = Λ τ_a      eq. (10), λ law
    τ (real)   = sat(τ_c + τ̂_f(q̇) + to_real)
    nominal    M(q_n) q̈_n + C q̇_n + g = τ_c − to_nominal, semi-implicit Euler over dt

Sign convention: with e_rn = q_n − q_r, τ_a is the torque that *added* to the real plant
drives it toward the nominal one, i.e. minus the paper's τ_a of eqs. (2)/(10) (where the
real plant gets τ_c − (I − Λ)τ_a and the nominal τ_c + Λτ_a). The split is sign-symmetric,
so Λ is the paper's. M_n = M_r, C_n = C_r, g_n = g_r (the paper's assumption): the nominal
plant is the pinocchio model of the same robot file. Derivations: docs/control.md.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from bcfe_tools.control import _kernels as kern
from bcfe_tools.control import _rigid
from bcfe_tools.control import plausibility
from bcfe_tools.control.bound import Bound, FittedBound
from bcfe_tools.control.checks import ControlError, check_inputs, check_sampling, shape_problem
from bcfe_tools.control.feedforward import DEFAULT_SIGN_WIDTH, pack_friction
from bcfe_tools.control.targets import Diagnostics, JointTarget, TaskTarget
from bcfe_tools.dynamics import RigidBody
from bcfe_tools.config.controller import check_against_robot
from bcfe_tools.errors import ConfigError

#: Velocities the friction feed-forward can be evaluated at (``ff_velocity``), in kernel code order.
FF_VELOCITIES = ("measured", "nominal", "reference")

SPACES = ("task", "joint")
#: Where the tick's rigid-body terms come from (``dynamics``): ``numba`` (:mod:`._rigid`, inside
#: the tick's compiled call; pinocchio where the model is outside its scope or the feed-forward
#: takes the reference velocity) or ``pinocchio`` (seven Python calls per tick; the reference).
DYNAMICS = ("numba", "pinocchio")
_LWA = pin.LOCAL_WORLD_ALIGNED


class KernelArrays(NamedTuple):
    """The packed arrays of one controller (layouts in :mod:`._kernels` and :mod:`._rigid`):
    P (N_P_ROWS, n) per-joint constants, B (2n, m) bound tables, G (4, 6) task gains and
    scalars, RB (n + 1, NCOL) the rigid-body model (None where :func:`._rigid.supported`
    refuses the model)."""

    P: np.ndarray
    B: np.ndarray
    G: np.ndarray
    RB: np.ndarray | None


def _pack_bounds(tables) -> tuple[np.ndarray, np.ndarray]:
    """(velocity, value) tables → B (2n, m): breakpoints [rad/s] then values [N m], and counts (n,)."""
    n, m = len(tables), max(len(v) for v, _ in tables)
    B = np.zeros((2 * n, m))
    counts = np.zeros(n)
    for i, (v, f) in enumerate(tables):
        k = len(v)
        B[i, :k], B[n + i, :k], counts[i] = v, f, k
    return B, counts


class BoundedNric:
    """Bounded NRIC controller for one robot; call :meth:`reset`, then :meth:`step` each tick.

    Args:
        robot: :class:`~bcfe_tools.robot.Robot` (its pinocchio model is the nominal plant).
        cfg: :class:`~bcfe_tools.config.ControllerConfig` for the same joints.
        bound: the compensation bound f_i(|q̇|) of the λ law (:mod:`~bcfe_tools.control.bound`):
            ``FittedBound()`` (the config's tables), ``ConstantBound(alpha, weights)`` (α·w),
            ``ZeroBound()`` (Λ = I) or ``NoBound()`` (Λ = 0, plain NRIC).
        compensate: True: nominal plant, eq. (3) and the friction feed-forward; False: the
            nominal controller alone on the measured state (no feed-forward, no
            compensation; ``bound`` unused).
        space: ``task`` (eq. 8; needs ≥ 6 joints, with a null-space posture task above 6) or ``joint`` (eq. 7).
        dt: control period [s]; None: 1 / cfg.control_rate_hz.
        sign_width: feed-forward sign smoothing tanh(q̇/width) [rad/s].
        ff_velocity: velocity the feed-forward is evaluated at: ``measured`` q̇_r, ``nominal``
            q̇_n, or ``reference`` q̇_d, the desired trajectory's joint velocity (a joint
            target's q̇_d; for a task target J(q_n)⁻¹ v_d, least squares for n ≠ 6).
        singular_threshold: manipulability sqrt(det J Jᵀ) below which eq. (8) is damped.
        singular_damping: μ²_max of the damping at zero manipulability [m² | 1].
        body: the rigid-body model the controller uses (default ``RigidBody(robot)``; e.g.
            ``RigidBody(robot).with_link_masses_scaled(1.1)`` for a model error).
        dynamics: ``numba`` (default): M, C q̇ + g, the TCP pose, Jacobian and J̇ q̇ computed
            inside the tick's one compiled call from the same pinocchio model's parameters
            (:mod:`~bcfe_tools.control._rigid`; equal to pinocchio's to rounding), falling back
            to pinocchio for a model outside its scope or with ``ff_velocity='reference'``;
            ``pinocchio``: pinocchio's calls from Python (the reference). :attr:`dynamics` says
            which one runs.

    Raises:
        ConfigError: not a bound, unknown space, joints of ``cfg`` and ``robot`` differ, bad dt.
    """

    def __init__(self, robot, cfg, bound: Bound = FittedBound(), compensate: bool = True,
                 space: str = "task", dt: float | None = None, *,
                 sign_width: float = DEFAULT_SIGN_WIDTH, ff_velocity: str = "measured",
                 singular_threshold: float = 1e-3, singular_damping: float = 1e-2,
                 body: RigidBody | None = None, dynamics: str = "numba") -> None:
        if not isinstance(bound, Bound):
            raise ConfigError(f"controller bound must be FittedBound, ConstantBound, ZeroBound or NoBound "
                              f"(bcfe_tools.control.bound), got {bound!r}")
        if space not in SPACES:
            raise ConfigError(f"controller space '{space}' unknown (expected one of: {', '.join(SPACES)})")
        if tuple(cfg.joint_names) != tuple(robot.joint_names):
            raise ConfigError(f"config joints ({', '.join(cfg.joint_names)}) do not match robot "
                              f"'{robot.name}' joints ({', '.join(robot.joint_names)})")
        check_against_robot(cfg, robot)
        n = robot.n
        if space == "task" and n < 6:
            raise ConfigError(f"task-space control (eq. 8) needs at least 6 joints; robot '{robot.name}' has {n} "
                              "(use space='joint')")
        dt = 1.0 / float(cfg.control_rate_hz) if dt is None else float(dt)
        if not (math.isfinite(dt) and dt > 0):
            raise ConfigError(f"control period dt must be a positive number of seconds, got {dt}")
        if not (sign_width > 0 and math.isfinite(sign_width)):
            raise ConfigError(f"sign_width must be > 0 [rad/s], got {sign_width}")
        if ff_velocity not in FF_VELOCITIES:
            raise ConfigError(f"ff_velocity '{ff_velocity}' unknown (expected one of: {', '.join(FF_VELOCITIES)})")
        if not (singular_threshold > 0 and singular_damping >= 0):
            raise ConfigError("singular_threshold must be > 0 and singular_damping ≥ 0")
        if dynamics not in DYNAMICS:
            raise ConfigError(f"dynamics '{dynamics}' unknown (expected one of: {', '.join(DYNAMICS)})")

        self.robot, self.cfg, self.bound, self.compensate, self.space, self.dt = (
            robot, cfg, bound, bool(compensate), space, dt)
        self.n = n
        self._body = RigidBody(robot) if body is None else body
        self._model, self._data, self._fid = self._body.model, self._body.data, self._body.tcp_id
        self._none = not compensate
        self._task = space == "task"
        self._ff_mode_code = float(FF_VELOCITIES.index(ff_velocity))  # the kernel's SC_FF_NOMINAL code
        self._ff_at_reference = ff_velocity == "reference"
        self._rigid_arrays = None
        if dynamics == "numba" and not self._ff_at_reference and _rigid.supported(self._model) is None:
            self._rigid_arrays = _rigid.pack(self._model, self._fid)
        #: where the tick's rigid-body terms come from: ``numba`` or ``pinocchio`` (see ``dynamics``)
        self.dynamics = "numba" if self._rigid_arrays is not None else "pinocchio"

        nr = cfg.nric
        P = np.zeros((kern.N_P_ROWS, n))
        P[kern.P_AUX_GAIN] = np.asarray(nr.K, float) + 1.0 / np.asarray(nr.gamma, float) ** 2  # K + I/γ², eq. (3)
        P[kern.P_NRIC_KP], P[kern.P_NRIC_KI] = nr.Kp, nr.KI
        P[kern.P_TORQUE_LIMIT] = np.minimum(np.asarray(cfg.torque_limit, float), robot.effort_limit)
        codes, fpar = pack_friction(cfg.friction, robot.joint_names)
        if not compensate:
            codes[:] = 0
        kern.evaluate_models(codes)  # a model registered from outside bcfe: the tick compiled with it
        P[kern.P_FRICTION:kern.P_FRICTION + fpar.shape[0]] = fpar
        P[kern.P_FRICTION_CODE] = codes
        P[kern.P_JOINT_KP], P[kern.P_JOINT_KV] = cfg.joint_gains.kp, cfg.joint_gains.kv
        self._B, P[kern.P_BOUND_ROWS] = _pack_bounds(bound.tables(cfg, robot.joint_names))
        P[kern.P_LIMITS:kern.P_LIMITS + 3] = plausibility.limits(robot)  # plausible q range and |q̇|
        self._P = P
        tg = cfg.task_gains
        G = np.zeros((kern.G_SCALARS + 1, 6))
        G[kern.G_MD], G[kern.G_KD], G[kern.G_BD] = tg.M_d, tg.K_d, tg.B_d
        G[kern.G_SCALARS, [kern.SC_DT, kern.SC_SIGN_WIDTH, kern.SC_MANIP_THRESHOLD, kern.SC_MU2_MAX, kern.SC_COMPENSATE, kern.SC_FF_NOMINAL]] = (
            dt, sign_width, singular_threshold, singular_damping, float(self.compensate), self._ff_mode_code)
        self._G = G
        self._X = np.zeros((kern.N_X_ROWS + kern.n_work_rows(n), n))
        self._qn, self._dqn = self._X[kern.X_QN], self._X[kern.X_DQN]
        self._z6, self._zn = np.zeros(6), np.zeros(n)
        self._t = math.nan
        self._ready = False
        self._fault = False
        self._fault_reason = None
        self._hold = np.zeros(n)
        self._L = P[kern.P_LIMITS:kern.P_LIMITS + 3]  # plausible q range and |q̇| (3, n), a view
        # live views of pinocchio's results (its Python calls return copies; these do not move)
        d = self._data
        self._M, self._b = d.M, d.nle
        self._p, self._R = d.oMf[self._fid].translation, d.oMf[self._fid].rotation
        self._call = self._make_call()
        self._warm_up()

    def set_temperature(self, temp) -> None:
        """Take the friction feed-forward at the measured motor temperatures ``temp`` [°C] (n,)
        for the joints with ``[temperature.<joint>]`` coefficients in the config (None: back
        to the nominal T_ref, the parameters as written). Re-packs the kernel's friction rows
        (:func:`~bcfe_tools.control.feedforward.friction_at_temperature`); a no-op without
        coefficients or without compensation."""
        if not self.cfg.temperature or not self.compensate:
            return
        from bcfe_tools.control.feedforward import friction_at_temperature

        fr = friction_at_temperature(self.cfg.friction, self.cfg.temperature, temp, self.robot.joint_names)
        _, fpar = pack_friction(fr, self.robot.joint_names)
        self._P[kern.P_FRICTION:kern.P_FRICTION + fpar.shape[0]] = fpar

    # -- life cycle ---------------------------------------------------------------------
    def _warm_up(self) -> None:
        """Compile (or load from cache) the kernel for the types the tick will pass."""
        X = self._X.copy()
        q = np.zeros(self.n)
        if self._task:
            p, R = self._body.tcp_pose(q)
            target = TaskTarget(p, np.ascontiguousarray(R))
        else:
            target = JointTarget(q.copy())
        self._call(0.0, q, q.copy(), target)
        self._X[:] = X

    def reset(self, q, dq=None) -> None:
        """Start the nominal plant at the measured state q [rad] (n,), q̇ [rad/s] (n,) (None = 0).

        Clears the integral of eq. (3) and a latched fault.
        """
        q = np.asarray(q, dtype=float)
        dq = np.zeros(self.n) if dq is None else np.asarray(dq, dtype=float)
        for name, x in (("q", q), ("dq", dq)):
            if x.shape != (self.n,):
                raise ControlError(f"reset: {name} has shape {x.shape}, expected ({self.n},) for joints "
                                   f"{', '.join(self.robot.joint_names)}")
            if not np.all(np.isfinite(x)):
                raise ControlError(f"reset: {name} has non-finite entries {x}; the controller needs a valid state")
        if not self._none:
            check_sampling(self.sampling_ratio(q), self._P[kern.P_AUX_GAIN], self.dt, self.robot.joint_names)
        self._X[:] = 0.0
        self._X[kern.X_QN], self._X[kern.X_DQN], self._X[kern.X_Q_GOOD] = q, dq, q
        self._X[kern.X_POSTURE] = q  # posture of the null-space task (n > 6): the reset configuration
        self._fault = False
        self._ready = True
        self._checked = False

    def sampling_ratio(self, q) -> np.ndarray:
        """dt (K + 1/γ²) / m_eff per joint at q [rad], m_eff = 1/(M⁻¹)_ii [kg m²].

        The velocity part of eq. (3) is a damper Kc on q̇_n − q̇_r applied through a
        zero-order hold: alone it gives the sampled pole 1 − ratio, so the loop rings at the
        Nyquist frequency above 1 and is unstable at 2 (before any sensor lag).
        """
        M = self._body.mass_matrix(np.asarray(q, dtype=float))
        m_eff = 1.0 / np.diag(np.linalg.inv(M))
        return self.dt * self._P[kern.P_AUX_GAIN] / m_eff

    # -- the tick -----------------------------------------------------------------------
    def _make_call(self):
        """The tick as a closure over the arrays it uses (the hot path does no attribute
        look-ups) → call(t, q, dq, target) → the kernel's code (kern.OK, a plausibility code,
        or kern.NONFINITE_RESULT).

        With numba dynamics it is one kernel call that computes the rigid-body terms itself
        (:func:`._kernels.tick_task_rb`); otherwise pinocchio writes M, b and the TCP pose into
        its data, which the kernel reads through live views. Either kernel checks the
        plausibility of t, the measurement and the target first (:mod:`._kernels`).
        """
        P, B, G, X = self._P, self._B, self._G, self._X
        z6, zn, RB = self._z6, self._zn, self._rigid_arrays
        if RB is not None:  # the rigid-body terms inside the kernel: one compiled call per tick
            if self._task:
                tick_rb = kern.tick_task_rb

                def call(t, q, dq, target) -> int:
                    pd, Rd, vd, ad = target
                    return tick_rb(RB, pd, Rd, z6 if vd is None else vd, z6 if ad is None else ad, t, q, dq, P, B, G, X)
            else:
                tick_rb = kern.tick_joint_rb

                def call(t, q, dq, target) -> int:
                    qd, dqd, ddqd = target
                    return tick_rb(RB, qd, zn if dqd is None else dqd, zn if ddqd is None else ddqd, t, q, dq, P, B, G, X)
            return call
        # the pinocchio path: seven calls writing M, b and the TCP pose into its data
        m, d, fid, lwa = self._model, self._data, self._fid, _LWA
        M, b, p, R = self._M, self._b, self._p, self._R
        qn, dqn, none = self._qn, self._dqn, self._none
        crba, nle = pin.crba, pin.nonLinearEffects
        ff_at_reference, dq_ref = self._ff_at_reference, kern.X_DQ_REF
        if self._task:
            fk, frame, jac_all, jac, acc = (pin.forwardKinematics, pin.updateFramePlacement, pin.computeJointJacobians,
                                            pin.getFrameJacobian, pin.getFrameClassicalAcceleration)
            tick = kern.tick_task

            def call(t, q, dq, target) -> int:
                qs, vs = (q, dq) if none else (qn, dqn)
                fk(m, d, qs, vs, zn)
                frame(m, d, fid)  # → p, R
                jac_all(m, d)
                J = jac(m, d, fid, lwa)
                Jdq = acc(m, d, fid, lwa).vector  # J̇ q̇ [m/s², rad/s²]
                crba(m, d, qs)  # → M
                nle(m, d, qs, vs)  # → b
                pd, Rd, vd, ad = target
                if ff_at_reference:  # the reference joint velocity J(q_n)⁻¹ v_d for the feed-forward
                    X[dq_ref] = 0.0 if vd is None else (
                        np.linalg.solve(J, vd) if J.shape[1] == 6 else np.linalg.lstsq(J, vd, rcond=None)[0])
                return tick(M, b, J, Jdq, p, R, pd, Rd, z6 if vd is None else vd, z6 if ad is None else ad,
                            t, q, dq, P, B, G, X)
        else:
            tick = kern.tick_joint

            def call(t, q, dq, target) -> int:
                qs, vs = (q, dq) if none else (qn, dqn)
                crba(m, d, qs)
                nle(m, d, qs, vs)
                qd, dqd, ddqd = target
                if ff_at_reference:
                    X[dq_ref] = 0.0 if dqd is None else dqd
                return tick(M, b, qd, zn if dqd is None else dqd, zn if ddqd is None else ddqd, t, q, dq, P, B, G, X)
        return call

    def step(self, t: float, q: np.ndarray, dq: np.ndarray, target: TaskTarget | JointTarget) -> np.ndarray:
        """One control tick: measured q [rad] (n,), q̇ [rad/s] (n,) at time t [s] → τ [N m] (n,).

        Inputs must be float64 arrays of shape (n,) (targets: see the target types): types and
        shapes are checked on the first tick after :meth:`reset` (ControlError); afterwards
        the kernel checks every shape each tick (an input of another shape latches the fault:
        it is never read out of bounds), and another dtype is numba's to dispatch (a correct
        but newly compiled specialisation, or TypeError). A non-finite or implausible measurement or target (beyond the joint range by a
        margin, faster than a multiple of the velocity limit, out of reach:
        :mod:`~bcfe_tools.control.plausibility`, checked in the tick's kernel), or a
        non-finite result, latches a fault in every mode: from then on the command is the
        hold torque g(q_last_good) (saturated) until :meth:`reset`.
        """
        if not self._ready:
            raise ControlError("step called before reset(q, dq): the nominal plant has no initial state")
        self._t = t
        if self._fault:
            return self._hold.copy()
        if not self._checked:  # once per reset: types and shapes the kernel relies on
            check_inputs(self._task, self.n, q, dq, target)
            self._checked = True
        code = self._call(t, q, dq, target)
        if code != kern.OK:
            self._enter_fault("non-finite controller result" if code == kern.NONFINITE_RESULT
                              else shape_problem(self._task, self.n, q, dq, target) if code == plausibility.SHAPE
                              else plausibility.describe(code, q, dq, self._L, self.robot.joint_names))
            return self._hold.copy()
        return self._X[kern.X_TAU].copy()

    def compiled_tick(self, t: float, q: np.ndarray, dq: np.ndarray, target: TaskTarget):
        """The live arrays (RB, P, B, G, X) of the task-space tick's one compiled call, for a
        loop that calls :func:`._kernels.tick_task_rb` itself (from compiled code) with the
        first tick's t [s], q, q̇ and target checked here as :meth:`step` checks them; the
        command is then X[X_TAU] after each OK code, and a code other than OK must go back
        through :meth:`step` (which latches the fault). None where the tick is another call
        (joint space, pinocchio dynamics), a fault has latched, :meth:`step` is not this
        class's own (a subclass or a patch: it must run as written), or the tick was compiled
        again around a friction model from outside bcfe (:func:`._kernels.evaluate_models`;
        a compiled caller holds the cached kernels)."""
        if type(self).step is not _STEP or "step" in vars(self):
            return None
        if not self._ready:
            raise ControlError("step called before reset(q, dq): the nominal plant has no initial state")
        if self._fault or not self._task or self._rigid_arrays is None:
            return None
        if not kern.bundled_kernels():  # a model from outside bcfe: its recompiled tick is reached by step() only
            return None
        if not self._checked:
            check_inputs(self._task, self.n, q, dq, target)
            self._checked = True
        self._t = t
        return self._rigid_arrays, self._P, self._B, self._G, self._X

    def compiled_ticks_done(self, t: float) -> None:
        """After ticks run through :meth:`compiled_tick`'s arrays: t [s] of the last one."""
        self._t = t

    def _enter_fault(self, reason: str) -> None:
        self._fault_reason = reason
        qg = self._X[kern.X_Q_GOOD]
        g = pin.computeGeneralizedGravity(self._model, self._data, qg)
        lim = self._P[kern.P_TORQUE_LIMIT]
        self._hold = np.clip(g, -lim, lim)
        self._X[kern.X_TAU:kern.X_TAU_FF + 1] = 0.0
        self._X[kern.X_TAU] = self._hold
        self._fault = True

    # -- diagnostics --------------------------------------------------------------------
    @property
    def fault(self) -> bool:
        """True once a non-finite or implausible measurement or target, or a non-finite
        result, was seen (latched until reset; :mod:`~bcfe_tools.control.plausibility`)."""
        return self._fault

    @property
    def fault_reason(self) -> str | None:
        """Why the fault latched (None without a fault), e.g. the joint measured out of range."""
        return self._fault_reason if self._fault else None

    @property
    def last(self) -> Diagnostics:
        """Copies of the last tick's quantities (see :class:`~bcfe_tools.control.targets.Diagnostics`)."""
        X = self._X
        tau = X[kern.X_TAU].copy()
        return Diagnostics(t=self._t, tau=tau, tau_c=X[kern.X_TAU_C].copy(), tau_a=X[kern.X_TAU_A].copy(),
                           to_real=X[kern.X_TO_REAL].copy(), to_nominal=X[kern.X_TO_NOMINAL].copy(),
                           bound=X[kern.X_BOUND].copy(), tau_ff=X[kern.X_TAU_FF].copy(),
                           q_n=X[kern.X_QN].copy(), dq_n=X[kern.X_DQN].copy(),
                           saturated=np.abs(tau) >= self._P[kern.P_TORQUE_LIMIT], fault=self._fault)

    _LIVE = {"tau": kern.X_TAU, "tau_c": kern.X_TAU_C, "tau_a": kern.X_TAU_A, "to_real": kern.X_TO_REAL,
             "to_nominal": kern.X_TO_NOMINAL, "bound": kern.X_BOUND, "tau_ff": kern.X_TAU_FF,
             "q_n": kern.X_QN, "dq_n": kern.X_DQN}

    def live(self, name: str) -> np.ndarray:
        """A read-only view of one of the last tick's quantities, updated in place by every
        :meth:`step` (what :attr:`last` copies): ``tau``, ``tau_c``, ``tau_a``, ``to_real``,
        ``to_nominal``, ``bound``, ``tau_ff`` [N m], ``q_n`` [rad], ``dq_n`` [rad/s], shape (n,).
        For recorders on the hot path (no copies per tick)."""
        if name not in self._LIVE:
            raise KeyError(f"no live quantity '{name}' (expected one of: {', '.join(self._LIVE)})")
        v = self._X[self._LIVE[name]].view()
        v.flags.writeable = False
        return v

    def kernel_arrays(self) -> KernelArrays:
        """Copies of the numbers the tick computes with (:mod:`._kernels`' layouts): what
        :mod:`bcfe_tools.export` packs for the C library, so both read one packing."""
        RB = self._rigid_arrays
        if RB is None and _rigid.supported(self._model) is None:
            RB = _rigid.pack(self._model, self._fid)
        return KernelArrays(self._P.copy(), self._B.copy(), self._G.copy(), None if RB is None else RB.copy())

    @property
    def torque_limit(self) -> np.ndarray:
        """The saturation applied to commands [N m] (n,): min of config and model limits."""
        return self._P[kern.P_TORQUE_LIMIT].copy()


_STEP = BoundedNric.step  # the tick :meth:`BoundedNric.compiled_tick` stands in for
