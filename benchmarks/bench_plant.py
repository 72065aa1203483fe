"""Benchmark: one plant step (mj_step + friction + sensors) against a bare mj_step.

Both run the bundled Indy7 at the profile's step (0.25 ms, 4 kHz) in the same run, held at the same pose by a constant
gravity-compensating torque (no contacts). Prints median µs per step over repeated blocks
and the ratio plant / bare (target: ≤ 3). Also prints the parts of the plant step.

    python benchmarks/bench_plant.py [--steps 20000] [--repeats 7]
"""
from __future__ import annotations

import argparse
import statistics
import time

import mujoco
import numpy as np

from bcfe_tools.dynamics import RigidBody
from bcfe_tools.plant import Plant, load_profile
from bcfe_tools.plant import _kernels as kern
from bcfe_tools.robot import load_robot

Q0 = np.array([0.0, -0.5, -1.5, 0.0, -1.1416, 0.0])  # [rad] tool pointing down


def _median_us(fn, steps: int, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(steps)
        times.append((time.perf_counter() - t0) / steps * 1e6)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000, help="steps per timed block")
    ap.add_argument("--repeats", type=int, default=7, help="timed blocks (median reported)")
    ap.add_argument("--profile", default="indy7_default", help="plant profile")
    args = ap.parse_args()

    robot = load_robot("indy7")
    tau = RigidBody(robot).gravity(Q0)                       # [N m]
    plant = Plant(robot, load_profile(args.profile), seed=0)
    ideal = Plant(robot, load_profile(args.profile), seed=0, ideal=True)
    model = robot.mujoco_model()
    data = mujoco.MjData(model)

    def bare(steps):
        data.qpos[:] = Q0
        data.qvel[:] = 0.0
        data.qfrc_applied[:] = tau
        for _ in range(steps):
            mujoco.mj_step(model, data)

    def real(steps, p=plant):
        p.reset(Q0)
        step = p.step
        for _ in range(steps):
            step(tau)

    def ideal_run(steps):
        real(steps, ideal)

    S, P, F = plant._S, plant._P, plant._F
    noise, out, delay = np.zeros((1, kern.NN, plant.n)), np.empty((4, plant.n)), plant._delay

    def kernels_only(steps):
        plant.reset(Q0)
        for _ in range(steps):
            kern.friction_pre(tau, P, F, S, plant._qpos, plant._qvel, plant._qfrc, plant._damp, noise, 0)
            kern.friction_post(P, F, S, plant._qpos, plant._qvel, plant._qacc, noise, 0, delay, True, out)

    real(100)
    ideal_run(100)
    bare(100)
    kernels_only(100)  # compile / warm up
    # interleave so that both see the same machine load
    res = {"bare": [], "plant": [], "ideal": [], "kernels": []}
    for _ in range(args.repeats):
        res["bare"].append(_median_us(bare, args.steps, 1))
        res["plant"].append(_median_us(real, args.steps, 1))
        res["ideal"].append(_median_us(ideal_run, args.steps, 1))
        res["kernels"].append(_median_us(kernels_only, args.steps, 1))
    med = {k: statistics.median(v) for k, v in res.items()}
    print(f"profile {args.profile}, {args.steps} steps x {args.repeats} blocks, dt = {plant.dt * 1e3:g} ms")
    print(f"bare mj_step                  median {med['bare']:7.2f} us")
    print(f"plant step (real)             median {med['plant']:7.2f} us   ratio {med['plant'] / med['bare']:.2f}")
    print(f"plant step (ideal=True)       median {med['ideal']:7.2f} us   ratio {med['ideal'] / med['bare']:.2f}")
    print(f"  of which the two kernels    median {med['kernels']:7.2f} us")
    rtf = 1e3 * plant.dt * 1e3 / med["plant"]
    print(f"plant-only real-time factor at {1 / plant.dt:g} Hz: {rtf:.0f}")


if __name__ == "__main__":
    main()
