"""The parallel-map helper: order, in-process path, progress, errors, Ctrl-C."""
from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from bcfe_tools.errors import FitError, RunError
from bcfe_tools.parallel import ENGINES, parallel_map, register_engine

sys.path.insert(0, str(Path(__file__).parent))
import parallel_jobs as jobs  # noqa: E402


def test_results_keep_the_item_order_whatever_finishes_first():
    """With two workers and the first job slowest, results still come in item order, from other processes."""
    items = [(3, 0.6), (1, 0.0), (2, 0.0)]
    out = parallel_map(jobs.square_after, items, workers=2)
    assert [r[0] for r in out] == [9, 1, 4]
    assert all(pid != os.getpid() for _, pid in out)


def test_one_worker_runs_in_this_process_in_order():
    """workers=1 calls fn here, item by item (a lambda, which could not be pickled, works)."""
    seen = []
    out = parallel_map(lambda x: seen.append(x) or (x, os.getpid()), [5, 6, 7], workers=1)
    assert seen == [5, 6, 7] and out == [(5, os.getpid()), (6, os.getpid()), (7, os.getpid())]


@pytest.mark.parametrize("workers", [1, 2])
def test_worker_progress_arrives_here_with_its_item_index(workers):
    """Every job's report() calls reach the progress callback with the job's index, then (1, 1, 'done')."""
    events = []
    parallel_map(jobs.square_after, [(1, 0.0), (2, 0.0)], workers=workers,
                 progress=lambda i, d, n, t: events.append((i, d, n, t)))
    for i in (0, 1):
        mine = [e[1:] for e in events if e[0] == i]
        assert mine == [(0, 3, "step 0"), (1, 3, "step 1"), (2, 3, "step 2"), (1, 1, "done")]


@pytest.mark.parametrize("workers", [1, 2])
def test_a_failing_job_raises_its_own_error(workers):
    """A job's BcfeError reaches the caller as itself, with its message."""
    with pytest.raises(FitError, match="item 2: no plateau"):
        parallel_map(jobs.fail_on_two, [1, 2, 3], workers=workers)


def test_bad_workers_and_engine_are_run_errors():
    """workers < 1 and an unknown engine are refused with the choices named."""
    with pytest.raises(RunError, match="--workers must be >= 1"):
        parallel_map(abs, [1], workers=0)
    with pytest.raises(RunError, match="expected one of: local, ray"):
        parallel_map(abs, [1], engine="dask")


def test_an_engine_is_a_pluggable_function(monkeypatch):
    """A registered engine receives fn, items, workers, label, the progress emitter and the result hand-over."""
    monkeypatch.setitem(ENGINES, "x", None)
    register_engine("x", lambda fn, items, workers, label, emit, deliver: [(label, workers, fn(i)) for i in items])
    assert parallel_map(abs, [-1, -2], workers=3, label="run", engine="x") == [("run", 3, 1), ("run", 3, 2)]


def _press_until_exit(child: subprocess.Popen, presses: int | None, gap_s: float) -> None:
    """SIGINT to the child's whole process group (what Ctrl-C does): ``presses`` times
    ``gap_s`` apart, or, with None, every ``gap_s`` until the child has exited, so that
    presses land in every phase of its shutdown whatever the machine's speed."""
    k = 0
    while (presses is None or k < presses) and child.poll() is None:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(child.pid, signal.SIGINT)
        k += 1
        time.sleep(gap_s)


def _as_from_a_terminal() -> None:
    """preexec_fn: SIGINT's default action, as in a command started from a terminal (CI may
    start the suite with SIGINT ignored, and children inherit that)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.skipif(sys.platform == "win32", reason="process groups and SIGINT are POSIX")
@pytest.mark.parametrize("presses", [1, 2, 5, None], ids=["1", "2", "5", "until-exit"])
def test_ctrl_c_stops_the_workers_without_their_tracebacks(presses):
    """Ctrl-C ends a two-worker map (one worker busy for 600 s, one idle) under the
    process's Ctrl-C policy: the first press interrupts, the clean-up runs to its end, the
    atexit functions run, one line, exit 130, no traceback from any process. Pressed again,
    or every 10 ms until the process has gone (so also during the clean-up, the atexit
    functions and the exit itself), nothing changes: the outcome does not depend on when
    the presses land. A hang (workers not stopped) fails by the 120-s guard."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(Path(__file__).parent), os.environ.get("PYTHONPATH", "")]))
    child = subprocess.Popen([sys.executable, "-W", "ignore", str(Path(jobs.__file__))], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env=env, start_new_session=True)
    try:
        started = ""
        while not ("started 1" in started and "started 2" in started):
            line = child.stdout.readline()
            assert line, f"the child ended before both workers started: {started!r}"
            started += line
        _press_until_exit(child, presses, 0.01)
        out, err = child.communicate(timeout=120)
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGKILL)
    assert child.returncode == 130, (child.returncode, out, err)
    assert out.count("interrupted") == 1 and out.count("cleaned") == 1 and "atexit ran" in out, out
    assert "Traceback" not in err and "KeyboardInterrupt" not in err and "ignored" not in err, err


@pytest.mark.skipif(sys.platform == "win32", reason="process groups and SIGINT are POSIX")
def test_a_bcfe_command_pressed_until_it_exits_leaves_one_line_and_nothing_written(tmp_path):
    """`bcfe run` with two workers, Ctrl-C pressed every 20 ms from the moment its staged
    output folder exists until the process has gone: exit 130, one line on stderr, no
    traceback, and neither the output folder nor its temporary folder is left."""
    out = tmp_path / "res"
    child = subprocess.Popen(
        [sys.executable, "-W", "ignore", "-c", "from bcfe_cli.entry import main; main()", "run",
         "--scenario", "exp1", "--mode", "nric", "--seeds", "2", "--workers", "2", "--duration", "60", "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
        preexec_fn=_as_from_a_terminal, cwd=tmp_path)
    try:
        deadline = time.monotonic() + 300  # a hang guard, not a time budget
        while not list(tmp_path.glob(".res.tmp-*")) and child.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert child.poll() is None, child.communicate()
        _press_until_exit(child, None, 0.02)
        stdout, err = child.communicate(timeout=120)
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGKILL)
    assert child.returncode == 130, (child.returncode, stdout, err)
    assert err.count("interrupted (Ctrl-C)") == 1, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == [], list(tmp_path.iterdir())


def _sigint_ignored() -> None:
    """preexec_fn: SIGINT ignored, as in a background command of a shell without job control."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@pytest.mark.parametrize("sigint", ["default", "ignored"])
def test_sigterm_to_a_bcfe_command_cleans_up_like_ctrl_c(tmp_path, sigint):
    """`bcfe run` with two workers sent SIGTERM (kill, a service manager) once its staged folder
    exists: exit 143, one line on stderr, no traceback, no "leaked semaphore" warning of
    multiprocessing's resource tracker (warnings are on), and nothing left in the folder —
    also when the command was started with SIGINT ignored (``nohup``, a background job)."""
    out = tmp_path / "res"
    child = subprocess.Popen(
        [sys.executable, "-c", "from bcfe_cli.entry import main; main()", "run",
         "--scenario", "exp1", "--mode", "nric", "--seeds", "2", "--workers", "2", "--duration", "60", "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True, cwd=tmp_path,
        preexec_fn=_as_from_a_terminal if sigint == "default" else _sigint_ignored)
    try:
        deadline = time.monotonic() + 300  # a hang guard, not a time budget
        while not list(tmp_path.glob(".res.tmp-*")) and child.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert child.poll() is None, child.communicate()
        time.sleep(1.0)  # the workers are running their jobs
        child.send_signal(signal.SIGTERM)
        stdout, err = child.communicate(timeout=120)
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGKILL)
    assert child.returncode == 143, (child.returncode, stdout, err)
    assert err.count("terminated (SIGTERM)") == 1, err
    assert "Traceback" not in err and "leaked" not in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == [], list(tmp_path.iterdir())


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux-only")
def test_killing_the_parent_ends_its_workers():
    """SIGKILL to the parent alone (a killed `bcfe identify`, no clean-up of its own) ends both
    workers instead of leaving them to finish their 600-s jobs (the 120-s wait is a hang
    guard far below the jobs' length, not a time budget)."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(Path(__file__).parent), os.environ.get("PYTHONPATH", "")]))
    child = subprocess.Popen([sys.executable, "-W", "ignore", str(Path(jobs.__file__)), "orphans"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                             start_new_session=True)
    pids = []
    try:
        while len(pids) < 2:
            line = child.stdout.readline()
            assert line, "the child ended before both workers started"
            if line.startswith("worker "):
                pids.append(int(line.split()[2]))
        os.kill(child.pid, signal.SIGKILL)
        child.wait(timeout=10)

        def alive(pid):
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                return False
            return True

        deadline = time.monotonic() + 120
        while any(alive(p) for p in pids) and time.monotonic() < deadline:
            time.sleep(0.1)
        left = [p for p in pids if alive(p)]
    finally:
        try:
            os.killpg(child.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    assert not left, f"workers {left} outlived their killed parent"


def test_default_workers_is_the_usable_cpus_capped(monkeypatch):
    """The commands' default --workers: the CPUs this process may use (its affinity, not the
    machine's count), at least 1 and at most the cap; $BCFE_WORKERS overrides it."""
    from bcfe_tools.parallel import WORKERS_ENV, default_workers

    monkeypatch.delenv(WORKERS_ENV, raising=False)
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: set(range(16)), raising=False)
    assert default_workers() == 8 and default_workers(cap=4) == 4
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {3}, raising=False)
    assert default_workers() == 1
    monkeypatch.setenv(WORKERS_ENV, "12")
    assert default_workers() == 12


@pytest.mark.parametrize("value", ["0", "two", "-1", "1.5"])
def test_a_bad_workers_variable_is_one_line_naming_it(monkeypatch, tmp_path, capsys, value):
    """$BCFE_WORKERS that is not a whole number >= 1: exit 2, one line naming the variable, nothing written."""
    from bcfe_cli._common import run_guarded
    from bcfe_cli.main import app

    monkeypatch.setenv("BCFE_WORKERS", value)
    out = tmp_path / "out"
    assert run_guarded(app, ["run", "--scenario", "exp1", "--duration", "0.1", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "BCFE_WORKERS" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()
