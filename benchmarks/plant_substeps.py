"""The plant-step accuracy figures of docs/plant.md at the profiles' own step (0.25 ms):

1. open-loop stick-slip: every joint of the default and alt profiles under a ±1.5 Fs square
   wave (period 1.26 s, 1.5 s, gravity compensated) at 1 and 4 substeps against 16 substeps
   per plant step: max position difference [% of the motion's range] and friction RMS
   difference [% of Fs];
2. a slow PID velocity loop (0.02 rad/s, on the measured signals) on alt joint4 and default
   joint5 at 1 and 8 substeps: the true-velocity ripple std/v [%] (a numerical limit cycle
   would show at 1 substep only).

    python benchmarks/plant_substeps.py [--rate 4000]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from bcfe_tools.dynamics import RigidBody
from bcfe_tools.plant import Plant, load_profile
from bcfe_tools.robot import load_robot

Q0 = np.array([0.0, -0.5, -1.5, 0.0, -1.1416, 0.0])  # [rad] tool pointing down (tests/test_plant_physics.py)


def stick_slip(robot, rb, profile, j: int, substeps: int, rate: float, seconds: float = 1.5):
    plant = Plant(robot, profile.replace(substeps=substeps), seed=0, rate_hz=rate)
    plant.reset(Q0)
    jt = profile.joints[robot.joint_names[j]]
    n = int(seconds * rate)
    q, f = np.empty(n), np.empty(n)
    extra = np.zeros(robot.n)
    for k in range(n):
        extra[j] = 1.5 * jt.Fs * np.sign(np.sin(5.0 * k / rate))
        plant.step(rb.gravity(plant.true_q) + extra)
        q[k], f[k] = plant.true_q[j], plant.friction_torque[j]
    return q, f, jt.Fs


def velocity_loop(robot, rb, profile, j: int, substeps: int, rate: float, v: float = 0.02, seconds: float = 3.0):
    plant = Plant(robot, profile.replace(substeps=substeps), seed=0, rate_hz=rate)
    m = plant.reset(Q0)
    J = rb.mass_matrix(Q0).diagonal()
    kp, kd, ki = 3 * J * 80.0 ** 2, 3 * np.maximum(J, 0.5) * 80.0, J[j] * 80.0 ** 3
    ticks = int(seconds * rate)
    integ, vel = 0.0, np.empty(ticks)
    for k in range(ticks):
        q_ref = Q0.copy()
        q_ref[j] += v * k * plant.dt
        e, de = q_ref - m.q, -m.dq
        de[j] += v
        integ += ki * e[j] * plant.dt
        tau = rb.gravity(m.q) + kp * e + kd * de
        tau[j] += integ
        m = plant.step(tau)
        vel[k] = plant.true_dq[j]
    return 100 * np.std(vel[ticks // 2:]) / v


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rate", type=float, default=4000.0, help="control rate [Hz] (a divisor of the plant's step rate)")
    args = ap.parse_args()
    robot = load_robot("indy7")
    rb = RigidBody(robot)
    t0 = time.perf_counter()
    print(f"1. stick-slip, ±1.5 Fs square wave, control {args.rate:g} Hz; against 16 substeps per plant step")
    print("| profile | joint | pos diff 1 sub [% range] | friction RMS 1 sub [% Fs] | pos diff 4 sub | friction RMS 4 sub |")
    print("|---|---|---|---|---|---|")
    for name in ("indy7_default", "indy7_alt"):
        prof = load_profile(name)
        for j in range(robot.n):
            q16, f16, fs = stick_slip(robot, rb, prof, j, 16, args.rate)
            cells = []
            for sub in (1, 4):
                q, f, _ = stick_slip(robot, rb, prof, j, sub, args.rate)
                cells += [100 * np.abs(q - q16).max() / np.ptp(q16), 100 * np.sqrt(np.mean((f - f16) ** 2)) / fs]
            print(f"| {name} | {robot.joint_names[j]} | " + " | ".join(f"{c:.2f}" for c in cells) + " |", flush=True)
    print(f"\n2. PID velocity loop at 0.02 rad/s, control {args.rate:g} Hz: true-velocity ripple std/v [%]")
    for name, j in (("indy7_alt", 4), ("indy7_default", 5)):
        prof = load_profile(name)
        r1, r8 = (velocity_loop(robot, rb, prof, j, sub, args.rate) for sub in (1, 8))
        print(f"{name} {robot.joint_names[j]}: 1 substep {r1:.2f} %, 8 substeps {r8:.2f} %", flush=True)
    print(f"wall {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
