"""`bcfe tune` as a library call: evaluate families of bounds on the study scenarios
(the registered scenarios that measure its objectives: tracking, compliance) over seeds, refine
the α grid near the front, find the tracking–compliance Pareto front and choose a config.

Stages: resolve the fit-bound config and its identification -> unbounded NRIC runs (where
the constant bound stops binding) -> candidates -> runs (cached, local or Ray) -> statistics
over seeds -> refine α near the front -> front, choice -> outputs (staged): ``pareto.parquet``,
``pareto.png``, ``bcfe.toml`` (the chosen config), ``candidates/*.toml``, ``study.json``,
``table.md``.
"""
from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

import numpy as np

from bcfe_tools.config.controller import PAPER_WEIGHTS
from bcfe_tools.errors import RunError
from bcfe_tools.scenarios.metrics import RETURN_TOLERANCE_M
from bcfe_tools.runs import check_folder, check_output, default_out, latest_stage, runs_root
from bcfe_tools.studies import candidates as cand
from bcfe_tools.studies import refine
from bcfe_tools.studies.adapter import config_hash
from bcfe_tools.studies.cache import RunCache
from bcfe_tools.studies.evaluation import CandidateRuns, Progress
from bcfe_tools.studies.front_table import annotate_front, front_points
from bcfe_tools.studies.objectives import OBJECTIVES
from bcfe_tools.studies.pareto import Choice, choose
from bcfe_tools.studies.settings import FAMILIES, MAX_SEEDS, Study, StudySettings
from bcfe_tools.studies.writing import reproduce_commands, seeds_note, write_study

__all__ = ["FAMILIES", "MAX_SEEDS", "Study", "StudySettings", "alpha_free", "reproduce_commands",
           "run_study", "seeds_note"]


def fit_bound_source(fit_bound) -> tuple[Path, object, Path, str]:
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


def study_profile(robot, config, profile: str | None) -> str:
    """The plant profile of the study's runs: ``profile``, else the config's robot's bundled
    ``<robot>_default`` (else the generic one), as `bcfe run` chooses; checked against the
    robot and the config's control rate before any run (ProfileError, ConfigError)."""
    from bcfe_tools.arm_defaults import profile_for
    from bcfe_tools.plant import load_profile
    from bcfe_tools.plant.plant import check_profile_fits

    name = profile_for(config.robot, profile)
    check_profile_fits(robot, load_profile(name), config.control_rate_hz)
    return name


def alpha_free(runs: list[dict], weights=PAPER_WEIGHTS) -> float:
    """The α [N m] above which α·w never binds in unbounded NRIC's tracking ``runs`` (every seed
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
    folder, base, identify, model = fit_bound_source(fit_bound)
    out = check_output(default_out("tune", after=folder, overwrite=overwrite) if out is None else out, "tune",
                       overwrite)
    cache_root = runs_root() / "cache" / "tune" if cache is True else (cache or None)
    if cache_root is not None:
        check_folder(cache_root, "--cache-dir")
    from bcfe_tools.robot import load_robot
    from bcfe_tools.scenarios.registry import get_scenario, options_for
    from bcfe_tools.studies.adapter import study_scenarios

    robot = load_robot(base.robot)
    s = replace(s, profile=study_profile(robot, base, s.profile))
    for name in study_scenarios():  # a bad option fails before any run
        get_scenario(name).options(robot, **options_for(name, s.options.scenario_options()))
    store = RunCache(cache_root)
    runner = CandidateRuns(s, store, workers, engine, address, on_progress)

    nric = cand.nric_candidate(base)
    runner.evaluate([nric])
    a_free = alpha_free(runner._runs("nric", runner.sources["tracking_rms_m"]))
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
    annotate_front(table)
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
        annotate_front(table)
    table["refine_round"] = [rounds[n] for n in table.candidate]
    table["fit_bound"] = table.candidate == mine.name
    table["paper_alpha"] = (table.family == "alpha") & (table.alpha == cand.PAPER_ALPHA)
    P, U, mask, choosable = front_points(table)
    names = table.candidate.tolist()
    tol_mm = RETURN_TOLERANCE_M * 1e3
    if not choosable.any():
        b = table[table["mode"] == "bounded"].sort_values("return_time_s_worst", kind="stable").iloc[0]
        late = "never" if np.isinf(b.return_time_s_worst) else f"after {b.return_time_s_worst:.2f} s"
        raise RunError(f"no bounded candidate is back within {tol_mm:g} mm of the ideal motion {s.max_return_s:g} s after the "
                       f"push's release in every run (the earliest, {b.candidate}: {late}); relax the requirement "
                       "with --max-return-time (inf: none)")
    choice = choose(P, U, mask, names, choosable, max_force, max_tracking)
    if np.isfinite(s.max_return_s):
        choice = Choice(choice.index, f"{choice.reason}; of the candidates whose TCP is back within {tol_mm:g} mm of the ideal "
                                      f"motion {s.max_return_s:g} s after the push in every run")
    table["chosen"] = np.arange(len(table)) == choice.index
    table = table.sort_values(["tracking_rms_m", "peak_plate_force_n"], kind="stable").reset_index(drop=True)
    vary = bool(any((table[f"{k}_hi"] > table[f"{k}_lo"]).any() for k in OBJECTIVES))
    study = Study(table, Choice(int(np.flatnonzero(table.chosen)[0]), choice.reason), out, runner.n_runs,
                  runner.n_cached, vary, a_free, s, folder, tuple(store.notes))
    by_name = {c.name: c for c in cands}
    write_study(study, by_name, max_force, max_tracking, overwrite)
    return study
