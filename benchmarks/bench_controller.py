"""Controller tick benchmark: task-space bounded NRIC tick on the 6-DOF Indy7.

Prints the median tick [µs] of the default controller (rigid-body terms in numba, inside the
tick's compiled call), the median of the pinocchio calls that give the same terms (what the
tick made before, and still makes with ``dynamics='pinocchio'``), timed alone in the same run
on the same states, and their ratio (target: ≤ 2); and the pinocchio-path tick for
reference. Blocks of the three are interleaved so load from other processes hits all alike.

    python benchmarks/bench_controller.py [--blocks 30] [--ticks 2000] [--space task|joint] [--run bounded-fitted]
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np
import pinocchio as pin

from bcfe_tools.config import default_config
from bcfe_tools.control import BoundedNric, ConstantBound, FittedBound, JointTarget, NoBound, TaskTarget, ZeroBound
from bcfe_tools.dynamics import RigidBody
from bcfe_tools.robot import load_robot

LWA = pin.LOCAL_WORLD_ALIGNED
RUNS = {"none": {"compensate": False}, "ff": {"bound": ZeroBound()}, "bounded-a15": {"bound": ConstantBound(15.0)},
        "bounded-fitted": {"bound": FittedBound()}, "nric": {"bound": NoBound()}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--blocks", type=int, default=30)
    ap.add_argument("--ticks", type=int, default=2000)
    ap.add_argument("--space", default="task", choices=("task", "joint"))
    ap.add_argument("--run", default="bounded-fitted", choices=tuple(RUNS),
                    help="controller bound and compensate flag (default: the config's fitted f)")
    args = ap.parse_args()

    robot, cfg = load_robot("indy7"), default_config("indy7")
    ctrl = BoundedNric(robot, cfg, **RUNS[args.run], space=args.space, dt=1e-3)
    ref = BoundedNric(robot, cfg, **RUNS[args.run], space=args.space, dt=1e-3, dynamics="pinocchio")
    body = RigidBody(robot)
    q0 = np.array([0.0, -0.5, 1.5, 0.0, 1.0, 0.0])
    p0, R0 = body.tcp_pose(q0)
    T = args.ticks
    t = np.arange(T) * 1e-3
    w = 2 * np.pi * 0.5
    # measured states: a small oscillation about q0; targets: TCP moving along x
    qs = q0 + 0.02 * np.sin(w * t)[:, None] * np.linspace(1, 0.5, 6)
    dqs = 0.02 * w * np.cos(w * t)[:, None] * np.linspace(1, 0.5, 6)
    if args.space == "task":
        targets = [TaskTarget(p0 + np.array([0.02 * np.sin(w * tk), 0, 0]), R0,
                              np.array([0.02 * w * np.cos(w * tk), 0, 0, 0, 0, 0]), None) for tk in t]
    else:
        targets = [JointTarget(qs[k] + 0.01, dqs[k], None) for k in range(T)]

    m, d, fid = ctrl._model, ctrl._data, ctrl._fid  # the controller's own pinocchio model/data
    qn, dqn, z = ctrl._qn, ctrl._dqn, np.zeros(6)
    task = args.space == "task"

    def pin_calls(k: int) -> None:  # exactly the calls the pinocchio path of BoundedNric._call makes
        if task:
            pin.forwardKinematics(m, d, qn, dqn, z)
            pin.updateFramePlacement(m, d, fid)
            pin.computeJointJacobians(m, d)
            pin.getFrameJacobian(m, d, fid, LWA)
            pin.getFrameClassicalAcceleration(m, d, fid, LWA).vector
        pin.crba(m, d, qn)
        pin.nonLinearEffects(m, d, qn, dqn)

    def ticks_us(c) -> float:  # one block of T ticks of controller c [µs per tick]
        c.reset(qs[0], dqs[0])
        step = c.step
        t0 = time.perf_counter()
        for k in range(T):
            step(t[k], qs[k], dqs[k], targets[k])
        return (time.perf_counter() - t0) / T * 1e6

    tick_us, pin_us, ref_us = [], [], []
    for _ in range(args.blocks):
        ref_us.append(ticks_us(ref))
        tick_us.append(ticks_us(ctrl))
        t0 = time.perf_counter()
        for k in range(T):
            pin_calls(k)
        pin_us.append((time.perf_counter() - t0) / T * 1e6)
    assert not ctrl.fault and not ref.fault
    assert ctrl.dynamics == "numba" and ref.dynamics == "pinocchio"
    tk, pc, rf = float(np.median(tick_us)), float(np.median(pin_us)), float(np.median(ref_us))
    print(f"space={args.space} run={args.run} blocks={args.blocks} x {T} ticks")
    print(f"median tick (numba rigid-body terms) : {tk:7.2f} us  (IQR {np.percentile(tick_us, 25):.2f}-{np.percentile(tick_us, 75):.2f})")
    print(f"median pinocchio calls of those terms: {pc:7.2f} us  (IQR {np.percentile(pin_us, 25):.2f}-{np.percentile(pin_us, 75):.2f})")
    print(f"median tick, dynamics='pinocchio'    : {rf:7.2f} us  (IQR {np.percentile(ref_us, 25):.2f}-{np.percentile(ref_us, 75):.2f})")
    print(f"ratio tick / pinocchio calls: {tk / pc:5.2f}  (target for the task-space tick: <= 2; "
          f"the pinocchio-path tick: {rf / pc:.2f})")
    print(f"max rate at this tick: {1e6 / tk / 1e3:6.1f} kHz")
    print("load average (1, 5, 15 min) at the end: {:.2f} {:.2f} {:.2f} on {} CPUs".format(*os.getloadavg(), os.cpu_count()))


if __name__ == "__main__":
    main()
