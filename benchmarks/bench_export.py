"""Tick time of the exported C library against the numba tick, measured in the same run.

Builds a C program (the packaged bcfe_controller.c and a driver, -std=c99 -O2, the system C
compiler) that runs N ticks (default 10⁶) of the 6-joint task-space controller of the bundled
Indy7 (its default config as `bcfe export --config indy7` packs it: fitted bound, feed-forward
at the nominal velocity) on a small oscillation about a working pose, timing every tick with
clock_gettime(CLOCK_MONOTONIC), and prints the median, p99, p99.99 and max tick:
  - ``model``: bcfe_ctrl_step_task_model, the rigid-body terms computed by the library
    (the complete tick);
  - ``passed-in``: bcfe_ctrl_step_task alone, the terms computed before the timer starts
    (what a caller with its own dynamics library pays for the controller itself).
Then the numba tick in this Python process: ``BoundedNric.step`` per call (what a Python RT
loop pays), over ``--numba-ticks`` ticks on the same kind of sequence. Targets for the C
tick (a 4 kHz loop has 250 µs): median ≤ 2 µs, p99.99 ≤ 10 µs. Other processes on the
machine show up in the tail; the load average is printed at the end.

    python benchmarks/bench_export.py [--robot indy7] [--ticks 1000000] [--numba-ticks 100000] [--rt]
                                      [--instructions 20000]
"""
from __future__ import annotations

import argparse
import os
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from bcfe_tools.config import default_config
from bcfe_tools.control import BoundedNric, TaskTarget
from bcfe_tools.dynamics import RigidBody
from bcfe_tools.export.block import pack_block
from bcfe_tools.export.build import STRICT_FLAGS, find_compiler, run, source_dir
from bcfe_tools.robot import load_robot

Q0 = (0.0, -0.5, 1.5, 0.0, 1.0, 0.0)  # [rad] a working pose of the Indy7
DRIVER = r"""
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <sched.h>
#include <sys/mman.h>
#include "bcfe_controller.h"

static double now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}
static int cmp(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}
static void report(const char *what, double *ns, long n) {
    long slow = 0, i;
    for (i = 0; i < n; ++i) slow += ns[i] > 20e3;
    qsort(ns, (size_t)n, sizeof(double), cmp);
    printf("%-10s median %7.3f us   p99 %7.3f us   p99.99 %7.3f us   max %8.3f us\n", what, ns[n / 2] * 1e-3,
           ns[(long)(0.99 * (double)n)] * 1e-3, ns[(long)(0.9999 * (double)n)] * 1e-3, ns[n - 1] * 1e-3);
    printf("%-10s ticks above 20 us: %ld of %ld\n", "", slow, n);
}
static bcfe_params P;
static bcfe_ctrl C;
static bcfe_rigid RB;
static bcfe_rigid_work W[BCFE_MAX_JOINTS];

int main(int argc, char **argv) {
    static double block[4096];
    double q0[BCFE_MAX_JOINTS], q[BCFE_MAX_JOINTS], dq[BCFE_MAX_JOINTS], tau[BCFE_MAX_JOINTS];
    double zero[BCFE_MAX_JOINTS] = {0};
    double *ns, t, w = 2.0 * 3.14159265358979323846 * 0.5, dt, sum = 0.0, t0, overhead;
    bcfe_task_target g;
    long n, k;
    int j, e, code;
    size_t len;
    FILE *f;
    if (argc < 5) return 2;
    if (strcmp(argv[3], "rt") == 0) {
        struct sched_param sp;
        sp.sched_priority = 80;
        if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0 || mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
            printf("could not get SCHED_FIFO + mlockall (needs CAP_SYS_NICE / root)\n");
            return 7;
        }
        printf("running SCHED_FIFO priority 80, memory locked\n");
    }
    f = fopen(argv[1], "rb");
    if (f == NULL) return 2;
    len = fread(block, sizeof(double), 4096, f);
    fclose(f);
    n = atol(argv[2]);
    if (bcfe_params_load(&P, block, len, NULL) != BCFE_OK || bcfe_ctrl_init(&C, &P) != BCFE_OK) return 3;
    dt = P.dt;
    if (argc != 4 + P.n) return 2;
    for (j = 0; j < P.n; ++j) q0[j] = atof(argv[4 + j]);
    ns = malloc((size_t)n * sizeof(double));
    if (ns == NULL) return 4;
    bcfe_rigid_terms(&P, q0, zero, 1, &RB, W);
    for (j = 0; j < 3; ++j) g.p[j] = RB.p[j];
    for (j = 0; j < 9; ++j) g.R[j] = RB.R[j];
    for (j = 0; j < 6; ++j) { g.v[j] = 0.0; g.a[j] = 0.0; }
    t0 = now_ns();
    for (k = 0; k < 1000; ++k) ns[0] = now_ns();
    overhead = (now_ns() - t0) / 1000.0;
    for (e = 0; e < 2; ++e) {
        if (bcfe_ctrl_reset(&C, q0, zero) != BCFE_OK) return 5;
        for (k = 0; k < n; ++k) {
            t = (double)k * dt;
            for (j = 0; j < P.n; ++j) {
                double s = 0.02 * (1.0 - 0.1 * j);
                q[j] = q0[j] + s * sin(w * t);
                dq[j] = s * w * cos(w * t);
            }
            g.p[0] = RB.p[0] + 0.02 * sin(w * t);
            g.v[0] = 0.02 * w * cos(w * t);
            if (e == 0) {
                t0 = now_ns();
                code = bcfe_ctrl_step_task_model(&C, t, q, dq, &g, tau);
                ns[k] = now_ns() - t0;
            } else {
                const double *qs, *vs;
                bcfe_rigid rb;
                bcfe_ctrl_dynamics_state(&C, q, dq, &qs, &vs);
                bcfe_rigid_terms(&P, qs, vs, 1, &rb, W);
                t0 = now_ns();
                code = bcfe_ctrl_step_task(&C, &rb, t, q, dq, &g, tau);
                ns[k] = now_ns() - t0;
            }
            if (code != BCFE_OK) { printf("fault %d at tick %ld: %s\n", code, k, bcfe_strerror(code)); return 6; }
            sum += tau[0];
        }
        report(e == 0 ? "model" : "passed-in", ns, n);
    }
    printf("timer overhead (one clock_gettime pair) %.3f us, included above; checksum %.6g\n", overhead * 1e-3, sum);
    free(ns);
    return 0;
}
"""


def start_pose(robot) -> np.ndarray:
    """The pose the sequence oscillates about [rad]: Q0 on the Indy7, else Exp1's start."""
    if robot.name == "indy7":
        return np.array(Q0)
    from bcfe_tools.scenarios.registry import build_scenario

    return build_scenario("exp1", robot).q0


def numba_ticks(robot, cfg, n: int) -> np.ndarray:
    """Per-call time [ns] of BoundedNric.step on the same sequence, in this process."""
    ctrl = BoundedNric(robot, cfg, ff_velocity="nominal")
    q0 = start_pose(robot)
    p0, R0 = RigidBody(robot).tcp_pose(q0)
    R0 = np.ascontiguousarray(R0)
    w, dt = 2 * np.pi * 0.5, ctrl.dt
    s = 0.02 * (1.0 - 0.1 * np.arange(robot.n))
    ctrl.reset(q0, np.zeros(robot.n))
    out = np.empty(n)
    step, clock = ctrl.step, time.perf_counter_ns
    v, p = np.zeros(6), p0.copy()
    for k in range(n):
        t = k * dt
        q, dq = q0 + s * np.sin(w * t), s * w * np.cos(w * t)
        p[0] = p0[0] + 0.02 * np.sin(w * t)
        v[0] = 0.02 * w * np.cos(w * t)
        tgt = TaskTarget(p, R0, v, None)
        t0 = clock()
        step(t, q, dq, tgt)
        out[k] = clock() - t0
    assert not ctrl.fault, ctrl.fault_reason
    return out


def instructions(cmd: list[str], ticks: int) -> dict[str, float]:
    """Instructions per tick of each entry point under valgrind's callgrind (None without valgrind)."""
    import re
    import shutil

    if shutil.which("valgrind") is None:
        return {}
    out = {}
    for what, fn in (("model", "bcfe_ctrl_step_task_model"), ("passed-in", "bcfe_ctrl_step_task")):
        res = subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null",
                              f"--toggle-collect={fn}", *cmd[:2], str(ticks), *cmd[3:]], capture_output=True,
                             text=True, check=False)
        m = re.search(r"Collected : (\d+)", res.stderr)
        if m:
            out[what] = int(m.group(1)) / ticks
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="indy7", choices=("indy7", "ur5", "panda"),
                    help="a bundled robot with its default config (the Panda: 7 joints, null-space task)")
    ap.add_argument("--ticks", type=int, default=1_000_000)
    ap.add_argument("--numba-ticks", type=int, default=100_000)
    ap.add_argument("--rt", action="store_true", help="run the C program SCHED_FIFO with memory locked, as a "
                    "real-time loop would (root or CAP_SYS_NICE; it takes one core for about two seconds)")
    ap.add_argument("--instructions", type=int, default=0, metavar="TICKS",
                    help="also count the instructions per tick (libm included) over TICKS ticks under "
                         "valgrind's callgrind (e.g. 20000)")
    args = ap.parse_args()
    cc = find_compiler()
    if cc is None:
        raise SystemExit("no C compiler (cc, gcc, clang or $CC): cannot build the benchmark")
    robot, cfg = load_robot(args.robot), default_config(args.robot)
    block = pack_block(BoundedNric(robot, cfg, ff_velocity="nominal"))
    q0 = [repr(float(x)) for x in start_pose(robot)]
    with tempfile.TemporaryDirectory(prefix="bcfe-bench-") as tmp:
        tmp = Path(tmp)
        (tmp / "bench.c").write_text(DRIVER)
        block.astype("<f8").tofile(tmp / "params.bin")
        src = source_dir()
        run([cc, *STRICT_FLAGS, "-I", str(src), str(tmp / "bench.c"), str(src / "bcfe_controller.c"), "-o",
             str(tmp / "bench"), "-lm"])
        print(f"C tick, {robot.name} task space (eq. 8{', null-space task' if robot.n > 6 else ''}, the config's "
              f"bound, feed-forward), {args.ticks} ticks, {Path(cc).name} {' '.join(STRICT_FLAGS)}:")
        cmd = [str(tmp / "bench"), str(tmp / "params.bin"), str(args.ticks), "rt" if args.rt else "normal", *q0]
        res = subprocess.run(cmd, capture_output=True, text=True, check=False)
        print(res.stdout.rstrip())
        if res.returncode != 0:
            raise SystemExit(f"benchmark program failed ({res.returncode}): {res.stderr}")
        if args.instructions:
            for what, k in instructions([*cmd[:3], "normal", *q0], args.instructions).items():
                print(f"{what:<10} {k:,.0f} instructions per tick (valgrind callgrind, {args.instructions} ticks)")
    ns = np.sort(numba_ticks(robot, cfg, args.numba_ticks))
    q = lambda f: ns[int(f * (len(ns) - 1))] * 1e-3  # noqa: E731
    print(f"numba tick (BoundedNric.step from Python), {args.numba_ticks} ticks:")
    print(f"{'numba':<10} median {q(0.5):7.3f} us   p99 {q(0.99):7.3f} us   p99.99 {q(0.9999):7.3f} us   "
          f"max {ns[-1] * 1e-3:8.3f} us")
    print("targets for the C tick: median <= 2 us, p99.99 <= 10 us (a 4 kHz loop has 250 us)")
    print("load average (1, 5, 15 min) at the end: {:.2f} {:.2f} {:.2f} on {} CPUs".format(*os.getloadavg(),
                                                                                        os.cpu_count()))


if __name__ == "__main__":
    main()
