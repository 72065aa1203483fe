"""The simulated real robot: MuJoCo rigid body + ground-truth friction + sensors + scene.

One :meth:`Plant.step` is one control period (``1 / rate_hz``, an integer multiple of the
profile's ``dt``): the command is saturated at the effort limits, the drive adds its
current-loop ripple, the friction of :mod:`._kernels` is applied (stiff part implicit
through MuJoCo's joint damping), MuJoCo integrates, and the sensors produce a
:class:`Measurement` — what a real controller would read.
"""
from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np

from bcfe_tools.errors import ConfigError, ProfileError
from bcfe_tools.plant import _contacts as contacts
from bcfe_tools.plant import _kernels as kern
from bcfe_tools.config.profile import Profile
from bcfe_tools.plant.scene import PLATE_NAME, Scene, build_model

_F64 = np.dtype(np.float64)  # builtin dtypes are singletons: the hot path compares with `is`

_NOISE_BLOCK = 4096  # control ticks of noise drawn at once
_OUT_BLOCK = 1024    # measurements allocated at once: one (B, 4, n) array and its 4 B row views,
                     # made in one C loop (row views one by one in Python cost ~4x more per tick)

#: time constant [s] of the first-order lag through which the load-dependent Coulomb sees the
#: link-side load τ_load (docs/plant.md, "Why the load is lagged"): friction and load form a
#: loop that limit-cycles at the 0.25 ms step unlagged; each joint's lag is the longer of this
#: and 2 k σ1/σ0, which keeps k σ1/(σ0 τ_lag) below the measured onset (~4).
LOAD_LAG_S = 1e-3


def plant_steps_per_period(profile: Profile, rate_hz: float | None) -> int:
    """Plant steps (profile ``dt`` each) in one control period of a ``rate_hz`` [Hz] loop.

    The plant can only be sampled at its own step or an integer multiple of it, so
    1/rate_hz must be m · dt with m a whole number ≥ 1 (to 1e-6 relative); ``None`` → 1.

    Raises:
        ConfigError: the rate is not finite and positive, faster than the plant, or not an
            integer fraction of its step rate (e.g. 2000 Hz on a 1 ms plant).
    """
    if rate_hz is None:
        return 1
    rate = float(rate_hz)
    plant_hz = 1.0 / profile.dt
    if not (np.isfinite(rate) and rate > 0):
        raise ConfigError(f"control_rate_hz must be a positive number of Hz, got {rate_hz!r}")
    m = plant_hz / rate
    mi = int(round(m))
    if mi < 1 or abs(m - mi) > 1e-6 * m:
        ok = ", ".join(f"{plant_hz / k:g}" for k in range(1, 5))
        raise ConfigError(
            f"control_rate_hz = {rate:g} Hz does not fit the plant profile {profile.source}: it steps at "
            f"dt = {profile.dt * 1e3:g} ms ({plant_hz:g} Hz) and can only be controlled at that rate divided "
            f"by a whole number ({ok}, … Hz); change control_rate_hz or the profile's dt")
    return mi


class Measurement(NamedTuple):
    """What the robot's controller reads at one tick (arrays shape (n,), model order; a named
    tuple: cheap to make at every tick, and immutable).

    Attributes:
        t: time [s].
        q: encoder position [rad] (quantised to one count).
        dq: velocity [rad/s] (differenced encoder, first-order filtered).
        tau: torque [N m] (the torque the drive produced + the reading's noise).
        temp: motor temperature [°C] (as a real robot reports it).

    With ``sensors.latency_ticks`` = L every reading is the one of L ticks before ``t``.
    """

    t: float
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    temp: np.ndarray


class CompiledAccess(NamedTuple):
    """The arrays a compiled loop steps the plant and reads its ground truth with
    (:func:`bcfe_tools.scenarios._loop.run_block`): the kernels' P, F, S, this noise block,
    the latency ring, MJ (:func:`._kernels.mj_pack`) and CL (:func:`._contacts.layout`); the
    push packed as PU (PU_ON 0: none) with its force buffer and the live site position, body
    COM and xfrc_applied it writes; the plate geom (−1: none), geom → body ids, the TCP site
    and its live pose; the port power's start velocity and scratch arrays. Valid until the
    next :meth:`Plant.reset` or noise block (:meth:`Plant.noise_room`)."""

    P: np.ndarray
    F: np.ndarray
    S: np.ndarray
    noise: np.ndarray
    delay: np.ndarray
    MJ: np.ndarray
    CL: np.ndarray
    PU: np.ndarray
    push_force: np.ndarray
    site_pos: np.ndarray
    com: np.ndarray
    xfrc: np.ndarray
    gid: int
    geom_body: np.ndarray
    site: int
    site_p: np.ndarray
    site_R: np.ndarray
    v_port: np.ndarray
    f6: np.ndarray
    jac: np.ndarray
    v_mid: np.ndarray
    pout: np.ndarray


def check_profile_fits(robot, profile: Profile, rate_hz: float | None = None) -> int:
    """The plant steps per control period of a ``rate_hz`` loop (:func:`plant_steps_per_period`)
    of ``profile`` on ``robot``: the check every command makes before it simulates.

    Raises:
        ProfileError: ``profile`` does not have one joint per model joint, in model order.
        ConfigError: the plant cannot run at ``rate_hz``.
    """
    if tuple(profile.joints) != tuple(robot.joint_names):
        raise ProfileError(
            f"{profile.source}: key 'joints' lists {len(profile.joints)} joints "
            f"({', '.join(profile.joints)}) but the model {robot.path} has {robot.n} "
            f"({', '.join(robot.joint_names)}); the profile needs one [joints.<name>] "
            "per model joint, in model order"
        )
    return plant_steps_per_period(profile, rate_hz)


class Plant:
    """The simulated real robot.

    Args:
        robot: a :class:`~bcfe_tools.robot.Robot`.
        profile: a validated :class:`~bcfe_tools.config.profile.Profile` whose joints match
            the robot's joint names (ProfileError otherwise).
        seed: seed of the sensor noise.
        scene: plate and push (:class:`~bcfe_tools.plant.scene.Scene`).
        ideal: no friction, no drive noise and perfect undelayed sensors (same rigid body,
            same saturation); the "ideal motion" that scenario metrics compare against.
        rate_hz: control rate [Hz]: one :meth:`step` is 1/rate_hz, i.e. an integer number
            of the profile's ``dt`` (:func:`plant_steps_per_period`, ConfigError otherwise);
            None: one profile ``dt``.
    """

    def __init__(self, robot, profile: Profile, seed: int = 0, scene: Scene | None = None,
                 ideal: bool = False, rate_hz: float | None = None) -> None:
        per = check_profile_fits(robot, profile, rate_hz)
        self.robot = robot
        self.profile = profile
        self.seed = seed
        self.scene = scene if scene is not None else Scene()
        self.ideal = ideal
        self.n = n = robot.n
        self.dt = profile.dt * per                              # control period [s]
        h = profile.dt / profile.substeps                       # physics step [s]
        self.model = build_model(robot, self.scene, profile.plate, h)
        self.data = mujoco.MjData(self.model)
        m, d = self.model, self.data
        if m.nv != n:
            raise ProfileError(f"{robot.path}: model has {m.nv} DOF but {n} joints")
        self._substeps = profile.substeps * per
        self._shape = (n,)
        self._out_shape = (4, n)

        P = np.zeros((kern.NP, n))
        fs = profile.drive.friction_scale
        for i, jt in enumerate(profile.joints.values()):
            P[kern.P_FC, i], P[kern.P_FS, i], P[kern.P_VS, i] = fs * jt.Fc, fs * jt.Fs, jt.vs
            P[kern.P_S0, i], P[kern.P_S1, i], P[kern.P_S2, i] = jt.sigma0, jt.sigma1, fs * jt.sigma2
            P[kern.P_KLOAD, i] = fs * jt.load_coeff
            P[kern.P_R1, i], P[kern.P_PH1, i] = jt.ripple1, jt.ripple1_phase
            P[kern.P_R2, i], P[kern.P_PH2, i] = jt.ripple2, jt.ripple2_phase
            P[kern.P_ATC, i], P[kern.P_ATV, i] = jt.temp_coeff_coulomb, jt.temp_coeff_viscous
            P[kern.P_RTH, i], P[kern.P_CU, i] = jt.thermal_resistance, jt.copper_loss
            P[kern.P_ETH, i] = np.exp(-h / jt.thermal_time_constant)
            lag = max(LOAD_LAG_S, 2.0 * P[kern.P_KLOAD, i] * jt.sigma1 / jt.sigma0)
            P[kern.P_LOADB, i] = -np.expm1(-h / lag)
        P[kern.P_TREF] = profile.thermal.reference
        P[kern.P_TAMB] = profile.thermal.ambient
        P[kern.P_EFF] = robot.effort_limit
        P[kern.P_ENC] = 2 * np.pi / (profile.sensors.encoder_counts * robot.gear_ratio)
        P[kern.P_ARM] = m.dof_armature
        self._P = P
        eff = profile.effects
        F = np.zeros(kern.NF)
        F[kern.F_H] = h
        F[kern.F_DTC] = self.dt
        F[kern.F_BETA] = 1.0 - np.exp(-2 * np.pi * profile.sensors.velocity_filter_hz * self.dt)
        F[kern.F_LOAD] = float(eff.load_dependent_coulomb)
        F[kern.F_RIPPLE] = float(eff.ripple)
        F[kern.F_THERMAL] = float(eff.thermal and not ideal)
        F[kern.F_FRICTION] = float(not ideal)
        F[kern.F_SENSORS] = float(not ideal)
        self.latency_ticks = lat = 0 if ideal else profile.sensors.latency_ticks
        F[kern.F_LATENCY] = float(lat)
        F[kern.F_TRES] = profile.sensors.temp_resolution
        self._F = F
        self._S = np.zeros((kern.NS, n))
        self._delay = np.zeros((max(lat, 1), 4, n))
        eff_lim = np.where(np.isfinite(robot.effort_limit), robot.effort_limit, 0.0)
        sig = np.zeros((kern.NN, n))
        if not ideal:
            # σ is per plant step; held over `per` steps it is σ/√per: the same low-frequency
            # power whatever the control rate (a continuous-time disturbance, not a per-tick one)
            sig[kern.N_DRIVE] = profile.drive.torque_noise * eff_lim / np.sqrt(per)
            sig[kern.N_TAU] = profile.sensors.torque_noise * eff_lim
            sig[kern.N_ENC] = profile.sensors.encoder_noise * P[kern.P_ENC]
        self._noise_sigma = sig
        self._noisy = bool(np.any(sig != 0.0))
        # cached views of MuJoCo's buffers (valid for the life of self.data)
        self._qpos, self._qvel, self._qacc = d.qpos, d.qvel, d.qacc
        self._qfrc, self._damp = d.qfrc_applied, m.dof_damping
        self._plate_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, PLATE_NAME) if self.scene.plate else -1
        self._tcp_site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, robot.tcp_frame)
        self._push = self.scene.push
        if self._tcp_site >= 0:  # live views of the TCP site's pose (tcp_pose)
            self._site_p, self._site_R = d.site_xpos[self._tcp_site], d.site_xmat[self._tcp_site].reshape(3, 3)
        self._f6 = np.zeros(6)
        self._jac3 = np.zeros((3, self.model.nv))  # point Jacobian buffer (port_power)
        if self._push is not None:
            if self._tcp_site < 0:
                raise ProfileError(f"{robot.path}: a push needs a TCP site named '{robot.tcp_frame}'")
            body = int(m.site_bodyid[self._tcp_site])
            self._xfrc = d.xfrc_applied[body]
            self._site_pos = d.site_xpos[self._tcp_site]
            self._com = d.xipos[body]
            self._push_force = np.zeros(3)
            self._push_on = False  # xfrc_applied holds a non-zero push
            # a window [s] around the push's (t_start, t_start + duration): step() calls
            # _apply_push (the exact test) only inside it
            self._push_t0 = self._push.t_start - 1e-6
            self._push_t1 = self._push.t_start + self._push.duration + 1e-6
        step_c = kern.mj_step_address()  # mj_step called from the kernel (None: from Python)
        self._mj = None if not step_c else kern.mj_pack(step_c, m, d, self._substeps)
        # the compiled contact reads (plate force, port power), where MuJoCo's layout is known
        self._cl = None if self._mj is None else contacts.layout()
        self._geom_body = np.ascontiguousarray(m.geom_bodyid, dtype=np.int64)
        self._v_mid = np.zeros(n)
        self._port_out = np.zeros(3)
        kern.warm_up(n)
        self.reset(np.zeros(n))

    # ------------------------------------------------------------------ run
    def reset(self, q0, dq0=None, seed: int | None = None) -> Measurement:
        """Start at q0 [rad] (and dq0 [rad/s], default 0) at t = 0, bristles relaxed,
        motors at the profile's initial temperature. ``seed`` restarts the sensor noise
        (default: the plant's seed). Returns the measurement at t = 0."""
        n = self.n
        q0 = np.asarray(q0, dtype=float).reshape(-1)
        dq0 = np.zeros(n) if dq0 is None else np.asarray(dq0, dtype=float).reshape(-1)
        if q0.shape != (n,) or dq0.shape != (n,) or not (np.all(np.isfinite(q0)) and np.all(np.isfinite(dq0))):
            raise ValueError(f"reset needs q0 and dq0 of {n} finite values; got shapes {q0.shape}, {dq0.shape}")
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[:] = q0
        d.qvel[:] = dq0
        self._damp[:] = 0.0
        mujoco.mj_forward(m, d)
        S = self._S
        S[:] = 0.0
        S[kern.S_T] = self.profile.thermal.initial
        S[kern.S_LOAD] = d.qfrc_bias  # link-side load at rest: gravity (+ Coriolis) [N m]
        S[kern.S_E] = 1.0
        S[kern.S_PHI] = 1.0
        if self.ideal:
            qm = q0.copy()
        else:
            qm = np.floor(q0 / self._P[kern.P_ENC] + 0.5) * self._P[kern.P_ENC]
        S[kern.S_QMPREV] = qm
        S[kern.S_DQF] = dq0
        temp = S[kern.S_T].copy()
        if not self.ideal and self.profile.sensors.temp_resolution > 0:
            r = self.profile.sensors.temp_resolution
            temp = np.floor(temp / r + 0.5) * r
        self._delay[:, 0], self._delay[:, 1], self._delay[:, 2], self._delay[:, 3] = qm, dq0, 0.0, temp
        self._F[kern.F_DIDX] = 0.0
        self._rng = np.random.default_rng(self.seed if seed is None else seed)
        self._noise = np.zeros((_NOISE_BLOCK if not self._noisy else 0, kern.NN, n))
        self._k_noise = 0
        self._out_block, self._out_views, self._k_out = None, [], _OUT_BLOCK  # the first step allocates
        self._tick = 0
        self.t = 0.0
        if self._push is not None:
            self._xfrc[:] = 0.0
            self._push_on = False
            self._push_force[:] = 0.0
        self._port_v = dq0.copy()   # true velocity at the start of the next step (port_power)
        self._port_tick = 0
        return Measurement(0.0, qm.copy(), dq0.copy(), np.zeros(n), temp)

    # ------------------------------------------------- compiled loops
    def compiled_access(self) -> CompiledAccess | None:
        """The arrays of :class:`CompiledAccess`, or None where the step is not the compiled
        one, MuJoCo's contact layout is unknown, the model has no TCP site, or one of the
        methods a compiled loop stands in for (step, tcp_pose, plate_force, port_power) is
        not this class's own (a subclass or a patch: it must run as written)."""
        if self._mj is None or self._cl is None or self._tcp_site < 0:
            return None
        if any(getattr(type(self), k, None) is not f or k in vars(self) for k, f in _COMPILED_METHODS.items()):
            return None
        push = self._push
        if push is not None:
            PU = np.array([1.0, self._push_t0, self._push_t1, push.t_start, push.duration, push.ramp, *push.force])
            force, pos, com, xfrc = self._push_force, self._site_pos, self._com, self._xfrc
        else:
            PU = np.zeros(9)
            force, pos, com, xfrc = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(6)
        return CompiledAccess(self._P, self._F, self._S, self._noise, self._delay, self._mj, self._cl, PU, force,
                              pos, com, xfrc, int(self._plate_geom), self._geom_body, int(self._tcp_site),
                              self._site_p, self._site_R, self._port_v, self._f6, self._jac3, self._v_mid,
                              self._port_out)

    def noise_room(self) -> int:
        """Plant steps left in this noise block (a new block is drawn when none is)."""
        if self._k_noise >= self._noise.shape[0]:
            self._refill_noise()
        return self._noise.shape[0] - self._k_noise

    def counters(self) -> np.ndarray:
        """[tick, noise row, push on, last port-power tick] as float64 (a compiled loop's PST)."""
        return np.array([self._tick, self._k_noise, float(self._push_on) if self._push is not None else 0.0,
                         self._port_tick], dtype=float)

    def set_counters(self, counters) -> None:
        """Take the counters back from a compiled loop that stepped this plant."""
        self._tick, self._k_noise, self._port_tick = int(counters[0]), int(counters[1]), int(counters[3])
        if self._push is not None:
            self._push_on = bool(counters[2])
        self.t = self._tick * self.dt

    def _refill_noise(self) -> None:
        if self._noisy:
            self._noise = self._rng.standard_normal((_NOISE_BLOCK, kern.NN, self.n)) * self._noise_sigma
        self._k_noise = 0

    def step(self, tau_cmd) -> Measurement:
        """Apply ``tau_cmd`` [N m] (shape (n,); saturated at the effort limits) for one
        control period and return the measurement at its end.

        The hot path: a float64 array of shape (n,) is used as is; anything else is
        converted once (ValueError for a wrong size); a non-finite entry raises ValueError
        after the step (that joint got 0 N m). The period is one compiled call on
        preallocated arrays, MuJoCo's ``mj_step`` included (:func:`._kernels.plant_step`);
        this tick's noise is row k of the seeded block.
        """
        if tau_cmd.__class__ is not np.ndarray or tau_cmd.dtype is not _F64 or tau_cmd.shape != self._shape:
            tau_cmd = self._as_command(tau_cmd)
        k = self._k_noise
        if k >= self._noise.shape[0]:
            self._refill_noise()
            k = 0
        self._k_noise = k + 1
        if self._push is not None and (self._push_on or self._push_t0 < self.t < self._push_t1):
            self._apply_push()
        j = self._k_out
        if j >= _OUT_BLOCK:  # a new block (the old one lives on in the measurements handed out)
            self._out_block = np.empty((_OUT_BLOCK,) + self._out_shape)
            self._out_views = list(self._out_block.reshape(_OUT_BLOCK * self._out_shape[0], self.n))
            j = 0
        self._k_out = j + 1
        if self._mj is not None:  # the whole period in one compiled call, mj_step included
            bad = kern.plant_step(tau_cmd, self._P, self._F, self._S, self._noise, k, self._delay, self._out_block, j,
                                  self._mj)
        else:
            out = self._out_block[j]
            P, F, S, m, d, noise = self._P, self._F, self._S, self.model, self.data, self._noise
            last = self._substeps - 1
            bad = 0
            for s in range(self._substeps):
                bad += kern.friction_pre(tau_cmd, P, F, S, self._qpos, self._qvel, self._qfrc, self._damp, noise, k)
                mujoco.mj_step(m, d)
                kern.friction_post(P, F, S, self._qpos, self._qvel, self._qacc, noise, k, self._delay, s == last, out)
        self._tick += 1
        self.t = t = self._tick * self.dt
        if bad:
            names = [nm for nm, u in zip(self.robot.joint_names, tau_cmd) if not np.isfinite(u)]
            raise ValueError(f"non-finite torque command for {', '.join(names)} at t = {t - self.dt:g} s "
                             "(applied as 0 N m)")
        q, dq, tau, temp = self._out_views[4 * j:4 * j + 4]
        return Measurement(t, q, dq, tau, temp)

    def _as_command(self, tau_cmd) -> np.ndarray:
        tau = np.ascontiguousarray(tau_cmd, dtype=np.float64).reshape(-1)
        if tau.shape != self._shape:
            raise ValueError(f"tau_cmd needs {self.n} values (joints {', '.join(self.robot.joint_names)}), "
                             f"got shape {np.shape(tau_cmd)}")
        return tau

    def _apply_push(self) -> None:
        push = self._push
        s = self.t - push.t_start
        if not self._push_on and (s <= 0 or s >= push.duration):
            return  # no push now, and xfrc_applied already holds none (what scale 0 would write)
        scale = push.scale(self.t)
        self._push_on = scale != 0.0
        np.multiply(self._push.force, scale, out=self._push_force)
        kern.apply_push(self._push_force, self._site_pos, self._com, self._xfrc)

    # ------------------------------------------------------- ground truth
    @property
    def true_q(self) -> np.ndarray:
        """True joint position [rad], shape (n,) (a copy)."""
        return self.data.qpos.copy()

    @property
    def true_dq(self) -> np.ndarray:
        """True joint velocity [rad/s], shape (n,) (a copy)."""
        return self.data.qvel.copy()

    @property
    def friction_torque(self) -> np.ndarray:
        """Ground-truth friction of the last step [N m], shape (n,): the joint sees
        τ_cmd,sat − friction_torque (so it has the sign of the motion when sliding)."""
        return self._S[kern.S_TAUF].copy()

    @property
    def bristle_state(self) -> np.ndarray:
        """LuGre bristle deflection z [rad], shape (n,) (a copy)."""
        return self._S[kern.S_Z].copy()

    @property
    def temperature(self) -> np.ndarray:
        """True motor temperature [°C], shape (n,) (a copy)."""
        return self._S[kern.S_T].copy()

    @property
    def applied_torque(self) -> np.ndarray:
        """The torque the drive produced in the last step [N m], shape (n,) (a copy): the
        saturated command + the current-loop ripple (``drive.torque_noise``)."""
        return self._S[kern.S_TAUSAT].copy()

    def sim_warnings(self) -> dict[str, int]:
        """MuJoCo's instability warnings since :meth:`reset` → {name: count}, e.g.
        ``{"BADQACC": 1}`` (NaN, Inf or huge acceleration: MuJoCo reset the state)."""
        out = {}
        for w in (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQVEL,
                  mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADCTRL):
            n = int(self.data.warning[w].number)
            if n:
                out[w.name.removeprefix("mjWARN_")] = n
        return out

    def tcp_pose(self, p_out: np.ndarray | None = None, R_out: np.ndarray | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
        """True TCP position [m] (3,) and rotation (3, 3), world frame, at the current state:
        new arrays, or written into ``p_out`` (3,) and ``R_out`` (3, 3) and returned (for
        recorders on the hot path). ValueError when the model has no TCP site."""
        if self._tcp_site < 0:
            raise ValueError(f"{self.robot.path}: no MuJoCo site named '{self.robot.tcp_frame}' (the TCP frame) "
                             "in the plant model")
        mujoco.mj_kinematics(self.model, self.data)
        if p_out is None or R_out is None:
            sid = self._tcp_site
            return self.data.site_xpos[sid].copy(), self.data.site_xmat[sid].reshape(3, 3).copy()
        p_out[:] = self._site_p
        R_out[:] = self._site_R
        return p_out, R_out

    def port_power(self) -> tuple[float, float, float]:
        """Power the environment delivered to the robot in the last step [W]:
        (plate, plate's tangential part, push), all 0 without contact or push.

        Plate: Σ over the plate's contacts of f·v, f the full contact force on the robot's
        geom (normal and friction, :func:`mujoco.mj_contactForce` rotated from the contact
        frame to the world) and v the velocity of the robot body's material point at the
        contact position (its Jacobian × q̇). Push: the push force · the TCP site's velocity
        (the point it is applied at). The forces are those MuJoCo applied in the last step
        and q̇ is the step's mean true velocity (start + end)/2, so power × dt summed over
        the steps balances the robot's kinetic + potential energy against the actuators'
        work (to ~1e-6 J on an ideal arm hitting the plate, tests/test_passivity.py).
        Call it once after every :meth:`step` (it keeps the step's end velocity as the next
        step's start; a missed step falls back to the end velocity). Ground truth, for
        metrics; a controller never reads it.
        """
        m, d = self.model, self.data
        v_end = d.qvel
        gid = self._plate_geom
        pushing = self._push is not None and self._push_on and self._push_force.any()
        if self._cl is not None:  # the compiled reads (the same sums, in C order)
            if self._port_tick != self._tick - 1:
                self._port_v[:] = v_end  # a missed step: the end velocity alone
            contacts.port_power(self._mj, self._cl, gid, self._geom_body, self._tcp_site, self._port_v,
                                self._push_force if self._push is not None else self._port_out, pushing,
                                self._f6, self._jac3, self._v_mid, self._port_out)
            self._port_tick = self._tick
            out = self._port_out
            return float(out[0]), float(out[1]), float(out[2])
        ncon = d.ncon if gid >= 0 else 0
        v = None  # q̇ of the step, (start + end)/2 (else its end): only when a contact or the push needs it
        if ncon or pushing:
            v = 0.5 * (self._port_v + v_end) if self._port_tick == self._tick - 1 else v_end.copy()
        plate = tangential = push = 0.0
        f6, jac = self._f6, self._jac3
        if ncon:
            con = d.contact  # field arrays over the ncon contacts (one wrapper each, not one per contact)
            g1, g2, frames, pos = con.geom1, con.geom2, con.frame, con.pos
            for i in range(ncon):
                if g1[i] == gid:
                    other, sign = g2[i], 1.0    # the contact force acts on geom2 along +normal
                elif g2[i] == gid:
                    other, sign = g1[i], -1.0
                else:
                    continue
                mujoco.mj_contactForce(m, d, i, f6)
                frame = frames[i].reshape(3, 3)     # rows: normal, two tangents (world)
                mujoco.mj_jac(m, d, jac, None, pos[i], int(m.geom_bodyid[other]))
                vp = jac @ v
                vn = float(frame[0] @ vp)
                pw = sign * float(f6[:3] @ (frame @ vp))
                plate += pw
                tangential += pw - sign * float(f6[0]) * vn
        if pushing:
            mujoco.mj_jacSite(m, d, jac, None, self._tcp_site)
            push = float(self._push_force @ (jac @ v))
        self._port_v[:] = v_end
        self._port_tick = self._tick
        return plate, tangential, push

    def plate_force(self) -> float:
        """Normal contact force on the plate [N] (sum over its contacts; 0 without a plate)."""
        if self._plate_geom < 0:
            return 0.0
        if self._cl is not None:
            return contacts.plate_force(self._mj, self._cl, self._plate_geom, self._f6)
        d, gid = self.data, self._plate_geom
        total = 0.0
        if not d.ncon:
            return total
        f6 = self._f6
        con = d.contact
        g1, g2 = con.geom1, con.geom2
        for i in range(d.ncon):
            if g1[i] == gid or g2[i] == gid:
                mujoco.mj_contactForce(self.model, d, i, f6)
                total += f6[0]
        return float(total)


#: The methods a compiled loop stands in for (:meth:`Plant.compiled_access`), as defined here.
_COMPILED_METHODS = {k: getattr(Plant, k) for k in ("step", "tcp_pose", "plate_force", "port_power")}
