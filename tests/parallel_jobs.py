"""Jobs for tests/test_parallel.py: module-level, so spawned workers can import them."""
from __future__ import annotations

import os
import sys
import time

from bcfe_tools.errors import FitError
from bcfe_tools.parallel import parallel_map, report


def square_after(item: tuple[int, float]) -> tuple[int, int]:
    """(x, delay [s]) → (x², pid), after sleeping ``delay`` and reporting three steps."""
    x, delay = item
    for k in range(3):
        report(k, 3, f"step {k}")
    time.sleep(delay)
    return x * x, os.getpid()


def fail_on_two(x: int) -> int:
    """x, except for 2: a FitError naming it."""
    if x == 2:
        raise FitError(f"item {x}: no plateau")
    return x


def sleep_long(x: int) -> int:
    """Announce the start on stdout, then sleep for item 1 (600 s: until interrupted), none
    otherwise (that worker then waits idle for more work)."""
    sys.stdout.write(f"started {x}\n")  # one write: the two workers share the pipe
    sys.stdout.flush()
    time.sleep(600 if x == 1 else 0)
    return x


def announce_pid_then_sleep(x: int) -> int:
    """Write 'worker <x> <pid>' on stdout, then sleep 600 s (to be killed with the parent)."""
    sys.stdout.write(f"worker {x} {os.getpid()}\n")
    sys.stdout.flush()
    time.sleep(600)
    return x


if __name__ == "__main__" and sys.argv[1:] == ["orphans"]:  # the parent-killed test's child
    parallel_map(announce_pid_then_sleep, [1, 2], workers=2)
elif __name__ == "__main__":  # the Ctrl-C tests' child: two sleeping workers, a slow clean-up
    # as a command started from a terminal: a shell without job control starts background
    # commands with SIGINT ignored, and that disposition is inherited (CI run as `cmd &`)
    import atexit
    import signal

    from bcfe_tools import interrupt

    signal.signal(signal.SIGINT, signal.default_int_handler)
    atexit.register(lambda: print("atexit ran", flush=True))
    interrupt.install()  # the policy every bcfe command runs under
    try:
        parallel_map(sleep_long, [1, 2], workers=2)
    except KeyboardInterrupt:
        print("cleaning", flush=True)  # as a temporary output folder being removed
        time.sleep(0.5)
        print("cleaned", flush=True)
        interrupt.leave("interrupted")
