"""Evaluating candidates: every (candidate, scenario, variation, seed) run, taken from the
run cache or simulated (local processes or Ray) and stored at once, and a candidate's table
row of objectives over the seeds and variations."""
from __future__ import annotations

from collections.abc import Callable

from bcfe_tools.parallel import parallel_map
from bcfe_tools.studies import candidates as cand
from bcfe_tools.studies.adapter import (NOMINAL, RunTask, Variation, config_hash, objective_sources, run_scenario,
                                       study_runs)
from bcfe_tools.studies.cache import RunCache, run_key
from bcfe_tools.studies.objectives import OBJECTIVES, over_seeds, worst_return
from bcfe_tools.studies.settings import StudySettings

Progress = Callable[[int, int, int], None]  # (finished, total, of which from the cache)


class CandidateRuns:
    """Evaluates candidates (cached), remembering every run's result."""

    def __init__(self, settings: StudySettings, cache: RunCache, workers: int, engine: str, address: str | None,
                 on_progress: Progress | None):
        self.s, self.cache, self.workers, self.engine, self.address = settings, cache, workers, engine, address
        self.on_progress = on_progress
        self.results: dict[tuple[str, str, int, Variation], dict] = {}  # (candidate, study run key, seed, variation)
        self.n_runs = self.n_cached = 0
        self.runs = study_runs()  # the registered scenarios that measure the objectives, and their probes
        self.sources = objective_sources()  # objective -> the key of the study run that measures it

    def evaluate(self, cands: list[cand.Candidate]) -> None:
        tasks = [(RunTask(c.name, c.toml, c.mode, r.scenario, seed,
                          self.s.options.own_options(r.scenario) if r.probe else self.s.options, self.s.profile,
                          v.pairs, r.probe), v, r.key)
                 for c in cands for r in self.runs for v in self.s.variations for seed in range(self.s.seeds)
                 if (c.name, r.key, seed, v) not in self.results]
        keys = [run_key(t) for t, _, _ in tasks]
        todo = []
        for (t, v, rk), k in zip(tasks, keys):
            hit = self.cache.get(k, t.scenario, t.probe)
            if hit is None:
                todo.append((t, v, rk, k))
            else:
                self.results[(t.candidate, rk, t.seed, v)] = hit
                self.n_cached += 1
        self.n_runs += len(tasks)
        done = len(tasks) - len(todo)
        if self.on_progress:
            self.on_progress(done, len(tasks), done)
        finished = [done]

        def store(i: int, res: dict) -> None:  # at once: an interruption loses only the runs in flight
            t, v, rk, k = todo[i]
            self.cache.put(k, res)
            self.results[(t.candidate, rk, t.seed, v)] = res
            finished[0] += 1
            if self.on_progress:
                self.on_progress(finished[0], len(tasks), len(tasks) - len(todo))

        if todo:
            parallel_map(run_scenario, [t for t, _, _, _ in todo], workers=self.workers, label="run", engine=self.engine,
                         address=self.address, on_result=store)

    def _runs(self, name: str, run_key: str, variations=None) -> list[dict]:
        """The results of candidate ``name``'s study run ``run_key`` (:class:`~.adapter.StudyRun` key)."""
        return [self.results[(name, run_key, seed, v)] for v in (variations or self.s.variations)
                for seed in range(self.s.seeds)]

    def row(self, c: cand.Candidate) -> dict:
        """The candidate's table row: every objective's median and range over seeds × variations
        and, with variations, per variation (``<objective>@<label>``, ``_lo``, ``_hi`` over seeds);
        the latest return after the push over all runs (``return_time_s_worst`` [s], inf: some run
        never came back) and whether it meets the study's requirement (``returns``)."""
        r = {"candidate": c.name, "family": c.family, "mode": c.mode, **c.params(), "n_seeds": self.s.seeds,
             "n_variations": len(self.s.variations), "config_sha256": config_hash(c.toml)}
        for key in OBJECTIVES:
            st = over_seeds(x[key] for x in self._runs(c.name, self.sources[key]))
            r[key], r[f"{key}_lo"], r[f"{key}_hi"] = st.median, st.lo, st.hi
        r["push_force_10mm_censored"] = any(x["push_force_10mm_censored"] for x in self._runs(c.name, self.sources["push_force_10mm_n"]))
        r["return_time_s_worst"] = worst_return(x["return_time_s"] for x in self._runs(c.name, self.sources["return_time_s"]))
        r["returns"] = bool(r["return_time_s_worst"] <= self.s.max_return_s)
        r["fault_ticks"] = max(x["fault_ticks"] for run in self.runs for x in self._runs(c.name, run.key))
        if self.s.variations != (NOMINAL,):
            for v in self.s.variations:
                for key in OBJECTIVES:
                    st = over_seeds(x[key] for x in self._runs(c.name, self.sources[key], (v,)))
                    r[f"{key}@{v.label}"], r[f"{key}@{v.label}_lo"], r[f"{key}@{v.label}_hi"] = st.median, st.lo, st.hi
        return r
