"""Many runs at once: tuning the compensation bound on the tracking–compliance Pareto front.

    from bcfe_tools.studies.tune import run_study
    study = run_study("runs/<stamp>/fit-bound", seeds=3)     # what `bcfe tune` does

Modules: :mod:`.candidates` (families of bounds from one identification, each a bcfe.toml),
:mod:`.adapter` (the one function that calls the scenario layer), :mod:`.objectives`
(per-run objectives and their statistics over seeds), :mod:`.pareto` (front, knee, choice),
:mod:`.cache` (finished runs on disk, keyed by config, scenario, seed, variation, code),
:mod:`.figure`, :mod:`.report`, :mod:`.tune` (the study). Runs go through
:func:`bcfe_tools.parallel.parallel_map` (local processes or Ray).
See docs/tune.md.
"""
