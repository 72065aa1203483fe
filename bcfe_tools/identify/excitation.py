"""A Fourier excitation of the simulated robot, logged for trajectory-mode identification.

Simulation side, like :mod:`.sweep`: the plant is run here, identification sees the log only.
Every joint follows a finite Fourier series (Swevers et al. 1997) about the pose,

    q_i(t) = q0_i + s(t) Σ_{k=1}^{H} [a_ik/(k ω_f) sin(k ω_f t) − b_ik/(k ω_f) cos(k ω_f t) + b_ik/(k ω_f)]

with seeded random coefficients scaled so each joint's peak speed is ``v_peak`` [rad/s] and
its excursion stays within ``amplitude`` [rad] (and its joint range), and s(t) a 1-s
smooth fade-in and fade-out (the log starts and ends at rest). A computed-torque PD from
the robot model tracks it: τ = RNEA(q, q̇_ref, q̈_ref) + Kp e + Kd ė (friction is left to
the feedback, so the logged torque carries it).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bcfe_tools.dynamics import RigidBody
from bcfe_tools.identify.log import JointLog, Log


@dataclass(frozen=True)
class Excitation:
    """Design of the Fourier excitation (SI units): duration [s], fundamental period [s],
    harmonics H, peak speed per joint [rad/s], largest excursion about the pose [rad],
    fade-in/out [s], tracking bandwidth [rad/s], seed of the coefficients."""

    duration: float = 30.0
    period: float = 10.0
    harmonics: int = 5
    v_peak: float = 1.0
    amplitude: float = 0.8
    fade_s: float = 1.0
    bandwidth: float = 30.0
    seed: int = 0


def reference(design: Excitation, pose: np.ndarray, lower: np.ndarray, upper: np.ndarray,
              dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(t, q_ref, dq_ref, ddq_ref), arrays (T,) and (T, n), of the design about ``pose``."""
    rng = np.random.default_rng(design.seed)
    n = pose.shape[0]
    t = np.arange(int(round(design.duration / dt))) * dt
    w = 2 * np.pi / design.period * np.arange(1, design.harmonics + 1)
    s = np.clip(np.minimum(t, t[-1] - t) / design.fade_s, 0, 1)
    s = s * s * (3 - 2 * s)  # smoothstep
    q = np.empty((t.size, n))
    for i in range(n):
        a, b = rng.normal(0, 1, design.harmonics), rng.normal(0, 1, design.harmonics)
        f = (np.sin(np.outer(t, w)) * (a / w) - np.cos(np.outer(t, w)) * (b / w) + b / w).sum(axis=1)
        v = np.gradient(f, t)
        room = min(design.amplitude, upper[i] - pose[i] - 0.1, pose[i] - lower[i] - 0.1)
        scale = min(design.v_peak / np.max(np.abs(v)), room / max(np.max(np.abs(f)), 1e-12))
        q[:, i] = pose[i] + s * scale * f
    dq = np.gradient(q, t, axis=0)
    ddq = np.gradient(dq, t, axis=0)
    return t, q, dq, ddq


def run_excitation(robot, profile, design: Excitation, seed: int = 0, pose: np.ndarray | None = None,
                   on_step=None) -> Log:
    """Run the excitation on a fresh :class:`~bcfe_tools.plant.Plant` (sensor noise seed
    ``seed``) and return its log (every joint; t, q, dq, tau, temp). ``on_step(i, plant)``,
    if given, is called after every plant step (e.g. to record the plant's ground truth in a
    benchmark; identification never sees it)."""
    from bcfe_tools.plant import Plant  # the simulated robot: the only place a profile is used

    plant = Plant(robot, profile, seed=seed)
    dt, n = plant.dt, robot.n
    pose = np.clip(np.zeros(n), robot.lower, robot.upper) if pose is None else np.asarray(pose, float)
    t, q_ref, dq_ref, ddq_ref = reference(design, pose, robot.lower, robot.upper, dt)
    rb = RigidBody(robot)
    J = rb.mass_matrix(pose).diagonal()
    w = design.bandwidth
    kp, kd = 3 * J * w ** 2, 3 * np.maximum(J, 0.2) * w
    T = t.size
    Q, DQ, TAU, TEMP = (np.empty((T, n)) for _ in range(4))
    times = np.empty(T)
    m = plant.reset(q_ref[0])
    for i in range(T):
        tau = rb.inverse_dynamics(m.q, dq_ref[i], ddq_ref[i]) + kp * (q_ref[i] - m.q) + kd * (dq_ref[i] - m.dq)
        m = plant.step(tau)
        times[i], Q[i], DQ[i], TAU[i], TEMP[i] = m.t, m.q, m.dq, m.tau, m.temp
        if on_step is not None:
            on_step(i, plant)
    joints = {nm: JointLog(q=Q[:, j], dq=DQ[:, j], tau=TAU[:, j], temp=TEMP[:, j])
              for j, nm in enumerate(robot.joint_names)}
    return Log(t=times, joints=joints)
