"""Closed-loop real-time factor at the config's rate (4 kHz bundled): simulated plant with its
drive noise + bounded NRIC controller, plate contacts on (target ≥ 15).
Prints figures; asserts nothing.

Workload: the first 12 s of Exp2 with bounded α = 15 (hold, descent onto the plate, sliding
along it, dropping off its edge), i.e. free-space and in-contact ticks. Baselines timed in
the same run: a bare ``mj_step`` of the same MuJoCo model (plate included), ``Plant.step``
alone (replaying the recorded commands) and ``BoundedNric.step`` alone (replaying the
recorded measurements).

    python benchmarks/bench_closed_loop.py [--seconds 12] [--repeats 3] [--clock wall|cpu]

``--clock cpu`` times everything with this thread's CPU time instead of the wall clock: on a
machine shared with other jobs it leaves out the time the OS gave to them (cache and core
sharing still count), so it tracks what an idle machine's wall clock would show.
"""
from __future__ import annotations

import argparse
import os
import time

import mujoco
import numpy as np

from bcfe_tools.config import default_config
from bcfe_tools.control import BoundedNric, ConstantBound
from bcfe_tools.plant import Plant, load_profile
from bcfe_tools.robot import load_robot
from bcfe_tools.scenarios.simulate import FF_VELOCITY, make_scene, make_target, simulate
from bcfe_tools.scenarios import build_scenario
from bcfe_tools.scenarios.trace import bounded_run


def closed_loop(plant, ctrl, target, q0, steps, clock=time.perf_counter_ns):
    """One closed-loop pass; per-tick wall time [ns] (steps,), contact flag, commands (steps, n)
    and measurements (t (steps,), q, dq (steps, n)). The record is copied into preallocated
    arrays outside the timed part, so the loop keeps no per-tick objects alive (as the
    scenario runner; a growing heap of them would cost the garbage collector more)."""
    n = plant.n
    ns = np.empty(steps, dtype=np.int64)
    contact = np.zeros(steps, dtype=bool)
    taus, ts, qs, dqs = np.empty((steps, n)), np.empty(steps), np.empty((steps, n)), np.empty((steps, n))
    m = plant.reset(q0)
    ctrl.reset(m.q, m.dq)
    for k in range(steps):
        t0 = clock()
        tau = ctrl.step(m.t, m.q, m.dq, target(m.t))
        m_next = plant.step(tau)
        ns[k] = clock() - t0
        contact[k] = plant.data.ncon > 0
        taus[k], ts[k], qs[k], dqs[k] = tau, m.t, m.q, m.dq
        m = m_next
    return ns, contact, taus, (ts, qs, dqs)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=12.0)  # the plate contact starts at ~7 s at the default speed
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--clock", default="wall", choices=("wall", "cpu"),
                    help="wall: perf_counter; cpu: this thread's CPU time (a machine shared with other jobs)")
    args = ap.parse_args()
    clock = time.perf_counter_ns if args.clock == "wall" else time.thread_time_ns
    robot, cfg, prof = load_robot("indy7"), default_config("indy7"), load_profile("indy7_default")
    sc = build_scenario("exp2", robot, duration=args.seconds)
    dt = 1.0 / cfg.control_rate_hz
    steps = int(round(args.seconds / dt))
    plant = Plant(robot, prof, seed=0, scene=make_scene(sc, ideal=False), rate_hz=cfg.control_rate_hz)
    ctrl = BoundedNric(robot, cfg, bound=ConstantBound(15.0), space="task", dt=dt, ff_velocity=FF_VELOCITY)
    target = make_target(sc, dt, steps + 1)
    closed_loop(plant, ctrl, target, sc.q0, 200)  # warm-up (JIT caches, allocations)

    best = None
    for _ in range(args.repeats):
        ns, contact, taus, meas = closed_loop(plant, ctrl, target, sc.q0, steps, clock)
        if best is None or ns.sum() < best[0].sum():
            best = (ns, contact, taus, meas)
    ns, contact, taus, meas = best
    loop_us = ns.sum() / steps / 1e3

    # baseline 1: bare mj_step on the same model (plate included), from the same start
    d = mujoco.MjData(plant.model)
    d.qpos[:] = sc.q0
    t0 = clock()
    for k in range(steps):
        mujoco.mj_step(plant.model, d)
    mj_us = (clock() - t0) / steps / 1e3

    # baseline 2: the plant alone, replaying the recorded commands
    plant.reset(sc.q0)
    commands = list(taus)
    t0 = clock()
    for tau in commands:
        plant.step(tau)
    plant_us = (clock() - t0) / steps / 1e3

    # baseline 3: the controller alone, replaying the recorded measurements and targets
    ts, qs, dqs = meas
    tg = [target(tk) for tk in ts]
    rows = list(zip(ts.tolist(), list(qs), list(dqs), tg))
    ctrl.reset(qs[0], dqs[0])
    t0 = clock()
    for tk, q, dq, g in rows:
        ctrl.step(tk, q, dq, g)
    ctrl_us = (clock() - t0) / steps / 1e3

    # the scenario runner itself (closed loop + target + recording every signal)
    t0 = clock()
    tr = simulate(bounded_run("exp2", 15.0), sc, robot, cfg, prof, seed=0)
    runner_s = (clock() - t0) / 1e9 if args.clock == "cpu" else tr.wall_time_s  # cpu: with its set-up

    print(f"closed loop, Exp2 first {args.seconds:g} s, bounded alpha=15, {cfg.control_rate_hz:g} Hz "
          f"(plant step {prof.dt * 1e3:g} ms, drive noise on), best of {args.repeats}, {args.clock} clock:")
    print(f"  ticks: {steps} ({contact.sum()} with contacts)")
    print(f"  closed-loop tick        {loop_us:8.1f} us  (median {np.median(ns) / 1e3:.1f}, "
          f"in contact {np.median(ns[contact]) / 1e3 if contact.any() else float('nan'):.1f}, "
          f"free {np.median(ns[~contact]) / 1e3:.1f} us)")
    print(f"  real-time factor        {1e3 * dt * 1e3 / loop_us:8.1f}   (target >= 15)")
    print(f"  scenario runner (simulate(), recording) real-time factor {args.seconds / runner_s:6.1f}"
          + ("  (cpu clock: its set-up included)" if args.clock == "cpu" else ""))
    print("baselines in the same run:")
    print(f"  bare mj_step            {mj_us:8.1f} us  (closed loop = {loop_us / mj_us:.1f} x)")
    print(f"  Plant.step alone        {plant_us:8.1f} us")
    print(f"  BoundedNric.step alone  {ctrl_us:8.1f} us  (replayed measurements and targets)")
    print(f"  rest (target look-up, loop) {loop_us - plant_us - ctrl_us:4.1f} us")
    print("load average (1, 5, 15 min) at the end: {:.2f} {:.2f} {:.2f} on {} CPUs".format(*os.getloadavg(), os.cpu_count()))


if __name__ == "__main__":
    main()
