"""A short demonstration run of the plant: gravity-compensated joint PD tracking a slow sine.

    τ = g(q_meas) + Kp (q_ref − q_meas) + Kv (q̇_ref − q̇_meas),   q_ref = q0 + A sin(2π f t)

The controller sees only the measurements (g from pinocchio); the run records them next to
the ground-truth friction, so the demo shows what the plant does and what a controller reads.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bcfe_tools.plant.plant import Plant
from bcfe_tools.plant.scene import Push, Scene

Q0_INDY7 = np.array([0.0, -0.5, -1.5, 0.0, -1.1416, 0.0])  # [rad] arm bent, tool down


@dataclass(frozen=True)
class DemoRun:
    """Time series of a demo run, arrays (T, n) in model order unless noted.

    t [s] (T,); q_ref, q, dq [rad, rad/s] measured; tau [N m] measured; temp [°C];
    friction [N m] ground truth; wall_s: wall-clock time of the loop [s].
    """

    joint_names: tuple[str, ...]
    t: np.ndarray
    q_ref: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    temp: np.ndarray
    friction: np.ndarray
    wall_s: float

    @property
    def rms_error(self) -> np.ndarray:
        """RMS tracking error per joint [rad], shape (n,)."""
        return np.sqrt(np.mean((self.q_ref - self.q) ** 2, axis=0))

    @property
    def real_time_factor(self) -> float:
        """Simulated time / wall-clock time of the loop (controller included)."""
        return float(self.t[-1] / self.wall_s) if self.wall_s > 0 else float("inf")


def run_demo(robot, profile, seconds: float = 3.0, seed: int = 0, ideal: bool = False,
             push_force: float = 0.0) -> DemoRun:
    """Run the plant for ``seconds`` [s] under the PD above; an optional downward push of
    ``push_force`` [N] at the TCP during the second half."""
    from bcfe_tools.dynamics import RigidBody

    n = robot.n
    amp = np.full(n, 0.2)                 # [rad]
    # start where the ±amp sine stays 0.1 rad inside every joint range (the Panda's joint4
    # range is [-3.07, -0.07] rad: q = 0 clipped would sit on its limit)
    q0 = Q0_INDY7 if robot.name == "indy7" else np.zeros(n)
    q0 = np.clip(q0, robot.lower + amp + 0.1, robot.upper - amp - 0.1)
    scene = Scene()
    if push_force > 0:
        scene = Scene(push=Push(t_start=seconds / 2, duration=seconds / 2, force=[0, 0, -push_force],
                                ramp=min(0.1, seconds / 8)))
    plant = Plant(robot, profile, seed=seed, scene=scene, ideal=ideal)
    rb = RigidBody(robot)
    eff = np.where(np.isfinite(robot.effort_limit), robot.effort_limit, 100.0)
    kp = 2.0 * eff                        # [N m/rad]: full effort at 0.5 rad error
    kv = 0.2 * eff                        # [N m s/rad]
    freq = 0.5                            # [Hz]
    steps = max(1, int(round(seconds / plant.dt)))
    t = np.empty(steps)
    rec = {k: np.empty((steps, n)) for k in ("q_ref", "q", "dq", "tau", "temp", "friction")}
    m = plant.reset(q0)
    w = 2 * np.pi * freq
    start = time.perf_counter()
    for k in range(steps):
        q_ref = q0 + amp * np.sin(w * m.t)
        dq_ref = amp * w * np.cos(w * m.t)
        tau = rb.gravity(m.q) + kp * (q_ref - m.q) + kv * (dq_ref - m.dq)
        m = plant.step(tau)
        t[k] = m.t
        rec["q_ref"][k] = q0 + amp * np.sin(w * m.t)
        rec["q"][k], rec["dq"][k], rec["tau"][k], rec["temp"][k] = m.q, m.dq, m.tau, m.temp
        rec["friction"][k] = plant.friction_torque
    wall = time.perf_counter() - start
    return DemoRun(joint_names=robot.joint_names, t=t, wall_s=wall, **rec)


def plot_demo(run: DemoRun, path: Path) -> None:
    """Write a figure of tracking, friction and measured torque per joint to ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(run.joint_names)
    fig, ax = plt.subplots(3, n, figsize=(3.0 * n, 7.5), squeeze=False)
    for j, name in enumerate(run.joint_names):
        ax[0, j].plot(run.t, run.q_ref[:, j], "k--", lw=1, label="reference")
        ax[0, j].plot(run.t, run.q[:, j], lw=1, label="measured")
        ax[0, j].set_title(name)
        ax[1, j].plot(run.dq[:, j], run.friction[:, j], lw=0.8)
        ax[1, j].set_xlabel("measured dq [rad/s]")
        ax[2, j].plot(run.t, run.tau[:, j], lw=0.6)
        ax[2, j].set_xlabel("t [s]")
    ax[0, 0].set_ylabel("q [rad]")
    ax[0, 0].legend(fontsize=7)
    ax[1, 0].set_ylabel("true friction [N m]")
    ax[2, 0].set_ylabel("measured tau [N m]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
