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
    g = scenario.path.sample_grid(np.arange(steps) * dt)
    P = np.ascontiguousarray(g.p)
    V = np.zeros((steps, 6))
    A = np.zeros((steps, 6))
    V[:, :3], A[:, :3] = g.v, g.a
    inv = 1.0 / dt

    def grid(t: float):
        k = int(t * inv + 0.5)
        if 0 <= k < steps and abs(k * dt - t) < 1e-9:
            return TaskTarget(P[k], R, V[k], A[k])
        return exact(t)

    return grid


def simulate(spec: RunSpec, scenario: Setup, robot: Robot, cfg, profile, seed: int,
             on_tick: Callable[[int, int], None] | None = None, ff_velocity: str = FF_VELOCITY,
             payload_kg: float = 0.0, model_error: float = 0.0, sign_width: float | None = None,
             controller: Callable | None = None) -> Trace:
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
    # the feed-forward at the measured motor temperature, where the config has [temperature.*]
    # coefficients: re-packed every TEMPERATURE_PERIOD_S (the motors' thermal
    # time constant is minutes; re-packing is Python, not for every tick)
    temp_every = (max(1, int(round(TEMPERATURE_PERIOD_S / dt)))
                  if cfg.temperature and spec.compensate and not spec.ideal else 0)
    wall = time.perf_counter()
    for k in range(steps):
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
    wall = time.perf_counter() - wall
    return Trace(spec=spec, joint_names=robot.joint_names, seed=seed, t=t, q=q, dq=dq,
                 tau=tau_rec, p=p, R=R, p_des=p_des, plate_force=force, tau_a=tau_a,
                 to_real=to_real, bound=bound, fault=fault, wall_time_s=wall, port_power=port,
                 warnings=tuple(dict.fromkeys(str(w.message) for w in caught)), sim_warnings=plant.sim_warnings())
