"""Seeded synthetic logs with the properties of real robots' logs, on the 1-DoF
test models: ``wheel.xml`` (continuous joint, no gravity torque, inertia 0.06 kg m²) and
``pendulum.xml`` (limited joint, gravity).

The friction truth is the paper's static model with :data:`TRUTH` (no Stribeck hump), so a
fit that reports one has invented it. Every generator returns a DataFrame in the log format
(``t``, ``q_<joint>``, ``dq_<joint>``, ``tau_<joint>``) and takes a seed.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from bcfe_tools.friction import static_friction

DATA = Path(__file__).parent / "data"
WHEEL = DATA / "wheel.xml"
PENDULUM = DATA / "pendulum.xml"
J_WHEEL = 0.06  # [kg m²] inertia of the wheel about its axis
TRUTH = {"Fc": 1.2, "Fv1": 1.5, "Fv2": 0.4}  # [N m], [N m], [rad/s]


def true_friction(v: np.ndarray, truth: dict | None = None) -> np.ndarray:
    """The static-model truth [N m] at velocities ``v`` [rad/s]."""
    p = TRUTH if truth is None else truth
    return static_friction(np.asarray(v, float), p["Fc"], p["Fv1"], p["Fv2"])


def _integrate(t: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])


def wheel_frame(t, v, rng, *, dq_noise=2e-4, tau_noise=0.01, offset=0.0, q0=0.0, truth=None,
                joint="spin") -> pd.DataFrame:
    """A wheel log from the true velocity ``v`` [rad/s] at times ``t`` [s]: τ = J q̈ + τ_f(q̇)
    + offset + noise; q̇ measured with noise of std ``dq_noise`` (scalar or per sample)."""
    t, v = np.asarray(t, float), np.asarray(v, float)
    q = q0 + _integrate(t, v)
    a = np.gradient(v, t)
    tau = J_WHEEL * a + true_friction(v, truth) + offset + rng.normal(0.0, tau_noise, t.size)
    dq = v + rng.normal(0.0, 1.0, t.size) * dq_noise
    return pd.DataFrame({"t": t, f"q_{joint}": q, f"dq_{joint}": dq, f"tau_{joint}": tau})


def plateau_velocity(speeds, hold_s: float = 1.5, dt: float = 1e-3, accel: float = 4.0,
                     both: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(t [s], v [rad/s]) of constant-velocity plateaus at ``speeds``, each reached with a
    ``accel`` [rad/s²] ramp from rest and followed by a stop (both directions: +v then −v)."""
    legs = []
    for s in speeds:
        for sg in ((1, -1) if both else (1,)):
            ramp = np.arange(0, s, accel * dt)
            legs += [sg * ramp, np.full(int(hold_s / dt), sg * s), sg * ramp[::-1], np.zeros(int(0.2 / dt))]
    v = np.concatenate([np.zeros(int(0.2 / dt))] + legs)
    return np.arange(v.size) * dt, v


def sweep(seed: int = 0, *, both: bool = True, speeds=None, hold_s: float = 1.5, offset: float = 0.0,
          q0: float = 0.0, truth=None) -> pd.DataFrame:
    """A clean plateau sweep of the wheel (2e-4 rad/s velocity noise, 0.01 N m torque noise)."""
    speeds = np.geomspace(0.02, 2.0, 8) if speeds is None else speeds
    t, v = plateau_velocity(speeds, hold_s, both=both)
    return wheel_frame(t, v, np.random.default_rng(seed), offset=offset, q0=q0, truth=truth)


def wrapped(seed: int = 0) -> pd.DataFrame:
    """A sweep whose q is reported in [0, 2π), as some continuous joints do (many wraps)."""
    f = sweep(seed, q0=5.0, speeds=np.geomspace(0.05, 3.0, 8), hold_s=2.5)
    f["q_spin"] = np.mod(f["q_spin"], 2 * np.pi)
    return f


def multiturn(seed: int = 0) -> pd.DataFrame:
    """The :func:`wrapped` log unwrapped: positions of many turns on a joint without limits."""
    return sweep(seed, q0=5.0, speeds=np.geomspace(0.05, 3.0, 8), hold_s=2.5)


def short_runs(seed: int = 0, mirrored: bool = False, speeds=None) -> pd.DataFrame:
    """Ten 3-s runs from rest at 0.03–1.5 rad/s (or ``speeds``), 1-s time gaps between them (no
    samples), a 20 % start overshoot, velocity noise std 0.016 rad/s at 0.03 (> 50 %), 0.012 at
    0.3 (4 %), 0.04 at 1.5 rad/s. ``mirrored`` adds each run in the negative direction too."""
    rng = np.random.default_rng(seed)
    dt = 1e-3
    speeds = np.geomspace(0.03, 1.5, 10) if speeds is None else np.asarray(speeds, float)
    wn, zeta = 12.0, 0.45  # step response: ~20 % overshoot, settled in ~0.6 s
    ts, vs, noise = [], [], []
    t0 = 0.0
    for s in speeds:
        for sg in ((1, -1) if mirrored else (1,)):
            tt = np.arange(int(3.0 / dt)) * dt
            wd = wn * np.sqrt(1 - zeta ** 2)
            step = 1 - np.exp(-zeta * wn * tt) * (np.cos(wd * tt) + zeta / np.sqrt(1 - zeta ** 2) * np.sin(wd * tt))
            stop = np.clip((3.0 - tt) / 0.15, 0, 1)  # 0.15 s stop at the end
            ts.append(t0 + tt)
            vs.append(sg * s * step * stop)
            noise.append(np.full(tt.size, np.interp(np.log(s), np.log([0.03, 0.3, 1.5]), [0.016, 0.012, 0.04])))
            t0 = ts[-1][-1] + 1.0  # a 1-s gap
    parts = []
    q_end = 0.0
    for t, v, n in zip(ts, vs, noise):
        f = wheel_frame(t, v, rng, dq_noise=n, tau_noise=0.03, q0=q_end)
        q_end = float(f["q_spin"].iloc[-1])
        parts.append(f)
    return pd.concat(parts, ignore_index=True)


def _fourier_velocity(rng, duration: float, f0: float, harmonics: int, amplitude: float, dt: float):
    """(t [s], q̇ [rad/s]): Σ_k a_k sin(2π k f0 t) + b_k cos(…) with a_k, b_k drawn from ``rng``,
    scaled to a peak of ``amplitude``."""
    t = np.arange(int(duration / dt)) * dt
    a, b = rng.normal(0, 1, harmonics), rng.normal(0, 1, harmonics)
    w = 2 * np.pi * f0 * np.arange(1, harmonics + 1)
    v = np.sin(np.outer(t, w)) @ a + np.cos(np.outer(t, w)) @ b
    return t, v * (amplitude / np.max(np.abs(v)))


def fourier(seed: int = 0, duration: float = 30.0, f0: float = 0.1, harmonics: int = 5,
            amplitude: float = 1.0, dt: float = 1e-3) -> pd.DataFrame:
    """A Fourier excitation of the wheel: q̇ = Σ_k a_k sin(2π k f0 t) + b_k cos(…), peak
    velocity ~``amplitude`` [rad/s]; no plateaus anywhere."""
    rng = np.random.default_rng(seed)
    t, v = _fourier_velocity(rng, duration, f0, harmonics, amplitude, dt)
    return wheel_frame(t, v, rng)


def slow_continuous(seed: int = 0, duration: float = 40.0) -> pd.DataFrame:
    """Slow continuous motion: q = 0.6 sin(2π 0.05 t) (peak 0.19 rad/s), no plateaus."""
    t = np.arange(int(duration / 1e-3)) * 1e-3
    v = 0.6 * 2 * np.pi * 0.05 * np.cos(2 * np.pi * 0.05 * t)
    return wheel_frame(t, v, np.random.default_rng(seed))


def irregular(seed: int = 0) -> pd.DataFrame:
    """The :func:`sweep` sampled at irregular intervals, uniform in 1–8 ms."""
    rng = np.random.default_rng(seed)
    tf, vf = plateau_velocity(np.geomspace(0.02, 2.0, 8), 1.5, dt=2.5e-4)
    t = np.cumsum(rng.uniform(1e-3, 8e-3, int(tf[-1] / 4e-3) + 10))
    t = t[t < tf[-1]]
    v = np.interp(t, tf, vf)
    qf = _integrate(tf, vf)
    a = np.interp(t, tf, np.gradient(vf, tf))
    tau = J_WHEEL * a + true_friction(v) + rng.normal(0, 0.01, t.size)
    return pd.DataFrame({"t": t, "q_spin": np.interp(t, tf, qf), "dq_spin": v + rng.normal(0, 2e-4, t.size),
                         "tau_spin": tau})


TWO_LINK = DATA / "two_link.xml"


def model_frame(robot, t, q, rng, *, moving, tau_noise=0.01, dq_noise=2e-4, offset=0.0, truth=None):
    """A log of ``robot`` along the true positions ``q`` [rad] (T, n) at times ``t`` [s]:
    τ = RNEA(q, q̇, q̈) of the model + the static-model truth on the joints in ``moving``
    (+ ``offset`` [N m]) + noise; q̇ measured with noise. Columns of every joint."""
    from bcfe_tools.dynamics import RigidBody

    t, q = np.asarray(t, float), np.asarray(q, float)
    dq = np.gradient(q, t, axis=0)
    ddq = np.gradient(dq, t, axis=0)
    tau = RigidBody(robot).inverse_dynamics_batch(q, dq, ddq)
    cols = {"t": t}
    for k, name in enumerate(robot.joint_names):
        f = (true_friction(dq[:, k], truth) + offset) if name in moving else 0.0
        cols[f"q_{name}"] = q[:, k]
        cols[f"dq_{name}"] = dq[:, k] + rng.normal(0.0, dq_noise, t.size)
        cols[f"tau_{name}"] = tau[:, k] + f + rng.normal(0.0, tau_noise, t.size)
    return pd.DataFrame(cols)


def one_joint_moves(seed: int = 0, *, held: float = 1.0, moving: str = "elbow", both: bool = True) -> pd.DataFrame:
    """The two-link arm: ``moving`` runs a plateau sweep (0.05–1.5 rad/s, from −1.2 rad), the
    other joint is held still at ``held`` [rad] (its holding torque logged): the commonest
    identification experiment, one joint at a time."""
    from bcfe_tools.robot import load_robot

    rob = load_robot(TWO_LINK)
    t, v = plateau_velocity(np.geomspace(0.05, 1.5, 8), 1.5, both=both)
    k = rob.joint_index(moving)
    q = np.full((t.size, rob.n), float(held))
    q[:, k] = -1.2 + _integrate(t, v)
    return model_frame(rob, t, q, np.random.default_rng(seed), moving=(moving,))


def excitation(seed: int = 0, duration: float = 50.0, f0: float = 0.02, harmonics: int = 12,
               amplitude: float = 1.5, dq_noise: float = 0.01, dt: float = 1e-3) -> pd.DataFrame:
    """A long many-harmonic excitation of the wheel (a real arm's identification trajectory):
    q̇ = Σ_k a_k sin(2π k f0 t) + b_k cos(…), peak ~``amplitude`` [rad/s], velocity noise
    ``dq_noise`` [rad/s]. Its slow velocity peaks are flat enough, for that noise, to pass a
    plateau's flatness test one by one."""
    rng = np.random.default_rng(seed)
    t, v = _fourier_velocity(rng, duration, f0, harmonics, amplitude, dt)
    return wheel_frame(t, v, rng, dq_noise=dq_noise)


def write_bag(frame: pd.DataFrame, path, kind: str = "mcap", topic: str = "/joint_states", prefix: str = "",
              extra_joints: tuple[str, ...] = (), stamp0_ns: int = 1_700_000_000 * 10 ** 9) -> Path:
    """Write a log frame as sensor_msgs/JointState messages with ``rosbags``: ``kind`` "mcap"
    or "sqlite3" (a rosbag2 folder at ``path``) or "ros1" (a .bag file). ``prefix`` goes
    before every joint name; ``extra_joints`` are logged too at 0 (e.g. gripper fingers)."""
    from rosbags.typesys import Stores, get_typestore

    path = Path(path)
    names = [c[2:] for c in frame.columns if c.startswith("q_")]
    ts = get_typestore(Stores.ROS1_NOETIC if kind == "ros1" else Stores.ROS2_HUMBLE)
    JS = ts.types["sensor_msgs/msg/JointState"]
    Header, Time = ts.types["std_msgs/msg/Header"], ts.types["builtin_interfaces/msg/Time"]
    t_ns = stamp0_ns + np.round(frame["t"].to_numpy() * 1e9).astype(np.int64)
    pos = np.column_stack([frame[f"q_{n}"] for n in names] + [np.zeros(len(frame))] * len(extra_joints))
    vel = np.column_stack([frame[f"dq_{n}"] for n in names] + [np.zeros(len(frame))] * len(extra_joints))
    eff = np.column_stack([frame[f"tau_{n}"] for n in names] + [np.zeros(len(frame))] * len(extra_joints))
    msg_names = [prefix + n for n in names] + list(extra_joints)

    def messages():
        for i, ns in enumerate(t_ns):
            sec, nsec = divmod(int(ns), 10 ** 9)
            header = (Header(seq=i, stamp=Time(sec=sec, nanosec=nsec), frame_id="") if kind == "ros1"
                      else Header(stamp=Time(sec=sec, nanosec=nsec), frame_id=""))
            yield int(ns), JS(header=header, name=msg_names, position=pos[i], velocity=vel[i], effort=eff[i])

    if kind == "ros1":
        from rosbags.rosbag1 import Writer as Writer1

        with Writer1(path) as w:
            con = w.add_connection(topic, JS.__msgtype__, typestore=ts)
            for ns, m in messages():
                w.write(con, ns, ts.serialize_ros1(m, JS.__msgtype__))
        return path
    from rosbags.rosbag2 import StoragePlugin, Writer

    plugin = StoragePlugin.MCAP if kind == "mcap" else StoragePlugin.SQLITE3
    with Writer(path, version=9, storage_plugin=plugin) as w:
        con = w.add_connection(topic, JS.__msgtype__, typestore=ts)
        for ns, m in messages():
            w.write(con, ns, ts.serialize_cdr(m, JS.__msgtype__))
    return path


def one_way_motion(seed: int = 0, duration: float = 30.0, offset: float = -0.5) -> pd.DataFrame:
    """Continuous motion of the wheel in the positive direction (0.1–1.2 rad/s) with a few short
    dips below zero (about 3 % of the time), and a torque offset ``offset`` [N m]."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(duration / 1e-3)) * 1e-3
    v = 0.6 + 0.5 * np.sin(2 * np.pi * 0.13 * t) + 0.15 * np.sin(2 * np.pi * 0.41 * t + 1.0)
    v -= 0.55 * np.exp(-(((t % 10.0) - 5.0) / 0.25) ** 2)  # a dip to about -0.1 rad/s every 10 s
    return wheel_frame(t, v, rng, offset=offset)


def arm_excitation(robot, duration: float = 120.0, seed: int = 0, f0: float = 0.05, harmonics: int = 6,
                   dt: float = 1e-3, tau_noise: float = 0.05, dq_noise: float = 1e-3) -> pd.DataFrame:
    """A long excitation of every joint of ``robot`` (a real arm's identification log): per
    joint a Fourier series of ``harmonics`` of ``f0`` [Hz] (amplitudes falling as 1/k) over
    60 % of its half range about the range's middle; τ = RNEA + the static-model truth."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(duration / dt)) * dt
    w = 2 * np.pi * f0 * np.arange(1, harmonics + 1)
    k = np.arange(1, harmonics + 1)
    q = np.zeros((t.size, robot.n))
    lower = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    upper = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    for j in range(robot.n):
        x = np.sin(np.outer(t, w)) @ (rng.normal(0, 1, harmonics) / k) + np.cos(np.outer(t, w)) @ (
            rng.normal(0, 1, harmonics) / k)
        x = (x - x.mean()) / np.abs(x - x.mean()).max()
        q[:, j] = 0.5 * (lower[j] + upper[j]) + 0.3 * (upper[j] - lower[j]) * x
    return model_frame(robot, t, q, rng, moving=tuple(robot.joint_names), tau_noise=tau_noise, dq_noise=dq_noise)
