"""Writing a study (staged): ``pareto.parquet``, ``pareto.png``, ``bcfe.toml`` (the chosen
config), ``candidates/*.toml``, ``study.json`` and ``table.md``; what its intervals mean
(:func:`seeds_note`) and the `bcfe run` commands that reproduce the choice."""
from __future__ import annotations

import json
import math
import os

from bcfe_tools.runs import staged_output
from bcfe_tools.studies.adapter import NOMINAL
from bcfe_tools.studies.cache import code_version
from bcfe_tools.studies.objectives import interval_confidence
from bcfe_tools.studies.settings import Study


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
    """`bcfe run` commands that reproduce the chosen config's objectives (per variation: the
    study scenarios with the study's options, then each probe run, e.g. Exp2 with `bcfe run`'s
    own push for the return): the same options, seeds and variation, the config from ``folder``."""
    from bcfe_tools.studies.adapter import study_runs

    opts = study.settings.options
    head = ["bcfe", "run", "--config", str(folder), "--mode", "bounded", "--seeds", str(study.settings.seeds),
            "--profile", str(study.settings.profile)]
    out = []
    for v in study.settings.variations:
        out.append(" ".join(head + opts.run_options() + v.run_options()))
        out += [" ".join(head + ["--scenario", r.scenario] + opts.own_options(r.scenario).run_options() + v.run_options())
                for r in study_runs() if r.probe]
    return out


def write_study(study: Study, by_name: dict, max_force, max_tracking, overwrite: bool) -> None:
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
               "requirement": {"max_force_n": max_force, "max_tracking_error_m": max_tracking,
                               "max_return_s": None if math.isinf(study.settings.max_return_s)
                               else study.settings.max_return_s},
               "chosen": chosen.candidate, "reason": study.choice.reason, "seeds_note": seeds_note(study),
               "variations": [v._asdict() | {"label": v.label} for v in study.settings.variations],
               "reproduce": reproduce_commands(study, study.out)}
        (tmp / "study.json").write_text(json.dumps(doc, indent=2) + "\n")
        (tmp / "table.md").write_text(markdown_table(t) + "\n" + seeds_note(study) + "\n")
