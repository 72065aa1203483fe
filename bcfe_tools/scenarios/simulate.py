"""Closed loop of one run: the simulated plant and the bounded NRIC controller at the
control rate, recording a :class:`~bcfe_tools.scenarios.trace.Trace`.

The controller sees only the plant's measurements (q, q̇, t). The recorder reads the
plant's ground-truth TCP pose and plate force, which is what the scenario metrics compare.
The plant steps a whole number of its own steps per control period (ConfigError otherwise).
Its seed drives the drive's current-loop ripple and the encoder jitter, both in the loop:
a run is deterministic for a seed, and statistics come from running several seeds
(:mod:`bcfe_tools.scenarios.stats`).
"""
from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from bcfe_tools.robot import Robot
from bcfe_tools.scenarios.base import Setup
from bcfe_tools.scenarios.trace import RunSpec, Trace

#: Velocity the friction feed-forward is evaluated at. "nominal" (q̇_n of the nominal plant)
#: rather than the controller's default "measured": chosen when the measured velocity made
#: joint0 hunt on the noise-free 1 kHz plant; at 4 kHz with drive noise it keeps the lower
#: Exp2 plate force and the smoother command (measured, reference: docs/control.md).
FF_VELOCITY = "nominal"


def arm_bound(bound, robot: Robot):
    """The scenarios' constant bounds α·w for this arm: α is Indy7-equivalent (the paper's
    values 5–30 N m) and scaled by the arm's payload class (:func:`rectangle.force_scale`,
    1 on the Indy7, 0.35 on the UR5, 0.20 on the Panda); w = 1 for joints with ≥ 30 % of the
    largest effort limit, else 0.5 (the paper's 1,1,1,.5,.5,.5 on the Indy7). Other bounds
    and explicit weights pass unchanged."""
    from bcfe_tools.control.bound import ConstantBound
    from bcfe_tools.arm_defaults import default_weights
    from bcfe_tools.scenarios.rectangle import force_scale

    if not isinstance(bound, ConstantBound) or bound.weights is not None:
        return bound
    s = force_scale(robot)
    return ConstantBound(bound.alpha, tuple(s * w for w in default_weights(robot)))


def make_scene(scenario: Setup, ideal: bool):
    """The plant scene of a scenario (free space for the ideal motion)."""
    from bcfe_tools.plant import Scene

    return Scene(plate=None, push=None) if ideal else Scene(plate=scenario.plate, push=scenario.push)


#: How often [s] the scenario loop takes the feed-forward to the measured motor temperature
#: (configs with [temperature.<joint>] coefficients only).
TEMPERATURE_PERIOD_S = 0.1


def make_target(scenario: Setup, dt: float | None = None, steps: int = 0):
    """A function t [s] → the controller's task-space target at t (constant orientation).

    With ``dt`` [s] and ``steps``, the reference is sampled once on the grid k·dt and the
    function looks the tick up (the 1 kHz loop then only indexes arrays); other times fall
    back to :meth:`RectanglePath.sample`.
    """
    from bcfe_tools.control import TaskTarget

    R = np.ascontiguousarray(scenario.R, dtype=float)
    zero = np.zeros(3)

    def exact(t: float):
        s = scenario.path.sample(t)
        return TaskTarget(p=s.p, R=R, v=np.concatenate([s.v, zero]), a=np.concatenate([s.a, zero]))

    if dt is None or steps <= 0:
        return exact
    P, _, V, A = target_grid(scenario, dt, steps)
    inv = 1.0 / dt

    def grid(t: float):
        k = int(t * inv + 0.5)
        if 0 <= k < steps and abs(k * dt - t) < 1e-9:
            return TaskTarget(P[k], R, V[k], A[k])
        return exact(t)

    return grid


def target_grid(scenario: Setup, dt: float, steps: int):
    """The reference on the grid k·dt, k < ``steps``: p (steps, 3) [m], R (3, 3) (constant),
    v and a (steps, 6) [m/s, m/s²] (angular parts 0), all C-contiguous float64."""
    g = scenario.path.sample_grid(np.arange(steps) * dt)
    P = np.ascontiguousarray(g.p, dtype=float)
    V = np.zeros((steps, 6))
    A = np.zeros((steps, 6))
    V[:, :3], A[:, :3] = g.v, g.a
    return P, np.ascontiguousarray(scenario.R, dtype=float), V, A


class _Record(NamedTuple):
    """The run's preallocated record arrays (rows: ticks), as :class:`Trace` names them."""

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    tau_a: np.ndarray
    to_real: np.ndarray
    bound: np.ndarray
    p: np.ndarray
    R: np.ndarray
    p_des: np.ndarray
    force: np.ndarray
    port: np.ndarray | None


#: Ticks of one compiled block at most (the Python loop is touched once per block).
BLOCK_TICKS = 500


def _compiled_ticks(plant, ctrl, m, scenario: Setup, dt: float, steps: int, temp_every: int,
                    on_tick, rec: _Record):
    """Run ticks 0, 1, … in compiled blocks (:func:`._loop.run_block`) → (k, m): the first
    tick left to the Python loop (``steps`` when all ran) and the measurement at it.

    Python between blocks: progress, the feed-forward's temperature, a new block of plant
    noise; the blocks end where those fall due. Nothing runs compiled unless the controller
    exposes its compiled tick (:meth:`BoundedNric.compiled_tick`) and the plant its compiled
    step and contact reads.
    """
    from bcfe_tools.plant.plant import Measurement
    from bcfe_tools.scenarios import _loop

    from bcfe_tools.control import BoundedNric, TaskTarget

    if plant.compiled_access() is None or not isinstance(ctrl, BoundedNric):
        return 0, m
    Pg, Rg, Vg, Ag = target_grid(scenario, dt, steps)

    arrays = ctrl.compiled_tick(m.t, m.q, m.dq, TaskTarget(Pg[0], Rg, Vg[0], Ag[0]))
    if arrays is None:
        return 0, m
    RB, CP, CB, CG, CX = arrays
    meas = np.empty((1, 4, plant.n))
    meas[0, 0], meas[0, 1], meas[0, 2], meas[0, 3] = m.q, m.dq, m.tau, m.temp
    port = rec.port if rec.port is not None else np.zeros((1, 3))
    k = 0
    while k < steps:
        if on_tick is not None and k % 500 == 0:
            on_tick(k, steps)
        if temp_every and k % temp_every == 0:
            ctrl.set_temperature(meas[0, 3].copy())
        room = plant.noise_room()
        acc = plant.compiled_access()
        k1 = min(steps, (k // BLOCK_TICKS + 1) * BLOCK_TICKS, k + room)
        if temp_every:
            k1 = min(k1, (k // temp_every + 1) * temp_every)
        PST = plant.counters()
        k, status = _loop.run_block(
            k, k1, steps, RB, CP, CB, CG, CX, Pg, Rg, Vg, Ag,
            acc.P, acc.F, acc.S, acc.noise, acc.delay, meas, acc.MJ, acc.CL, PST, acc.PU, acc.push_force,
            acc.site_pos, acc.com, acc.xfrc, acc.gid, acc.geom_body, acc.site, acc.site_p, acc.site_R,
            acc.v_port, acc.f6, acc.jac, acc.v_mid, acc.pout, rec.port is not None,
            rec.t, rec.q, rec.dq, rec.tau, rec.tau_a, rec.to_real, rec.bound, rec.p, rec.R, rec.p_des,
            rec.force, port)
        plant.set_counters(PST)
        if status != _loop.DONE:
            if status == _loop.BAD_COMMAND:  # the controller saturates and checks its command: never
                raise ValueError(f"non-finite torque command at t = {plant.t - plant.dt:g} s (applied as 0 N m)")
            break
    if k:
        ctrl.compiled_ticks_done(rec.t[k - 1])
    return k, Measurement(plant.t, meas[0, 0].copy(), meas[0, 1].copy(), meas[0, 2].copy(), meas[0, 3].copy())


def simulate(spec: RunSpec, scenario: Setup, robot: Robot, cfg, profile, seed: int,
             on_tick: Callable[[int, int], None] | None = None, ff_velocity: str = FF_VELOCITY,
             payload_kg: float = 0.0, model_error: float = 0.0, sign_width: float | None = None,
             controller: Callable | None = None, loop: str = "compiled") -> Trace:
    """Run ``spec`` on ``scenario`` for ``scenario.duration`` seconds at the config's rate.

    Args:
        cfg: the controller config (``bcfe_tools.config.ControllerConfig``).
        profile: the plant profile (``bcfe_tools.plant.load_profile``).
        seed: plant noise seed (recorded in the trace).
        on_tick: called as on_tick(k, n_steps) every 500 ticks (progress).
        ff_velocity: ``nominal``, ``measured`` or ``reference``, passed to the controller.
        sign_width: the feed-forward's sign smoothing width [rad/s] (None: the controller's default).
        payload_kg: unmodelled mass at the plant's TCP [kg] (not in the ideal motion).
        model_error: the controller model's link masses × (1 + model_error) (not in the
            ideal motion).
        controller: builds the controller from BoundedNric's arguments (default
            :class:`~bcfe_tools.control.BoundedNric`; e.g. the exported C library's binding).
        loop: ``compiled``: blocks of ticks in one compiled call each (:mod:`._loop`) where the
            controller's tick and the plant's step are compiled kernels and MuJoCo's contact
            layout is known, the Python loop for the rest of the run from the first tick
            that is not (another controller, a latched fault); ``python``: the Python loop
            throughout. Both give the same trace (tests/test_scenarios_compiled_loop.py).
    """
    from bcfe_tools.control import BoundedNric
    from bcfe_tools.plant import Plant

    dt = 1.0 / float(cfg.control_rate_hz)
    from bcfe_tools.dynamics import RigidBody
    from bcfe_tools.plant import Scene

    scene = make_scene(scenario, spec.ideal)
    if payload_kg > 0 and not spec.ideal:
        scene = Scene(plate=scene.plate, push=scene.push, payload_kg=float(payload_kg))
    plant = Plant(robot, profile, seed=seed, scene=scene, ideal=spec.ideal,
                  rate_hz=cfg.control_rate_hz)  # one control period = a whole number of plant steps
    body = None if (model_error == 0.0 or spec.ideal) else RigidBody(robot).with_link_masses_scaled(1.0 + model_error)
    with warnings.catch_warnings(record=True) as caught:  # kept in the trace, reported once by the runner
        warnings.simplefilter("always")
        make = BoundedNric if controller is None else controller
        ctrl = make(robot, cfg, bound=arm_bound(spec.bound, robot), compensate=spec.compensate, space="task", dt=dt,
                    ff_velocity=ff_velocity, body=body,
                    **({} if sign_width is None else {"sign_width": float(sign_width)}))
        m = plant.reset(scenario.q0)
        ctrl.reset(m.q, m.dq)
    steps = int(round(scenario.duration / dt)) + 1
    target = make_target(scenario, dt, steps)
    n = robot.n
    q, dq, tau_rec, tau_a, to_real, bound = (np.empty((steps, n)) for _ in range(6))
    t = np.empty(steps)
    p = np.empty((steps, 3))
    R = np.empty((steps, 3, 3))
    p_des = np.empty((steps, 3))
    force = np.empty(steps)
    fault = np.zeros(steps, dtype=bool)
    # the loop records into these preallocated arrays, from live views of the controller's last tick
    live_a, live_real, live_bound = ctrl.live("tau_a"), ctrl.live("to_real"), ctrl.live("bound")
    ctrl_step, plant_step, tcp_pose, plate_force = ctrl.step, plant.step, plant.tcp_pose, plant.plate_force
    port = np.zeros((steps, 3)) if (scene.plate is not None or scene.push is not None) else None
    rec = _Record(t, q, dq, tau_rec, tau_a, to_real, bound, p, R, p_des, force, port)
    # the feed-forward at the measured motor temperature, where the config has [temperature.*]
    # coefficients: re-packed every TEMPERATURE_PERIOD_S (the motors' thermal
    # time constant is minutes; re-packing is Python, not for every tick)
    temp_every = (max(1, int(round(TEMPERATURE_PERIOD_S / dt)))
                  if cfg.temperature and spec.compensate and not spec.ideal else 0)
    if loop not in ("compiled", "python"):
        raise ValueError(f"loop must be 'compiled' or 'python', got {loop!r}")
    wall, cpu = time.perf_counter(), time.thread_time()
    k = 0
    if loop == "compiled":
        k, m = _compiled_ticks(plant, ctrl, m, scenario, dt, steps, temp_every, on_tick, rec)
    for k in range(k, steps):
        tk = m.t
        if temp_every and k % temp_every == 0:
            ctrl.set_temperature(m.temp)
        tgt = target(tk)
        tau = ctrl_step(tk, m.q, m.dq, tgt)
        t[k] = tk
        q[k], dq[k], tau_rec[k] = m.q, m.dq, tau
        tau_a[k], to_real[k], bound[k] = live_a, live_real, live_bound
        fault[k] = ctrl.fault
        tcp_pose(p[k], R[k])
        p_des[k] = tgt.p
        force[k] = plate_force()
        if port is not None and k:
            port[k] = plant.port_power()  # ground truth at the port (passivity metrics)
        if on_tick is not None and k % 500 == 0:
            on_tick(k, steps)
        if k + 1 < steps:
            m = plant_step(tau)
    wall, cpu = time.perf_counter() - wall, time.thread_time() - cpu
    return Trace(spec=spec, joint_names=robot.joint_names, seed=seed, t=t, q=q, dq=dq,
                 tau=tau_rec, p=p, R=R, p_des=p_des, plate_force=force, tau_a=tau_a,
                 to_real=to_real, bound=bound, fault=fault, wall_time_s=wall, cpu_time_s=cpu, port_power=port,
                 warnings=tuple(dict.fromkeys(str(w.message) for w in caught)), sim_warnings=plant.sim_warnings())
