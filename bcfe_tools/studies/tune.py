"""`bcfe tune` as a library call: evaluate families of bounds on Exp1/Exp2 over seeds, refine
the α grid near the front, find the tracking–compliance Pareto front and choose a config.

Stages: resolve the fit-bound config and its identification -> unbounded NRIC runs (where
the constant bound stops binding) -> candidates -> runs (cached, local or Ray) -> statistics
over seeds -> refine α near the front -> front, choice -> outputs (staged): ``pareto.parquet``,
``pareto.png``, ``bcfe.toml`` (the chosen config), ``candidates/*.toml``, ``study.json``,
``table.md``.
"""
from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bcfe_tools.config.controller import PAPER_WEIGHTS
from bcfe_tools.errors import RunError
from bcfe_tools.runs import check_folder, check_output, default_out, latest_stage, runs_root, staged_output
from bcfe_tools.studies import candidates as cand
from bcfe_tools.studies import refine
from bcfe_tools.studies.adapter import NOMINAL, RunTask, StudyScenarios, Variation, config_hash, run_scenario
from bcfe_tools.studies.cache import RunCache, code_version, run_key
from bcfe_tools.parallel import parallel_map
from bcfe_tools.studies.objectives import OBJECTIVES, interval_confidence, over_seeds
from bcfe_tools.studies.pareto import Choice, choose, dominated_by, front_mask

STUDY_SCENARIOS = ("exp1", "exp2")  # the registry scenarios the objectives come from
FAMILIES = ("alpha", "fitted", "scaled")
MAX_SEEDS = 100  # as `bcfe run --seeds`

Progress = Callable[[int, int, int], None]  # (finished, total, of which from the cache)


@dataclass(frozen=True)
class StudySettings:
    """What to run. seeds: seeds 0..seeds-1; n_alpha: coarse α grid size; refine: rounds of
    refinement near the front; families: of :data:`FAMILIES`; fit_settings: (coverage,
    margin) pairs; scales: per-group scales; options: the scenarios; profile: plant profile;
    variations: the robustness conditions every candidate runs under (each at every seed;
    default the nominal plant only, see :func:`variation_grid`)."""

    seeds: int = 3
    n_alpha: int = 8
    refine: int = 2
    families: tuple[str, ...] = FAMILIES
    fit_settings: tuple = cand.FIT_SETTINGS
    scales: tuple = cand.GROUP_SCALES
    options: StudyScenarios = field(default_factory=StudyScenarios)
    profile: str = "indy7_default"
    variations: tuple[Variation, ...] = (NOMINAL,)

    def check(self) -> None:
        if not 1 <= self.seeds <= MAX_SEEDS:
            raise RunError(f"--seeds must be in 1 … {MAX_SEEDS} (as `bcfe run --seeds`), got {self.seeds}")
        if self.n_alpha < 2:
            raise RunError(f"--n-alpha must be >= 2, got {self.n_alpha}")
        if self.refine < 0:
            raise RunError(f"--refine must be >= 0, got {self.refine}")
        bad = [f for f in self.families if f not in FAMILIES]
        if bad:
            raise RunError(f"--families: unknown family '{bad[0]}' (expected some of: {', '.join(FAMILIES)})")
        if not self.variations or len(set(self.variations)) != len(self.variations):
            raise RunError("variations: expected at least one, each once")


@dataclass
class Study:
    """The outcome: one row per candidate (``table``, a DataFrame), the choice, where the
    outputs went, run counts (total, from the cache), whether seeds changed any result, and
    the α above which the constant bound never bound in Exp1 (``alpha_free`` [N m])."""

    table: object
    choice: Choice
    out: Path
    n_runs: int
    n_cached: int
    seeds_vary: bool
    alpha_free: float
    settings: StudySettings
    source: Path
    notes: tuple[str, ...] = ()  # e.g. cache entries discarded as corrupt


class _Runner:
    """Evaluates candidates (cached), remembering every run's result."""

    def __init__(self, settings: StudySettings, cache: RunCache, workers: int, engine: str, address: str | None,
                 on_progress: Progress | None):
        self.s, self.cache, self.workers, self.engine, self.address = settings, cache, workers, engine, address
        self.on_progress = on_progress
        self.results: dict[tuple[str, str, int, Variation], dict] = {}  # (candidate, scenario, seed, variation)
        self.n_runs = self.n_cached = 0

    def evaluate(self, cands: list[cand.Candidate]) -> None:
        tasks = [(RunTask(c.name, c.toml, c.mode, sc, seed, self.s.options, self.s.profile, v.pairs), v)
                 for c in cands for sc in STUDY_SCENARIOS for v in self.s.variations for seed in range(self.s.seeds)
                 if (c.name, sc, seed, v) not in self.results]
        keys = [run_key(t) for t, _ in tasks]
        todo = []
        for (t, v), k in zip(tasks, keys):
            hit = self.cache.get(k, t.scenario)
            if hit is None:
                todo.append((t, v, k))
            else:
                self.results[(t.candidate, t.scenario, t.seed, v)] = hit
                self.n_cached += 1
        self.n_runs += len(tasks)
        done = len(tasks) - len(todo)
        if self.on_progress:
            self.on_progress(done, len(tasks), done)
        finished = [done]

        def store(i: int, res: dict) -> None:  # at once: an interruption loses only the runs in flight
            t, v, k = todo[i]
            self.cache.put(k, res)
            self.results[(t.candidate, t.scenario, t.seed, v)] = res
            finished[0] += 1
            if self.on_progress:
                self.on_progress(finished[0], len(tasks), len(tasks) - len(todo))

        if todo:
            parallel_map(run_scenario, [t for t, _, _ in todo], workers=self.workers, label="run", engine=self.engine,
                         address=self.address, on_result=store)

    def _runs(self, name: str, scenario: str, variations=None) -> list[dict]:
        return [self.results[(name, scenario, seed, v)] for v in (variations or self.s.variations)
                for seed in range(self.s.seeds)]

    def row(self, c: cand.Candidate) -> dict:
        """The candidate's table row: every objective's median and range over seeds × variations
        and, with variations, per variation (``<objective>@<label>``, ``_lo``, ``_hi`` over seeds)."""
        r = {"candidate": c.name, "family": c.family, "mode": c.mode, **c.params(), "n_seeds": self.s.seeds,
             "n_variations": len(self.s.variations), "config_sha256": config_hash(c.toml)}
        for key, (sc, *_rest) in OBJECTIVES.items():
            st = over_seeds(x[key] for x in self._runs(c.name, sc))
            r[key], r[f"{key}_lo"], r[f"{key}_hi"] = st.median, st.lo, st.hi
        r["push_force_10mm_censored"] = any(x["push_force_10mm_censored"] for x in self._runs(c.name, "exp2"))
        r["fault_ticks"] = max(x["fault_ticks"] for sc in STUDY_SCENARIOS for x in self._runs(c.name, sc))
        if self.s.variations != (NOMINAL,):
            for v in self.s.variations:
                for key, (sc, *_rest) in OBJECTIVES.items():
                    st = over_seeds(x[key] for x in self._runs(c.name, sc, (v,)))
                    r[f"{key}@{v.label}"], r[f"{key}@{v.label}_lo"], r[f"{key}@{v.label}_hi"] = st.median, st.lo, st.hi
        return r


def parse_list(text: str, option: str) -> tuple[float, ...]:
    """``"0,3.5,7"`` -> (0.0, 3.5, 7.0); RunError naming ``option`` otherwise."""
    try:
        vals = tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise RunError(f"{option} '{text}': expected comma-separated numbers, e.g. 0,3.5,7") from None
    if not vals:
        raise RunError(f"{option} '{text}': expected at least one number")
    return vals


def variation_grid(payload=(0.0,), friction_scale=(1.0,), model_error=(0.0,)) -> tuple[Variation, ...]:
    """Every combination of the given payloads [kg], friction scales [-] and model errors [-]
    (`bcfe run`'s --payload, --friction-scale, --model-error ranges, checked here)."""
    from bcfe_tools.scenarios.runner import check_robustness  # `bcfe run`'s own range checks

    grid = tuple(dict.fromkeys(Variation(float(p_), float(f_), float(e_)) for p_ in payload for f_ in friction_scale
                               for e_ in model_error))
    for v in grid:
        check_robustness(1, *v)
    return grid


def parse_fit_settings(text: str) -> tuple[tuple[float, float], ...]:
    """``"0.99:1.2,0.999:1.5"`` -> ((0.99, 1.2), (0.999, 1.5)); RunError naming the option otherwise."""
    out = []
    for part in (p.strip() for p in text.split(",") if p.strip()):
        try:
            cov, mar = (float(x) for x in part.split(":"))
        except ValueError:
            raise RunError(f"--fit-settings '{part}': expected coverage:margin, e.g. 0.99:1.2") from None
        if not (0.0 < cov < 1.0 and mar > 0.0):
            raise RunError(f"--fit-settings '{part}': expected coverage in (0, 1) and margin > 0")
        out.append((cov, mar))
    return tuple(out)


def _source(fit_bound) -> tuple[Path, object, Path, str]:
    """(fit-bound folder, its config, the identify folder it came from, the model)."""
    from bcfe_tools.config import load_config

    folder = latest_stage("fit-bound", required_file="bcfe.toml") if fit_bound is None else Path(fit_bound)
    path = folder / "bcfe.toml" if folder.is_dir() else folder
    if not path.is_file():
        raise RunError(f"{folder}: no bcfe.toml (expected the output folder of `bcfe fit-bound`)")
    cfg = load_config(path)
    src = cfg.provenance.get("source")
    if not src or not (Path(str(src)) / "residuals.parquet").is_file():
        raise RunError(f"{path}: provenance.source ('{src}') is not an identify folder with residuals.parquet; "
                       "tune needs the identification the bound was fitted from (run `bcfe identify && "
                       "bcfe fit-bound` first)")
    return path.parent, cfg, Path(str(src)), str(cfg.provenance.get("model", "static"))


def alpha_free(runs: list[dict], weights=PAPER_WEIGHTS) -> float:
    """The α [N m] above which α·w never binds in unbounded NRIC's Exp1 ``runs`` (every seed
    and variation): max_i |τ_a,i|/w_i."""
    peaks = np.array([r["peak_abs_tau_a_n_m"] for r in runs]).max(axis=0)
    w = np.asarray(weights, dtype=float)
    return float(np.max(peaks[w > 0] / w[w > 0]))


def _refinements(table, base, mine: cand.Candidate, families, fit) -> list[cand.Candidate]:
    """One round of refinement (:mod:`.refine`): new candidates next to the front points of every
    family in ``families``; ``fit(settings)`` makes fitted candidates at (coverage, margin) settings."""
    out: list[cand.Candidate] = []
    if "alpha" in families:
        out += [cand.alpha_candidate(base, a) for a in refine.refine_alpha(table)]
    if "fitted" in families:
        settings = refine.refine_fitted(table)
        out += fit(settings) if settings else []
    if "scaled" in families:
        out += [cand.scaled_candidate(mine, b, w) for b, w in refine.refine_scaled(table, mine.name)]
    return out


def _front(table, max_force, max_tracking):
    P = table[["tracking_rms_m", "peak_plate_force_n"]].to_numpy(dtype=float)
    U = table[["tracking_rms_m_hi", "peak_plate_force_n_hi"]].to_numpy(dtype=float)
    choosable = (table["mode"] == "bounded").to_numpy()
    mask = front_mask(P[choosable])
    full = np.zeros(len(P), dtype=bool)
    full[np.flatnonzero(choosable)[mask]] = True
    return P, U, full, choosable


def _annotate(table) -> None:
    P, _, mask, choosable = _front(table, None, None)
    table["on_front"] = mask
    names = table.candidate.tolist()
    by, dt, df = [], [], []
    idx = np.flatnonzero(choosable)
    for k in range(len(table)):
        if not choosable[k] or mask[k]:
            by.append(None), dt.append(np.nan), df.append(np.nan)
            continue
        d = dominated_by(P[idx], mask[idx], int(np.flatnonzero(idx == k)[0]))
        by.append(names[idx[d.by]]), dt.append(d.d_tracking), df.append(d.d_force)
    table["dominated_by"], table["d_tracking_m"], table["d_force_n"] = by, dt, df


def run_study(fit_bound=None, out=None, settings: StudySettings | None = None, workers: int = 1,
              engine: str = "local", address: str | None = None, max_force: float | None = None,
              max_tracking: float | None = None, cache: str | os.PathLike | None | bool = True,
              on_progress: Progress | None = None, overwrite: bool = False) -> Study:
    """Run the study on the fit-bound folder ``fit_bound`` (default: the newest) and write its outputs.

    max_force [N], max_tracking [m]: the requirement (neither: the knee). cache: True for
    ``<runs>/cache/tune``, a folder, or False/None for none. overwrite: replace ``out`` when
    it holds a previous tune output (:func:`~bcfe_tools.runs.check_output`; else RunError).
    The output folder and the cache folder are checked before any run.
    """
    import pandas as pd

    s = settings or StudySettings()
    s.check()
    for name, v in (("--max-force", max_force), ("--max-tracking-error", max_tracking)):
        if v is not None and not (v > 0 and np.isfinite(v)):
            raise RunError(f"{name} must be a positive number, got {v}")
    from bcfe_tools.parallel import ENGINES

    if engine not in ENGINES:
        raise RunError(f"--engine: unknown engine '{engine}' (expected one of: {', '.join(ENGINES)})")
    if address is not None and engine != "ray":
        raise RunError("--address applies to --engine ray only")
    if workers < 1:
        raise RunError(f"--workers must be >= 1, got {workers}")
    folder, base, identify, model = _source(fit_bound)
    out = check_output(default_out("tune", after=folder, overwrite=overwrite) if out is None else out, "tune",
                       overwrite)
    cache_root = runs_root() / "cache" / "tune" if cache is True else (cache or None)
    if cache_root is not None:
        check_folder(cache_root, "--cache-dir")
    from bcfe_tools.robot import load_robot
    from bcfe_tools.scenarios.rectangle import options as scenario_options

    scenario_options(load_robot(base.robot), **s.options.scenario_options())  # a bad option fails before any run
    store = RunCache(cache_root)
    runner = _Runner(s, store, workers, engine, address, on_progress)

    nric = cand.nric_candidate(base)
    runner.evaluate([nric])
    a_free = alpha_free(runner._runs("nric", "exp1"))
    cands: list[cand.Candidate] = [nric]
    alphas = cand.alpha_grid(a_free, s.n_alpha) if "alpha" in s.families else []
    cands += [cand.alpha_candidate(base, a) for a in alphas]
    fit_hash = config_hash(cand.config_text(base))
    fitted = cand.fitted_candidates(identify, folder / "bcfe.toml", model, s.fit_settings) if (
        "fitted" in s.families or "scaled" in s.families) else []
    mine = next((c for c in fitted if config_hash(c.toml) == fit_hash), None)
    if mine is None:  # the fit-bound config is not one of the settings: add it as it is
        mine = cand.Candidate("fit-bound", "fitted", base, coverage=base.provenance.get("coverage"),
                              margin=base.provenance.get("margin"))
        fitted.append(mine)
    if "fitted" in s.families:
        cands += fitted
    else:
        cands.append(mine)
    if "scaled" in s.families:
        cands += cand.scaled_candidates(mine, s.scales)
    runner.evaluate(cands)
    table = pd.DataFrame([runner.row(c) for c in cands])
    _annotate(table)
    rounds = {c.name: 0 for c in cands}

    def fit(settings):
        return cand.fitted_candidates(identify, folder / "bcfe.toml", model, settings)

    for k in range(1, s.refine + 1):
        extra = [c for c in _refinements(table, base, mine, s.families, fit) if c.name not in rounds]
        if not extra:
            break
        runner.evaluate(extra)
        cands += extra
        rounds.update((c.name, k) for c in extra)
        table = pd.DataFrame([runner.row(c) for c in cands])
        _annotate(table)
    table["refine_round"] = [rounds[n] for n in table.candidate]
    table["fit_bound"] = table.candidate == mine.name
    table["paper_alpha"] = (table.family == "alpha") & (table.alpha == cand.PAPER_ALPHA)
    P, U, mask, choosable = _front(table, max_force, max_tracking)
    names = table.candidate.tolist()
    choice = choose(P, U, mask, names, choosable, max_force, max_tracking)
    table["chosen"] = np.arange(len(table)) == choice.index
    table = table.sort_values(["tracking_rms_m", "peak_plate_force_n"], kind="stable").reset_index(drop=True)
    vary = bool(any((table[f"{k}_hi"] > table[f"{k}_lo"]).any() for k in OBJECTIVES))
    study = Study(table, Choice(int(np.flatnonzero(table.chosen)[0]), choice.reason), out, runner.n_runs,
                  runner.n_cached, vary, a_free, s, folder, tuple(store.notes))
    by_name = {c.name: c for c in cands}
    _write(study, by_name, max_force, max_tracking, overwrite)
    return study


def seeds_note(study: Study) -> str:
    """What the intervals mean, and whether seeds changed anything."""
    n, vs = study.settings.seeds, study.settings.variations
    if vs != (NOMINAL,):
        return (f"medians and intervals over {n} seeds x {len(vs)} variations ({', '.join(v.label for v in vs)}): "
                "the interval is the range over all of them, the objective's spread over the conditions (its top "
                "the worst case), not a confidence interval; per variation in pareto.parquet (<objective>@<label>)")
    if not study.seeds_vary:
        return f"the {n} seeds gave identical results for every candidate: every interval has zero width"
    return (f"intervals: the range over {n} seeds, a {interval_confidence(n):.0%} distribution-free confidence "
            "interval for the median")


def reproduce_commands(study: Study, folder: str | os.PathLike) -> list[str]:
    """`bcfe run` commands that reproduce the chosen config's objectives (one per variation):
    the same scenarios, options, seeds and variation, the config from ``folder``."""
    base = ["bcfe", "run", "--config", str(folder), "--mode", "bounded", "--seeds", str(study.settings.seeds),
            *study.settings.options.run_options()]
    return [" ".join(base + v.run_options()) for v in study.settings.variations]


def _write(study: Study, by_name: dict, max_force, max_tracking, overwrite: bool) -> None:
    from bcfe_tools.config import save_config
    from bcfe_tools.studies.figure import front_figure
    from bcfe_tools.studies.report import markdown_table

    t = study.table
    chosen = t.iloc[study.choice.index]
    with staged_output(study.out, "tune", overwrite) as tmp:
        t.to_parquet(tmp / "pareto.parquet", index=False)
        front_figure(t, tmp / "pareto.png", seeds_note(study))
        (tmp / "candidates").mkdir()
        for name, c in by_name.items():
            save_config(c.config, tmp / "candidates" / f"{name}.toml", header=f"bcfe tune candidate {name} ({c.family})")
        cfg = by_name[chosen.candidate].config
        save_config(cfg, tmp / "bcfe.toml", header=f"Chosen by `bcfe tune` from {study.source}: candidate "
                    f"{chosen.candidate}.\n{study.choice.reason}.")
        doc = {"source": str(study.source), "code_version": code_version(), "seeds": study.settings.seeds,
               "options": study.settings.options.as_dict(), "profile": study.settings.profile,
               "alpha_free_n_m": study.alpha_free, "runs": study.n_runs, "runs_from_cache": study.n_cached,
               "requirement": {"max_force_n": max_force, "max_tracking_error_m": max_tracking},
               "chosen": chosen.candidate, "reason": study.choice.reason, "seeds_note": seeds_note(study),
               "variations": [v._asdict() | {"label": v.label} for v in study.settings.variations],
               "reproduce": reproduce_commands(study, study.out)}
        (tmp / "study.json").write_text(json.dumps(doc, indent=2) + "\n")
        (tmp / "table.md").write_text(markdown_table(t) + "\n" + seeds_note(study) + "\n")
