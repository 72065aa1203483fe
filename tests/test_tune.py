"""`bcfe tune` on a tiny study (synthetic identification, fast rectangle, 2 seeds): outputs,
reproduction by `bcfe run`, cache resume after an interruption, Ray against local."""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app
from bcfe_tools.bounds.pipeline import fit_bounds
from bcfe_tools.bounds.synthetic import write_identify_folder
from bcfe_tools.studies import tune as tune_mod
from bcfe_tools.studies.adapter import StudyScenarios
from bcfe_tools.studies.cache import RunCache
from bcfe_tools.studies.tune import StudySettings, run_study

SPEED = 0.3  # m/s: the rectangle in ~3 s instead of 14.5 s
CLI = ["--seeds", "2", "--n-alpha", "2", "--refine", "1", "--families", "alpha,fitted", "--fit-settings", "0.99:1.2",
       "--speed", str(SPEED)]

#: The α family alone, no refinement: nric, α = 0, the grid's top and 15 (16 runs), all part of the CLI study.
SMALL = StudySettings(seeds=2, n_alpha=2, refine=0, families=("alpha",), options=StudyScenarios(speed=SPEED))


@pytest.fixture(scope="module")
def fb(tmp_path_factory):
    """A fit-bound folder from a synthetic identification of two joints."""
    root = tmp_path_factory.mktemp("tune")
    ident = write_identify_folder(root / "identify", joints=("joint0", "joint3"))
    return fit_bounds(ident, out=root / "fit-bound", plots=False).out


@pytest.fixture(scope="module")
def study(fb, tmp_path_factory):
    """`bcfe tune` run once from the command line; (output folder, its cache folder, stdout)."""
    root = tmp_path_factory.mktemp("tune-out")
    out, cache = root / "tune", root / "cache"
    code = run_guarded(app, ["tune", str(fb), "--out", str(out), "--cache-dir", str(cache)] + CLI)
    assert code == 0
    return out, cache


def test_tune_writes_front_figure_and_chosen_config(study):
    """pareto.parquet holds every candidate with medians and intervals; the chosen config is a front point."""
    out, _ = study
    for f in ("pareto.parquet", "pareto.png", "bcfe.toml", "table.md", "study.json"):
        assert (out / f).is_file(), f
    t = pd.read_parquet(out / "pareto.parquet")
    assert {"nric", "a0", "a15", "fit-c0.99-m1.2"} <= set(t.candidate)
    assert t.chosen.sum() == 1 and bool(t[t.chosen].on_front.iloc[0])
    assert t.fit_bound.sum() == 1 and t.paper_alpha.sum() == 1
    for k in ("tracking_rms_m", "peak_plate_force_n", "push_force_10mm_n", "free_rms_m"):
        assert np.all(t[f"{k}_lo"] <= t[k]) and np.all(t[k] <= t[f"{k}_hi"]) and np.all(np.isfinite(t[k]))
    # the refinement added α values between the coarse ones
    assert (t.family == "alpha").sum() > 3
    doc = json.loads((out / "study.json").read_text())
    assert doc["chosen"] == t[t.chosen].candidate.iloc[0] and "knee" in doc["reason"]
    # unbounded NRIC presses hardest: the α = 0 end of the grid and nric bracket the front
    assert t[t.candidate == "nric"].peak_plate_force_n.iloc[0] >= t.peak_plate_force_n.max() - 1e-9


def test_bcfe_run_reproduces_the_chosen_point(study, tmp_path):
    """`bcfe run --config <chosen>` gives the chosen front point's tracking and plate force within its interval."""
    out, _ = study
    t = pd.read_parquet(out / "pareto.parquet")
    c = t[t.chosen].iloc[0]
    code = run_guarded(app, ["run", "--config", str(out), "--mode", "bounded", "--speed", str(SPEED),
                             "--no-traces", "--out", str(tmp_path / "run")])
    assert code == 0
    runs = json.loads((tmp_path / "run" / "metrics.json").read_text())["runs"]
    got = {e["scenario"]: e for e in runs if e["run"] == "bounded-fitted"}
    for key, metric, scen in (("tracking_rms_m", "rms_position_error_m", "exp1"),
                              ("peak_plate_force_n", "peak_plate_force_n", "exp2")):
        tol = 1e-9 * max(1.0, abs(c[key]))
        assert c[f"{key}_lo"] - tol <= got[scen][metric] <= c[f"{key}_hi"] + tol, key


def test_tune_resumes_after_an_interruption(fb, study, tmp_path, monkeypatch):
    """Interrupted after 6 runs, a re-run reuses those 6, computes the rest, and gives the table of an
    uninterrupted study; a third run takes everything from the cache."""
    real = tune_mod.run_scenario
    calls = {"n": 0}

    def flaky(task):
        calls["n"] += 1
        if calls["n"] == 7:
            raise KeyboardInterrupt
        return real(task)

    monkeypatch.setattr(tune_mod, "run_scenario", flaky)
    cache = tmp_path / "cache"
    with pytest.raises(KeyboardInterrupt):
        run_study(fb, tmp_path / "a", SMALL, cache=cache)
    assert len(RunCache(cache)) == 6 and not (tmp_path / "a").exists()
    monkeypatch.setattr(tune_mod, "run_scenario", real)
    resumed = run_study(fb, tmp_path / "b", SMALL, cache=cache)
    assert resumed.n_cached == 6 and resumed.n_runs > 6
    ref = run_study(fb, tmp_path / "ref", SMALL, cache=study[1])  # the CLI study's uninterrupted runs
    assert ref.n_cached == ref.n_runs
    pd.testing.assert_frame_equal(resumed.table, ref.table)
    again = run_study(fb, tmp_path / "c", SMALL, cache=cache)
    assert again.n_cached == again.n_runs == resumed.n_runs


def test_ray_engine_matches_local(fb, study, tmp_path):
    """The same study on a local Ray instance (2 CPUs, no network) gives exactly the local engine's table."""
    import ray  # in the test extra, so CI runs this test

    s = SMALL
    local = run_study(fb, tmp_path / "local", s, workers=1, cache=study[1])  # the local runs, from the CLI study
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        remote = run_study(fb, tmp_path / "ray", s, engine="ray", cache=None)
    finally:
        ray.shutdown()
    pd.testing.assert_frame_equal(local.table, remote.table)
    assert local.choice == remote.choice
    assert local.n_cached == local.n_runs and remote.n_cached == 0


def test_tune_bad_requirement_is_one_line(fb, study, tmp_path, capsys):
    """An impossible --max-force exits 2 with one line naming the requirement and the nearest candidate."""
    code = run_guarded(app, ["tune", str(fb), "--out", str(tmp_path / "x"), "--cache-dir", str(study[1]),
                             "--max-force", "0.001"] + CLI)
    err = capsys.readouterr().err
    assert code == 2 and "no candidate meets peak plate force <= 0.001 N" in err and "Traceback" not in err
    assert not (tmp_path / "x").exists()
