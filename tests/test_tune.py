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
from bcfe_tools.studies import evaluation
from bcfe_tools.studies.adapter import StudyScenarios
from bcfe_tools.studies.cache import RunCache
from bcfe_tools.studies.tune import StudySettings, run_study

SPEED = 0.3  # m/s: the rectangle in ~3 s instead of 28 s
#: A short push (a 0.5 s ramp rather than 2 s) to keep the tests short.
OPTIONS = StudyScenarios(speed=SPEED, push_duration=1.0, push_ramp=0.5)
CLI = ["--seeds", "2", "--n-alpha", "2", "--refine", "1", "--families", "alpha,fitted", "--fit-settings", "0.99:1.2",
       "--speed", str(SPEED), "--push-duration", "1", "--push-ramp", "0.5"]

#: The α family alone, no refinement: nric, α = 0, the grid's top and 15 (16 runs), all part of the CLI study.
SMALL = StudySettings(seeds=2, n_alpha=2, refine=0, families=("alpha",), options=OPTIONS)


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
    """`bcfe run --config <chosen>` with the study's options and seeds (study.json's reproduce
    command) gives the chosen front point's objectives, the push force for 10 mm included: the
    same medians, within the intervals."""
    from bcfe_tools.scenarios.runner import run_experiments
    from bcfe_tools.scenarios.trace import fitted_run, ideal_run

    out, _ = study
    t = pd.read_parquet(out / "pareto.parquet")
    c = t[t.chosen].iloc[0]
    cmd, probe = json.loads((out / "study.json").read_text())["reproduce"]
    args = cmd.split()[1:]
    assert args[:3] == ["run", "--config", str(out)] and "--push-ramp" in args and "--seeds" in args
    # Exp2 from the command line as printed (--mode bounded: alpha = 15 and the config's bound)
    code = run_guarded(app, args + ["--scenario", "exp2", "--no-traces", "--out", str(tmp_path / "exp2")])
    assert code == 0
    got = {e["run"]: e for e in json.loads((tmp_path / "exp2" / "metrics.json").read_text())["runs"]}["bounded-fitted"]
    # Exp1: the same call for the config's bound only (--mode bounded would add four constant bounds)
    exp1 = run_experiments([ideal_run("exp1"), fitted_run("exp1")], config=out, out=tmp_path / "exp1", seeds=2,
                           save_traces=False, speed=SPEED)
    got["rms_position_error_m"] = next(e for e in exp1.entries if e["run"] == "bounded-fitted")["rms_position_error_m"]
    for key, metric in (("tracking_rms_m", "rms_position_error_m"), ("peak_plate_force_n", "peak_plate_force_n"),
                        ("push_force_10mm_n", "push_force_10mm_n"), ("free_rms_m", "rms_position_error_free_m")):
        tol = 1e-9 * max(1.0, abs(c[key]))
        assert got[metric] == pytest.approx(c[key], rel=1e-9), key
        assert c[f"{key}_lo"] - tol <= got[metric] <= c[f"{key}_hi"] + tol, key
    assert bool(got["push_force_10mm_censored"]) == bool(c["push_force_10mm_censored"])
    # the return: Exp2 with `bcfe run`'s own push (the probe's command: no push options), its latest seed
    pargs = probe.split()[1:]
    assert pargs[pargs.index("--scenario") + 1] == "exp2" and not any(a.startswith("--push") for a in pargs)
    assert run_guarded(app, pargs + ["--no-traces", "--out", str(tmp_path / "probe")]) == 0
    got = {e["run"]: e for e in json.loads((tmp_path / "probe" / "metrics.json").read_text())["runs"]}["bounded-fitted"]
    latest = float("inf") if got["return_time_s"] is None else max(got["return_time_s_ci"] or [got["return_time_s"]])
    assert latest == pytest.approx(c["return_time_s_worst"], rel=1e-9) and bool(c["returns"]) == (latest <= 0.3)


def test_variations_are_bcfe_runs_robustness_options(fb, tmp_path):
    """A study run under --friction-scale 1.5 is `bcfe run --friction-scale 1.5`'s run (same number)
    and differs from the nominal one; a variation's runs are cached under their own keys."""
    from bcfe_tools.config import load_config
    from bcfe_tools.scenarios.runner import run_experiments
    from bcfe_tools.scenarios.trace import fitted_run, ideal_run
    from bcfe_tools.studies.adapter import RunTask, Variation, run_scenario
    from bcfe_tools.studies.candidates import config_text
    from bcfe_tools.studies.cache import run_key

    toml = config_text(load_config(fb / "bcfe.toml"))
    v = Variation(friction_scale=1.5)
    task = RunTask("fb", toml, "bounded", "exp1", 1, OPTIONS, variation=v.pairs)
    nominal = RunTask("fb", toml, "bounded", "exp1", 1, OPTIONS)
    assert run_key(task) != run_key(nominal)
    got = run_scenario(task)["tracking_rms_m"]
    assert got != run_scenario(nominal)["tracking_rms_m"]
    ref = run_experiments([ideal_run("exp1"), fitted_run("exp1")], config=fb, out=tmp_path / "run", seed=1, seeds=1,
                          save_traces=False, speed=SPEED, friction_scale=1.5)
    assert got == pytest.approx(ref.entries[0]["rms_position_error_m"], rel=1e-12)


def test_objectives_are_over_seeds_and_variations(fb):
    """A row's objective is the median and range over every seed and variation; each variation's
    median over seeds is in its own column."""
    from bcfe_tools.studies.adapter import NOMINAL, Variation
    from bcfe_tools.studies.candidates import alpha_candidate
    from bcfe_tools.config import load_config

    v = Variation(payload_kg=2.0)
    s = StudySettings(seeds=3, variations=(NOMINAL, v))
    runner = evaluation.CandidateRuns(s, RunCache(None), 1, "local", None, None)
    c = alpha_candidate(load_config(fb / "bcfe.toml"), 15.0)
    vals = {NOMINAL: [1.0, 2.0, 3.0], v: [10.0, 20.0, 40.0]}
    for var, xs in vals.items():
        for seed, x in enumerate(xs):
            runner.results[(c.name, "exp1", seed, var)] = {"tracking_rms_m": x, "fault_ticks": 0}
            runner.results[(c.name, "exp2", seed, var)] = {"peak_plate_force_n": 100 + x, "free_rms_m": x,
                                                           "push_force_10mm_n": x, "push_force_10mm_censored": seed == 2,
                                                           "fault_ticks": int(x == 40.0)}
            runner.results[(c.name, "exp2:own-options", seed, var)] = {"return_time_s": None if x == 20.0 else 0.1 * x,
                                                                       "fault_ticks": 0}
    r = runner.row(c)
    assert (r["tracking_rms_m"], r["tracking_rms_m_lo"], r["tracking_rms_m_hi"]) == (6.5, 1.0, 40.0)
    assert (r["tracking_rms_m@nominal"], r["tracking_rms_m@p2-f1-e0_hi"]) == (2.0, 40.0)
    assert r["peak_plate_force_n@p2-f1-e0"] == 120.0 and r["push_force_10mm_censored"] and r["fault_ticks"] == 1
    assert r["n_seeds"] == 3 and r["n_variations"] == 2
    # one run never came back after the push: the candidate's worst return is never, and it fails the requirement
    assert r["return_time_s_worst"] == float("inf") and not r["returns"]


def test_tune_resumes_after_an_interruption(fb, study, tmp_path, monkeypatch):
    """Interrupted after 6 runs, a re-run reuses those 6, computes the rest, and gives the table of an
    uninterrupted study; a third run takes everything from the cache."""
    real = evaluation.run_scenario
    calls = {"n": 0}

    def flaky(task):
        calls["n"] += 1
        if calls["n"] == 7:
            raise KeyboardInterrupt
        return real(task)

    monkeypatch.setattr(evaluation, "run_scenario", flaky)
    cache = tmp_path / "cache"
    with pytest.raises(KeyboardInterrupt):
        run_study(fb, tmp_path / "a", SMALL, cache=cache)
    assert len(RunCache(cache)) == 6 and not (tmp_path / "a").exists()
    monkeypatch.setattr(evaluation, "run_scenario", real)
    resumed = run_study(fb, tmp_path / "b", SMALL, cache=cache)
    assert resumed.n_cached == 6 and resumed.n_runs > 6
    ref = run_study(fb, tmp_path / "ref", SMALL, cache=study[1])  # the CLI study's uninterrupted runs
    assert ref.n_cached == ref.n_runs
    pd.testing.assert_frame_equal(resumed.table, ref.table)
    again = run_study(fb, tmp_path / "c", SMALL, cache=cache)
    assert again.n_cached == again.n_runs == resumed.n_runs


def test_ray_engine_matches_local(fb, study, tmp_path, one_ray_instance):
    """The same study on a local Ray instance (2 CPUs, no network) gives exactly the local engine's table."""
    import ray  # in the test extra, so CI runs this test

    s = SMALL
    local = run_study(fb, tmp_path / "local", s, workers=1, cache=study[1])  # the local runs, from the CLI study
    from bcfe_tools.parallel import local_ray_auth

    local_ray_auth()  # the process's token, as bcfe's own instances use (Ray keeps a process's first token)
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


def _fake_run(task):
    """A stand-in for a run: a strict trade-off in the bound's mean level L (tracking 1/(1+L),
    force L), so every candidate is on the front and every family gets refined."""
    import tomllib

    doc = tomllib.loads(task.config_toml)
    vals = [v for b in doc["bound"].values() for v in b["value"]]
    L = 1e3 if task.mode == "nric" else float(np.mean(vals)) + 1e-3 * float(np.ptp(vals))
    if task.scenario == "exp1":
        return {"tracking_rms_m": 1e-3 / (1.0 + L), "fault_ticks": 0, "peak_abs_tau_a_n_m": [20.0] * 6}
    return {"peak_plate_force_n": 100.0 + L, "free_rms_m": 1e-3, "push_force_10mm_n": L,
            "push_force_10mm_censored": False, "return_time_s": 0.1, "fault_ticks": 0}


def test_refinement_reaches_every_family(fb, tmp_path, monkeypatch):
    """With every family on the front, one refinement round adds constant, fitted (new coverage or
    margin) and scaled (new group scales) candidates, each marked with its round."""
    monkeypatch.setattr(evaluation, "run_scenario", _fake_run)
    s = StudySettings(seeds=1, n_alpha=3, refine=1, fit_settings=((0.95, 1.0), (0.99, 1.2)), options=OPTIONS)
    t = run_study(fb, tmp_path / "t", s, cache=None).table
    new = t[t.refine_round == 1]
    assert set(new.family) == {"alpha", "fitted", "scaled"}
    fitted = new[new.family == "fitted"]
    assert not set(zip(fitted.coverage, fitted.margin)) & {(0.95, 1.0), (0.99, 1.2)}
    scaled = new[new.family == "scaled"]
    assert (~scaled.scale_base.isin([0.5, 1.0, 2.0]) | ~scaled.scale_wrist.isin([0.5, 1.0, 2.0])).all()


def _late_below(level: float, never: bool = False):
    """_fake_run whose arm does not come back after the push (1.5 s, or never) for bounds below ``level``."""
    import tomllib

    def run(task):
        r = _fake_run(task)
        if task.scenario == "exp2" and task.mode == "bounded":
            vals = [v for b in tomllib.loads(task.config_toml)["bound"].values() for v in b["value"]]
            if float(np.mean(vals)) < level:
                r["return_time_s"] = None if never else 1.5
        return r

    return run


def test_candidates_left_displaced_by_the_push_are_neither_on_the_front_nor_chosen(fb, tmp_path, monkeypatch):
    """Low bounds that leave the arm off after the push (here 1.5 s or never, the requirement 0.3 s) are
    off the front even where their two objectives are not dominated, the choice is among the others,
    and the table says why; with --max-return-time inf every bounded candidate counts again."""
    s = StudySettings(seeds=1, n_alpha=4, refine=0, families=("alpha",), options=OPTIONS)
    monkeypatch.setattr(evaluation, "run_scenario", _late_below(5.0))
    study = run_study(fb, tmp_path / "t", s, cache=None)
    t = study.table
    bounded = t[t["mode"] == "bounded"]
    late = bounded[bounded.alpha < 5.0]
    assert len(late) >= 1 and len(bounded) > len(late)
    assert (late.return_time_s_worst == 1.5).all() and not late.returns.any() and not late.on_front.any()
    assert bounded[bounded.returns].on_front.all()  # the fake is a strict trade-off: all that return are on it
    assert t[t.chosen].returns.all() and "0.3 s after the push" in study.choice.reason
    md = (tmp_path / "t" / "table.md").read_text()
    assert "no: return" in md and "1.50" in md
    doc = json.loads((tmp_path / "t" / "study.json").read_text())
    assert doc["requirement"]["max_return_s"] == 0.3
    free = run_study(fb, tmp_path / "inf", StudySettings(**{**s.__dict__, "max_return_s": float("inf")}), cache=None)
    assert free.table[free.table["mode"] == "bounded"].on_front.all()
    assert json.loads((tmp_path / "inf" / "study.json").read_text())["requirement"]["max_return_s"] is None


def test_no_candidate_returning_is_one_line(fb, tmp_path, monkeypatch, capsys):
    """When no bounded candidate comes back after the push, tune exits 2 with one line naming the
    requirement and the earliest candidate, and writes nothing; a bad --max-return-time likewise."""
    monkeypatch.setattr(evaluation, "run_scenario", _late_below(1e9, never=True))
    code = run_guarded(app, ["tune", str(fb), "--out", str(tmp_path / "x"), "--no-cache"] + CLI)
    err = capsys.readouterr().err
    assert code == 2 and "no bounded candidate is back within 2 mm" in err and ": never" in err
    assert "--max-return-time" in err and "Traceback" not in err and not (tmp_path / "x").exists()
    code = run_guarded(app, ["tune", str(fb), "--out", str(tmp_path / "y"), "--max-return-time", "-1"] + CLI)
    err = capsys.readouterr().err
    assert code == 2 and "--max-return-time must be a positive number" in err and not (tmp_path / "y").exists()
    from bcfe_tools.studies.objectives import MAX_RETURN_S

    assert run_guarded(app, ["tune", "--help"]) == 0  # the help states the default the study uses
    assert f"default: {MAX_RETURN_S:g} s" in " ".join(capsys.readouterr().out.split())


def test_profile_is_the_robots_and_a_wrong_one_fails_before_any_run(fb, tmp_path, monkeypatch, capsys):
    """Without --profile the study runs the config's robot's bundled profile, as `bcfe run` does, and
    its reproduce commands name it; another arm's profile is refused in one line before any run."""
    from bcfe_tools.config import load_config
    from bcfe_tools.robot import load_robot
    from bcfe_tools.studies.tune import study_profile

    cfg = load_config(fb / "bcfe.toml")
    assert study_profile(load_robot(cfg.robot), cfg, None) == f"{cfg.robot}_default"

    def no_run(task):
        raise AssertionError("a run started")

    monkeypatch.setattr(evaluation, "run_scenario", no_run)
    code = run_guarded(app, ["tune", str(fb), "--out", str(tmp_path / "x"), "--no-cache", "--profile", "ur5_default"]
                       + CLI)
    err = capsys.readouterr().err
    assert code == 2 and "ur5_default.toml: key 'joints'" in err and "Traceback" not in err
    assert not (tmp_path / "x").exists()
    monkeypatch.setattr(evaluation, "run_scenario", _fake_run)
    s = StudySettings(seeds=1, n_alpha=2, refine=0, families=("alpha",), options=OPTIONS)
    study = run_study(fb, tmp_path / "t", s, cache=None)
    assert study.settings.profile == f"{cfg.robot}_default"
    doc = json.loads((tmp_path / "t" / "study.json").read_text())
    assert doc["profile"] == f"{cfg.robot}_default"
    assert all(f"--profile {cfg.robot}_default" in c for c in doc["reproduce"])
