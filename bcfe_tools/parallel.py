"""One parallel map for every batch of independent jobs (identify's joints, run's runs,
later studies): results in the order of the items, worker progress shown in this process.

    from bcfe_tools.parallel import parallel_map, report
    def job(item):                      # a module-level function: workers import it (spawn)
        for k in range(n):
            ...
            report(k, n, "plateau 3/12")    # optional progress from inside the job
        return result
    results = parallel_map(job, items, workers=2, label="sweep", progress=on_progress)
    # on_progress(index, done, total, text) runs in this process; index into items

``workers=1`` (or one item) runs in this process, nothing pickled. More workers use
freshly spawned processes (``spawn``: no fork of a process holding threads, rich or BLAS),
so ``fn`` and the items must be picklable and ``fn`` importable. The first job that raises
stops the map: the other jobs are cancelled, the workers terminated, the exception
re-raised here (a :class:`~bcfe_tools.errors.BcfeError` arrives as itself). Workers ignore
SIGINT, so Ctrl-C interrupts this process only (one KeyboardInterrupt here, no tracebacks
from the workers) and the workers are terminated; while the map waits, Ctrl-C is taken at
the next 0.1-s poll, never inside the executor's locks (where it could hang the shutdown).

``on_result(index, result)`` is called here as each job finishes (completion order), so a
caller can keep finished results (a run cache) even when a later job fails or the map is
interrupted.

Engines: ``engine="local"`` (this process or local processes) and ``engine="ray"`` (one
one-CPU Ray task per item; ``pip install 'bcfe[ray]'``): on the Ray instance already
initialised in this process, else on the cluster at ``address`` (``ray start --head``), else
on a new local instance with ``workers`` CPUs, shut down afterwards. Results do not depend on
the engine. An engine is a function ``(fn, items, workers, label, emit, deliver, **options)
-> list`` registered in :data:`ENGINES` (:func:`register_engine`); ``emit(index, done,
total, text)`` forwards progress, ``deliver(index, result)`` a finished job's result.
"""
from __future__ import annotations

import contextlib
import multiprocessing
import os
import secrets
import signal
import sys
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from bcfe_tools.errors import RunError

Progress = Callable[[int, int, int, str], None]  # (item index, done, total, text)
Deliver = Callable[[int, Any], None]  # (item index, result)
Engine = Callable[..., list]  # (fn, items, workers, label, emit, deliver, **options) -> list

#: Where :func:`report` sends progress in this process: set by the engine per job.
_EMIT: Callable[[int, int, str], None] | None = None


#: Environment variable that sets the commands' default worker count (a job script's share of
#: a shared machine; the test suite runs one worker per command unless a test asks for more).
WORKERS_ENV = "BCFE_WORKERS"


def default_workers(cap: int = 8) -> int:
    """The default ``--workers`` of identify, run and tune: ``$BCFE_WORKERS`` where it is set,
    else the CPUs this process may use, at most ``cap``. A value that is not a whole number
    ≥ 1 is a :class:`~bcfe_tools.errors.RunError` naming the variable."""
    raw = os.environ.get(WORKERS_ENV)
    if raw is not None and raw.strip():
        try:
            n = int(raw)
        except ValueError:
            n = 0
        if n < 1:
            raise RunError(f"{WORKERS_ENV}={raw!r}: expected a whole number >= 1 (the default --workers of "
                           "identify, run and tune), or unset it")
        return n
    try:
        cpus = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cpus = os.cpu_count() or 1
    return max(1, min(cap, cpus))


def report(done: int, total: int, text: str = "") -> None:
    """Progress of the current job (``done`` of ``total`` steps, with a short ``text``);
    a no-op outside :func:`parallel_map`. Cheap enough to call every few hundred ticks."""
    if _EMIT is not None:
        _EMIT(done, total, text)


def _in_process(fn: Callable, items: list, workers: int, label: str, emit: Progress, deliver: Deliver) -> list:
    global _EMIT
    out = []
    try:
        for i, item in enumerate(items):
            _EMIT = lambda d, n, t, i=i: emit(i, d, n, t)  # noqa: E731
            out.append(fn(item))
            deliver(i, out[-1])
            emit(i, 1, 1, "done")
    finally:
        _EMIT = None
    return out


# -- local processes ---------------------------------------------------------------------
_QUEUE = None


def _die_with_parent(parent_pid: int) -> None:
    """Linux: have the kernel send this process SIGTERM when its parent dies (prctl
    PR_SET_PDEATHSIG), so a killed `bcfe identify`/`run`/`tune` leaves no worker running on
    (the parent's own clean-up covers Ctrl-C and errors, not SIGKILL or SIGTERM). Elsewhere:
    nothing."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGTERM), 0, 0, 0)  # PR_SET_PDEATHSIG = 1
        if os.getppid() != parent_pid:  # the parent died before the call: follow it now
            os._exit(1)
    except (OSError, AttributeError):
        pass


def _init_worker(q, parent_pid: int) -> None:
    """Worker start: die with the parent (pid ``parent_pid``), ignore Ctrl-C (the parent
    handles it and terminates us), keep the queue."""
    global _QUEUE
    _die_with_parent(parent_pid)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _QUEUE = q


def _run_job(fn: Callable, index: int, item: Any):
    global _EMIT
    _EMIT = lambda d, n, t: _QUEUE.put((index, d, n, t))  # noqa: E731
    try:
        return fn(item)
    finally:
        _EMIT = None


def _drain(q, emit: Progress) -> None:
    while not q.empty():
        emit(*q.get())


@contextlib.contextmanager
def _sigint(handler):
    """SIGINT handled by ``handler`` inside the block, the previous handler back afterwards;
    elsewhere than the main thread (where handlers cannot be set): nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


def _sigint_ignored():
    """Ignore SIGINT while the workers are spawned (they inherit it through exec)."""
    return _sigint(signal.SIG_IGN)


@contextlib.contextmanager
def _sigint_deferred():
    """While the map waits: Ctrl-C sets a flag (yielded, a one-element list) that the wait loop
    checks every 0.1 s and turns into a KeyboardInterrupt there. An asynchronous
    KeyboardInterrupt can land inside concurrent.futures' own locking (``wait`` acquiring
    the futures' locks), leaving a future's lock held so that the executor's manager thread,
    and with it the shutdown, waits forever. The workers' termination runs under it too, so a
    second Ctrl-C cannot cut it short. On leaving, a press is handed to the handler that was
    there before (the one :mod:`bcfe_tools.interrupt` installs swallows every later press),
    also a press no check saw. SIGINT already ignored, or elsewhere than the main thread:
    nothing (the flag stays down)."""
    flag = [False]
    previous = signal.getsignal(signal.SIGINT)
    if previous is signal.SIG_IGN or threading.current_thread() is not threading.main_thread():
        yield flag
        return

    def handler(signum, frame):  # noqa: ARG001
        flag[0] = True

    try:
        with _sigint(handler):
            yield flag
    except KeyboardInterrupt:
        if flag[0]:
            _deliver_press(previous)
        raise
    if flag[0]:  # a Ctrl-C after the last check (e.g. during the final shutdown) is not lost
        _deliver_press(previous)
        raise KeyboardInterrupt


def _deliver_press(handler) -> None:
    """A deferred Ctrl-C, given to ``handler`` (the SIGINT handler in force before the map)
    now, at a safe point: a Python handler is called (it may raise KeyboardInterrupt, as
    Python's default one does); otherwise the caller raises KeyboardInterrupt itself."""
    if callable(handler):
        handler(signal.SIGINT, None)


def _terminate(pool: ProcessPoolExecutor) -> None:
    """Stop every worker now (running jobs included) and release the pool."""
    for p in list((getattr(pool, "_processes", None) or {}).values()):
        if p.is_alive():
            p.terminate()
    pool.shutdown(wait=True, cancel_futures=True)


def _processes(fn: Callable, items: list, workers: int, label: str, emit: Progress, deliver: Deliver) -> list:
    ctx = multiprocessing.get_context("spawn")
    # a SimpleQueue writes each report to its pipe before put() returns, so a job's reports are
    # all readable here once its future is done (an mp.Queue's feeder thread may lag behind)
    q = ctx.SimpleQueue()
    pool = ProcessPoolExecutor(max_workers=min(workers, len(items)), mp_context=ctx,
                               initializer=_init_worker, initargs=(q, os.getpid()))
    out: dict[int, Any] = {}
    with _sigint_deferred() as interrupted:
        try:
            with _sigint_ignored():  # workers start ignoring Ctrl-C, not only after their imports
                futures = {pool.submit(_run_job, fn, i, item): i for i, item in enumerate(items)}
            pending = set(futures)
            while pending:
                done, pending = wait(pending, timeout=0.1, return_when=FIRST_COMPLETED)
                if interrupted[0]:
                    raise KeyboardInterrupt
                _drain(q, emit)
                for f in done:
                    i = futures[f]
                    try:
                        out[i] = f.result()  # re-raises the job's exception
                    except BrokenProcessPool:
                        raise RunError(f"{label} {i + 1}/{len(items)}: a worker process died (out of memory or "
                                       "killed); rerun with --workers 1 to see the cause") from None
                    deliver(i, out[i])
                    emit(i, 1, 1, "done")
        except BaseException:
            _terminate(pool)
            raise
        pool.shutdown(wait=True)
    return [out[i] for i in range(len(items))]


def _local(fn: Callable, items: list, workers: int, label: str, emit: Progress, deliver: Deliver) -> list:
    if workers == 1 or len(items) <= 1:
        return _in_process(fn, items, workers, label, emit, deliver)
    return _processes(fn, items, workers, label, emit, deliver)


# -- Ray ---------------------------------------------------------------------------------
RAY_CONNECT_TIMEOUT_S = 5.0  # [s] a cluster address that accepts no TCP connection within this is refused


def _check_reachable(address: str, timeout: float = RAY_CONNECT_TIMEOUT_S) -> None:
    """RunError at once when ``address`` (``HOST:PORT`` or ``ray://HOST:PORT``; ``auto`` is
    not checked) accepts no TCP connection within ``timeout`` — Ray itself retries for minutes."""
    import socket

    if address == "auto":
        return
    hostport = address.split("://", 1)[-1]
    host, sep, port = hostport.rpartition(":")
    if not sep or not port.isdigit() or not 0 < int(port) < 65536:
        raise RunError(f"--address {address}: expected HOST:PORT (e.g. 10.0.0.5:6379) or 'auto'")
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=timeout):
            pass
    except OSError as exc:
        raise RunError(f"--address {address}: no Ray cluster answers there ({exc.strerror or exc}, within "
                       f"{timeout:g} s); start one with `ray start --head`, or leave --address out for a local "
                       "instance") from None


def _ray(fn: Callable, items: list, workers: int, label: str, emit: Progress, deliver: Deliver,
         address: str | None = None) -> list:
    """One one-CPU Ray task per item (see the module docstring for which Ray instance)."""
    try:
        import ray
    except ImportError:
        raise RunError("--engine ray needs Ray: pip install 'bcfe[ray]'") from None
    started = False
    if not ray.is_initialized():
        if address is not None:
            _check_reachable(address)
        else:
            local_ray_auth()
        kw = {"address": address} if address is not None else {"num_cpus": workers}
        try:
            ray.init(include_dashboard=False, log_to_driver=False, **kw)
        except (ConnectionError, RuntimeError, ValueError) as exc:
            if address is None:
                raise RunError(f"--engine ray: the local Ray instance did not start ({str(exc)[:200]}); "
                               "--engine local runs without Ray") from None
            raise RunError(f"--address {address}: cannot connect to a Ray cluster ({str(exc)[:200]}); start one "
                           "with `ray start --head`, or leave --address out for a local instance") from None
        started = True
    task = ray.remote(num_cpus=1, max_retries=0)(fn)
    refs = {task.remote(item): i for i, item in enumerate(items)}
    pending, out = list(refs), {}
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for r in done:
                i = refs[r]
                try:
                    out[i] = ray.get(r)
                except ray.exceptions.RayTaskError as exc:  # the job raised: re-raise it as it is
                    cause = getattr(exc, "cause", None)
                    if isinstance(cause, Exception):
                        raise cause from None
                    raise
                deliver(i, out[i])
                emit(i, 1, 1, "done")
    except BaseException:
        for r in pending:
            ray.cancel(r, force=True)
        raise
    finally:
        if started:
            ray.shutdown()
    return [out[i] for i in range(len(items))]


def local_ray_auth() -> None:
    """Switch on Ray's token authentication, with one random token for this process, for the
    local Ray instances it starts (their servers and workers inherit the environment): Ray's
    gRPC servers listen on every interface and cannot be bound to localhost, so without a token
    anyone who reaches the ports could run code here; with it their calls are refused
    (InvalidAuthToken). The token stays in the environment for the rest of the process: Ray
    keeps the token it first used in the process, so a later instance started with another
    token (or with the shared ~/.ray/auth_token) would be refused by its own GCS. Left alone
    when the environment already chooses a Ray auth mode."""
    if os.environ.get("RAY_AUTH_MODE"):
        return
    os.environ["RAY_AUTH_MODE"] = "token"
    os.environ["RAY_AUTH_TOKEN"] = secrets.token_hex(32)


ENGINES: dict[str, Engine] = {"local": _local, "ray": _ray}


def register_engine(name: str, engine: Engine) -> None:
    """Make ``engine`` available as ``parallel_map(..., engine=name)``."""
    ENGINES[name] = engine


def parallel_map(fn: Callable, items: Sequence, *, workers: int = 1, label: str | None = None,
                 engine: str = "local", progress: Progress | None = None, address: str | None = None,
                 on_result: Deliver | None = None) -> list:
    """``[fn(item) for item in items]``, in ``workers`` processes, results in item order.

    Args:
        fn: picklable, importable function of one item (for workers > 1).
        items: the jobs' inputs (picklable for workers > 1).
        workers: processes (≥ 1); 1 runs every job here, in order.
        label: what a job is, for messages ("run", "joint"); default "job".
        engine: a name in :data:`ENGINES`.
        progress: called here as progress(index, done, total, text) with each job's
            :func:`report` calls and (1, 1, "done") when it finishes.
        address: ``engine="ray"`` only: a running Ray cluster's address (or "auto").
        on_result: called here as on_result(index, result) as each job finishes.

    Raises:
        RunError: workers < 1, unknown engine, a worker process died. Any exception of a
        job is re-raised as it is.
    """
    if not (isinstance(workers, int) and workers >= 1):
        raise RunError(f"--workers must be >= 1, got {workers}")
    if engine not in ENGINES:
        raise RunError(f"parallel engine '{engine}' unknown (expected one of: {', '.join(ENGINES)})")
    if address is not None and engine != "ray":
        raise RunError("--address applies to --engine ray only")
    emit = progress if progress is not None else (lambda i, d, n, t: None)
    deliver = on_result if on_result is not None else (lambda i, r: None)
    options = {} if address is None else {"address": address}
    return ENGINES[engine](fn, list(items), workers, label or "job", emit, deliver, **options)


def rich_progress(names: Sequence[str] | None = None, console=None, width: int = 40):
    """A context manager showing one rich bar per job; it yields ``update(key, done, total,
    text)``, the ``progress`` callback for :func:`parallel_map`. With ``names`` the key is an
    index into them (every bar shown from the start); without, the key is the job's name and
    its bar appears with its first update."""
    from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn, TimeElapsedColumn

    @contextlib.contextmanager
    def bars():
        with Progress(TextColumn(f"{{task.description:<{width}}}"), BarColumn(), TaskProgressColumn(),
                      TimeElapsedColumn(), console=console, transient=False) as bar:
            tasks = {} if names is None else {i: bar.add_task(str(n), total=1) for i, n in enumerate(names)}

            def update(key, done: int, total: int, text: str) -> None:
                name = str(key if names is None else names[key])
                if key not in tasks:
                    tasks[key] = bar.add_task(name, total=1)
                desc = {} if text == "done" else {"description": f"{name}: {text}" if text else name}
                bar.update(tasks[key], completed=done, total=max(total, 1), **desc)

            yield update

    return bars()
