"""Map one function over independent items on local processes or a Ray cluster.

    for i, result in parallel_map(fn, items, workers=2, engine="local"):   # as they finish
        ...

``engine="local"``: ``workers`` = 1 runs in this process; more uses that many spawned
processes (no fork of a process holding threads). ``engine="ray"``: Ray tasks of one CPU
each, on the Ray instance already initialised in this process, else on ``address`` (a
running cluster, e.g. ``ray start --head``), else on a new local instance with ``workers``
CPUs (shut down afterwards). Results do not depend on the engine: each item is computed
by the same function from the same inputs. ``fn`` and the items must be picklable
(module-level function, plain data).
"""
from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

from bcfe_tools.errors import BcfeError, RunError

ENGINES = ("local", "ray")


def parallel_map(fn: Callable, items: Sequence, workers: int = 1, engine: str = "local",
                 address: str | None = None) -> Iterator[tuple[int, object]]:
    """Yield (index, fn(items[index])) in completion order; a worker's BcfeError is re-raised."""
    if engine not in ENGINES:
        raise RunError(f"--engine: unknown engine '{engine}' (expected one of: {', '.join(ENGINES)})")
    if workers < 1:
        raise RunError(f"--workers must be >= 1, got {workers}")
    if address is not None and engine != "ray":
        raise RunError("--address applies to --engine ray only")
    if engine == "ray":
        return _ray_map(fn, items, workers, address)
    return _local_map(fn, items, workers)


def _local_map(fn, items, workers) -> Iterator[tuple[int, object]]:
    if workers == 1 or len(items) <= 1:
        for i, x in enumerate(items):
            yield i, fn(x)
        return
    mp = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp)
    try:
        futures = {pool.submit(fn, x): i for i, x in enumerate(items)}
        pending = set(futures)
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in done:
                try:
                    r = f.result()
                except BrokenProcessPool:
                    raise RunError("a worker process died (out of memory or killed); rerun with --workers 1 "
                                   "to see the cause") from None
                yield futures[f], r
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _ray_map(fn, items, workers, address) -> Iterator[tuple[int, object]]:
    try:
        import ray
    except ImportError:
        raise RunError("--engine ray needs Ray: pip install 'bcfe[ray]'") from None
    started = False
    if not ray.is_initialized():
        kw = {"address": address} if address is not None else {"num_cpus": workers}
        try:
            ray.init(include_dashboard=False, log_to_driver=False, **kw)
        except (ConnectionError, RuntimeError, ValueError) as exc:
            raise RunError(f"--address {address}: cannot connect to a Ray cluster ({str(exc)[:200]}); start one "
                           "with `ray start --head` or leave --address out for a local instance") from None
        started = True
    task = ray.remote(num_cpus=1, max_retries=0)(fn)
    refs = {task.remote(x): i for i, x in enumerate(items)}
    try:
        while refs:
            done, _ = ray.wait(list(refs), num_returns=1)
            for r in done:
                i = refs.pop(r)
                try:
                    val = ray.get(r)
                except ray.exceptions.RayTaskError as exc:
                    if isinstance(exc.cause, BcfeError):
                        raise exc.cause from None
                    raise
                yield i, val
    finally:
        for r in refs:
            ray.cancel(r, force=True)
        if started:
            ray.shutdown()
