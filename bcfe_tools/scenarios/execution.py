"""Executing the planned runs: every (run, seed) job, here or in worker processes, each
simulated against its scenario's ideal motion (made once per process) and measured
(:class:`SeedResult`: the metrics entry, the first seed's trace, the band signals).
"""
from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

from bcfe_tools.scenarios.bands import BAND_SAMPLES
from bcfe_tools.scenarios.report import run_metrics
from bcfe_tools.scenarios.run_context import RunContext, loaded
from bcfe_tools.scenarios.trace import RunSpec, Trace

Progress = Callable[[str, int, int], None]  # (run key, ticks done, ticks total)


@dataclass(frozen=True)
class SeedResult:
    """One run at one seed as a worker returns it: its metrics entry, its trace (first seed
    only, else None), its warnings, and decimated signals for the figures' bands: t_band
    (B,) [s], err_band (B,) position error to the ideal motion [m], p_band (B, 3) [m]."""

    key: str
    seed: int
    entry: dict | None
    trace: Trace | None
    warnings: tuple
    t_band: object = None
    err_band: object = None
    p_band: object = None
    diverged: str | None = None
    fault_note: str | None = None


@functools.lru_cache(maxsize=2)
def _rigid_body(path):
    from bcfe_tools.dynamics import RigidBody
    from bcfe_tools.robot import load_robot

    return RigidBody(load_robot(path))


_IDEALS: dict = {}  # per process: (ctx, scenario) -> ideal Trace (seed-independent)


def _ideal(ctx: RunContext, name: str, robot, cfg, profile) -> Trace:
    from bcfe_tools.scenarios.simulate import simulate
    from bcfe_tools.scenarios.trace import ideal_run

    key = (ctx, name)
    if key not in _IDEALS:
        _IDEALS[key] = simulate(ideal_run(name), ctx.scenario(name, robot), robot, cfg, profile, ctx.seed)
    return _IDEALS[key]


def run_one_seed(ctx: RunContext, spec: RunSpec, seed: int, keep_trace: bool, tick=None) -> SeedResult:
    """Simulate ``spec`` at ``seed`` and compute its metrics against the ideal motion (made
    once per process); ``tick(k, n)`` reports progress."""
    import numpy as np

    from bcfe_tools.scenarios.metrics import position_error
    from bcfe_tools.scenarios.simulate import simulate

    from bcfe_tools.scenarios.divergence import divergence, fault_warning

    robot, cfg, profile = loaded(ctx)
    if spec.ideal:
        tr = _ideal(ctx, spec.scenario, robot, cfg, profile)
        return SeedResult(spec.key, seed, None, tr, tr.warnings, diverged=divergence(tr), fault_note=fault_warning(tr))
    setup = ctx.scenario(spec.scenario, robot)
    tr = simulate(spec, setup, robot, cfg, profile, seed, on_tick=tick, payload_kg=ctx.payload_kg,
                  model_error=ctx.model_error)
    ideal = _ideal(ctx, spec.scenario, robot, cfg, profile)
    entry = {**run_metrics(setup, tr, ideal), **ctx.robustness, "seed": seed}
    if setup.plate is not None or setup.push is not None:
        from bcfe_tools.scenarios.passivity import port_energy, storage

        tg = cfg.task_gains
        S = storage(_rigid_body(robot.path), np.asarray(tg.K_d) / np.asarray(tg.M_d), tr.q, tr.dq, tr.p, tr.R, tr.p_des, setup.R)
        entry.update(port_energy(tr.t, tr.port_power, S)._asdict())
    n = min(len(tr.t), len(ideal.t))
    step = max(1, n // BAND_SAMPLES)
    err = position_error(tr.p[:n], ideal.p[:n])[::step]
    return SeedResult(spec.key, seed, entry, tr if keep_trace else None, tr.warnings,
                      np.asarray(tr.t[:n:step]), np.asarray(err), np.asarray(tr.p[:n:step]),
                      divergence(tr, entry), fault_warning(tr))


def run_job(job: tuple[RunContext, RunSpec, int, bool]) -> SeedResult:
    """One run at one seed (a :func:`~bcfe_tools.parallel.parallel_map` job, here or in a worker)."""
    from bcfe_tools.parallel import report

    ctx, spec, seed, keep = job
    return run_one_seed(ctx, spec, seed, keep, report)


def seed_jobs(runs: list[RunSpec], ctx: RunContext) -> list[tuple[RunContext, RunSpec, int, bool]]:
    """(ctx, spec, seed, keep its trace): the ideal motions once (noise-free: no seed), every
    other run at every seed, the first seed's trace kept."""
    out = []
    for spec in runs:
        seeds = ctx.seeds[:1] if spec.ideal else ctx.seeds
        out += [(ctx, spec, s, i == 0) for i, s in enumerate(seeds)]
    return out


def execute(runs: list[RunSpec], ctx: RunContext, workers: int = 1,
            on_progress: Progress | None = None) -> dict[str, list[SeedResult]]:
    """Simulate ``runs`` at every seed of ``ctx``; ``workers`` > 1 spreads the (run, seed)
    jobs over that many spawned processes. → {run key: [SeedResult per seed, in seed order]}.
    ``on_progress(key, done, total)`` sums a run's progress over its seeds."""
    from bcfe_tools.parallel import parallel_map

    loaded.cache_clear()
    _IDEALS.clear()
    jobs = seed_jobs(runs, ctx)
    share: dict[str, dict[int, float]] = {spec.key: {} for spec in runs}
    count = {spec.key: sum(1 for j in jobs if j[1].key == spec.key) for spec in runs}

    def tick(i: int, k: int, n: int, _text: str) -> None:
        key = jobs[i][1].key
        share[key][i] = k / max(n, 1)
        on_progress(key, int(1000 * sum(share[key].values())), 1000 * count[key])

    results = parallel_map(run_job, jobs, workers=workers, label="run", progress=None if on_progress is None else tick)
    out: dict[str, list[SeedResult]] = {spec.key: [] for spec in runs}
    for (_, spec, _, _), res in zip(jobs, results):
        out[spec.key].append(res)
    return out
