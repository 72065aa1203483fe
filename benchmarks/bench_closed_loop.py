"""Closed-loop real-time factor at the config's rate (4 kHz bundled): simulated plant with its
drive noise + bounded NRIC controller, plate contacts on (target ≥ 15).
Prints figures; asserts nothing.

Workload: the first 12 s of Exp2 with bounded α = 15 (hold, descent onto the plate, sliding
along it, dropping off its edge), i.e. free-space and in-contact ticks. Timed in the same run,
per control tick, each as a factor of a bare ``mj_step``:

- bare ``mj_step`` of the same MuJoCo model (plate included), called from a compiled loop
  (MuJoCo's C function by address; the floor) and from a Python loop;
- the plant's control period alone (:func:`bcfe_tools.plant._kernels.plant_step`) and the
  controller's tick alone (:func:`bcfe_tools.control._kernels.tick_task_rb`), each in a
  compiled loop replaying the recorded commands / measurements;
- the closed loop, compiled (target look-up, controller tick, plant step in one compiled
  loop, nothing recorded) and from Python (``BoundedNric.step`` + ``Plant.step`` per tick);
- the scenario runner ``simulate()`` recording everything the metrics read, with its
  compiled blocks (the default) and with ``loop="python"``; its factor against the compiled
  closed loop is the cost of the recording (TCP pose, plate force, port power).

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
from numba import njit

from bcfe_tools.control import _kernels as ck
from bcfe_tools.plant import _kernels as pk

from bcfe_tools.config import default_config
from bcfe_tools.control import BoundedNric, ConstantBound
from bcfe_tools.plant import Plant, load_profile
from bcfe_tools.robot import load_robot
from bcfe_tools.scenarios.simulate import FF_VELOCITY, make_scene, make_target, simulate, target_grid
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


@njit(cache=True)
def _mj_steps(MJ, steps):
    """``steps`` bare mj_step calls from compiled code (MuJoCo's C function by address)."""
    for _ in range(steps):
        pk._call_c(MJ[pk.MJ_STEP], MJ[pk.MJ_MODEL], MJ[pk.MJ_DATA])


@njit(cache=True)
def _plant_periods(taus, k0, k1, P, F, S, noise, kn, delay, meas, MJ):
    """The plant's control periods k0 … k1 − 1 on the recorded commands (noise rows from kn)."""
    for k in range(k0, k1):
        pk.plant_step(taus[k], P, F, S, noise, kn + k - k0, delay, meas, 0, MJ)


@njit(cache=True)
def _controller_ticks(RB, Pg, Rg, Vg, Ag, ts, qs, dqs, CP, CB, CG, CX):
    """The controller's ticks on the recorded measurements and the grid targets."""
    for k in range(ts.shape[0]):
        ck.tick_task_rb(RB, Pg[k], Rg, Vg[k], Ag[k], ts[k], qs[k], dqs[k], CP, CB, CG, CX)


@njit(cache=True)
def _closed_loop(k0, k1, tick, dtc, RB, Pg, Rg, Vg, Ag, CP, CB, CG, CX, P, F, S, noise, kn, delay, meas, MJ):
    """Ticks k0 … k1 − 1 of the closed loop, compiled, recording nothing → the plant's tick."""
    for k in range(k0, k1):
        ck.tick_task_rb(RB, Pg[k], Rg, Vg[k], Ag[k], tick * dtc, meas[0, 0], meas[0, 1], CP, CB, CG, CX)
        pk.plant_step(CX[ck.X_TAU], P, F, S, noise, kn + k - k0, delay, meas, 0, MJ)
        tick += 1
    return tick


def _noise_blocks(plant, k, steps):
    """(k1, noise row) of the next run of plant steps that fits the plant's noise block."""
    room = plant.noise_room()
    return min(steps, k + room), plant._k_noise


def compiled_closed_loop(plant, ctrl, grid, q0, steps, clock):
    """The closed loop in compiled blocks (no recording) → time [ns]."""
    m = plant.reset(q0)
    ctrl.reset(m.q, m.dq)
    Pg, Rg, Vg, Ag = grid
    from bcfe_tools.control import TaskTarget

    RB, CP, CB, CG, CX = ctrl.compiled_tick(0.0, m.q, m.dq, TaskTarget(Pg[0], Rg, Vg[0], Ag[0]))
    meas = np.empty((1, 4, plant.n))
    meas[0, 0], meas[0, 1], meas[0, 2], meas[0, 3] = m.q, m.dq, m.tau, m.temp
    k, tick, ns = 0, 0, 0
    while k < steps:
        k1, kn = _noise_blocks(plant, k, steps)
        a = plant.compiled_access()
        t0 = clock()
        tick = _closed_loop(k, k1, tick, plant.dt, RB, Pg, Rg, Vg, Ag, CP, CB, CG, CX, a.P, a.F, a.S, a.noise, kn,
                            a.delay, meas, a.MJ)
        ns += clock() - t0
        plant._k_noise = kn + k1 - k
        k = k1
    return ns


def compiled_plant(plant, q0, taus, clock):
    """The plant's periods alone on the recorded commands, compiled → time [ns]."""
    m = plant.reset(q0)
    meas = np.empty((1, 4, plant.n))
    meas[0, 0], meas[0, 1], meas[0, 2], meas[0, 3] = m.q, m.dq, m.tau, m.temp
    steps = len(taus)
    k, ns = 0, 0
    while k < steps:
        k1, kn = _noise_blocks(plant, k, steps)
        a = plant.compiled_access()
        t0 = clock()
        _plant_periods(taus, k, k1, a.P, a.F, a.S, a.noise, kn, a.delay, meas, a.MJ)
        ns += clock() - t0
        plant._k_noise = kn + k1 - k
        k = k1
    return ns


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
    grid = target_grid(sc, dt, steps + 1)
    if plant.compiled_access() is None or ctrl.dynamics != "numba":
        raise SystemExit("this MuJoCo build or controller has no compiled step: nothing compiled to time")
    # warm-up (JIT caches, allocations)
    closed_loop(plant, ctrl, target, sc.q0, 200)
    compiled_closed_loop(plant, ctrl, grid, sc.q0, 200, clock)
    simulate(bounded_run("exp2", 15.0), build_scenario("exp2", robot, duration=0.05), robot, cfg, prof, seed=0)

    def best(f):
        return min(f() for _ in range(args.repeats))

    rec = None
    py_ns = None
    for _ in range(args.repeats):
        ns, contact, taus, meas = closed_loop(plant, ctrl, target, sc.q0, steps, clock)
        if py_ns is None or ns.sum() < py_ns.sum():
            py_ns, rec = ns, (contact, taus, meas)
    contact, taus, meas = rec
    py_loop_us = py_ns.sum() / steps / 1e3
    loop_us = best(lambda: compiled_closed_loop(plant, ctrl, grid, sc.q0, steps, clock)) / steps / 1e3

    # bare mj_step on the same model (plate included), from the same start, compiled and from Python
    d = mujoco.MjData(plant.model)
    MJ = pk.mj_pack(pk.mj_step_address(), plant.model, d, 1)
    _mj_steps(MJ, 10)

    def bare_compiled():
        mujoco.mj_resetData(plant.model, d)
        d.qpos[:] = sc.q0
        t0 = clock()
        _mj_steps(MJ, steps)
        return clock() - t0

    def bare_python():
        mujoco.mj_resetData(plant.model, d)
        d.qpos[:] = sc.q0
        model, step = plant.model, mujoco.mj_step
        t0 = clock()
        for _ in range(steps):
            step(model, d)
        return clock() - t0

    mj_us = best(bare_compiled) / steps / 1e3
    mj_py_us = best(bare_python) / steps / 1e3

    # the plant alone (recorded commands) and the controller alone (recorded measurements), compiled
    taus = np.ascontiguousarray(taus)
    compiled_plant(plant, sc.q0, taus[:10], clock)  # warm-up
    plant_us = best(lambda: compiled_plant(plant, sc.q0, taus, clock)) / steps / 1e3
    ts, qs, dqs = (np.ascontiguousarray(x) for x in meas)
    Pg, Rg, Vg, Ag = grid

    def controller_alone(upto=steps):
        ctrl.reset(qs[0], dqs[0])
        RB, CP, CB, CG, CX = ctrl.compiled_tick(ts[0], qs[0], dqs[0], make_target(sc, dt, steps + 1)(0.0))
        t0 = clock()
        _controller_ticks(RB, Pg, Rg, Vg, Ag, ts[:upto], qs[:upto], dqs[:upto], CP, CB, CG, CX)
        return clock() - t0

    controller_alone(10)  # warm-up
    ctrl_us = best(controller_alone) / steps / 1e3

    # the scenario runner itself (closed loop + target + recording every signal), both loops
    def runner(loop):
        tr = simulate(bounded_run("exp2", 15.0), sc, robot, cfg, prof, seed=0, loop=loop)
        return (tr.cpu_time_s if args.clock == "cpu" else tr.wall_time_s) * 1e9

    runner_us = best(lambda: runner("compiled")) / len(sc_ticks(sc, dt)) / 1e3
    runner_py_us = best(lambda: runner("python")) / len(sc_ticks(sc, dt)) / 1e3

    print(f"closed loop, Exp2 first {args.seconds:g} s, bounded alpha=15, {cfg.control_rate_hz:g} Hz "
          f"(plant step {prof.dt * 1e3:g} ms, drive noise on), best of {args.repeats}, {args.clock} clock:")
    print(f"  ticks: {steps} ({contact.sum()} with contacts)")
    print(f"  {'per control tick':44s} {'us':>7s} {'x mj_step':>10s} {'x closed loop':>14s}")

    def row(name, us, vs_loop=True):
        print(f"  {name:44s} {us:7.2f} {us / mj_us:10.2f} " + (f"{us / loop_us:14.2f}" if vs_loop else ""))

    row("bare mj_step (compiled loop)", mj_us)
    row("bare mj_step (Python loop)", mj_py_us)
    row("plant period alone (compiled)", plant_us, False)
    row("controller tick alone (compiled)", ctrl_us, False)
    row("closed loop (compiled, no recording)", loop_us)
    row("closed loop (Python: ctrl.step + plant.step)", py_loop_us)
    row("scenario runner simulate() (compiled blocks)", runner_us)
    row("scenario runner simulate(loop='python')", runner_py_us)
    print(f"  real-time factor: closed loop {dt * 1e6 / loop_us:.1f}, scenario runner {dt * 1e6 / runner_us:.1f}, "
          f"runner's Python loop {dt * 1e6 / runner_py_us:.1f}")
    print(f"  Python closed loop in contact {np.median(py_ns[contact]) / 1e3 if contact.any() else float('nan'):.1f}, "
          f"free {np.median(py_ns[~contact]) / 1e3:.1f} us (medians)")
    print("load average (1, 5, 15 min) at the end: {:.2f} {:.2f} {:.2f} on {} CPUs".format(*os.getloadavg(), os.cpu_count()))


def sc_ticks(sc, dt):
    """The scenario runner's tick times for ``sc`` (its ``duration`` / dt + 1 ticks)."""
    return np.arange(int(round(sc.duration / dt)) + 1)


if __name__ == "__main__":
    main()
