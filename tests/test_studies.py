"""Study layer pieces on their own: front, knee, choice, push-yield force, seed statistics,
run cache, local engine."""
from __future__ import annotations

import numpy as np
import pytest

from bcfe_tools.errors import RunError
from bcfe_tools.plant.scene import Push
from bcfe_tools.studies import pareto
from bcfe_tools.studies.adapter import RunTask, StudyScenarios
from bcfe_tools.studies.cache import RunCache, run_key
from bcfe_tools.parallel import parallel_map
from bcfe_tools.studies.objectives import interval_confidence, over_seeds, push_yield_force


def test_front_mask_keeps_only_non_dominated_points():
    """A point beaten in both objectives by another is off the front; the trade-off points stay."""
    P = np.array([[1.0, 5.0], [2.0, 3.0], [3.0, 1.0], [2.5, 3.5], [3.0, 1.0]])
    assert pareto.front_mask(P).tolist() == [True, True, True, False, False]


def test_knee_is_the_bulge_of_a_convex_front():
    """On an L-shaped front the corner is the knee."""
    P = np.array([[0.0, 10.0], [1.0, 1.0], [10.0, 0.0], [5.0, 0.5]])
    m = pareto.front_mask(P)
    assert pareto.knee_index(P, m) == 1


def test_dominated_by_names_the_dominating_point_and_the_gap():
    """A dominated point reports the front point that beats it and by how much in each objective."""
    P = np.array([[1.0, 5.0], [2.0, 3.0], [2.5, 3.5]])
    m = pareto.front_mask(P)
    d = pareto.dominated_by(P, m, 2)
    assert d.by == 1 and d.d_tracking == pytest.approx(0.5) and d.d_force == pytest.approx(0.5)
    assert pareto.dominated_by(P, m, 0) is None


def test_choice_meets_the_requirement_at_the_interval_top():
    """--max-force picks the best tracking whose upper force is below the limit, not its median."""
    P = np.array([[1.0, 50.0], [2.0, 30.0], [3.0, 10.0]])
    U = P + np.array([0.0, 5.0])
    names = ["a", "b", "c"]
    ok = np.ones(3, dtype=bool)
    assert pareto.choose(P, U, pareto.front_mask(P), names, ok, max_force=34.0).index == 2
    assert pareto.choose(P, U, pareto.front_mask(P), names, ok, max_force=36.0).index == 1
    assert pareto.choose(P, U, pareto.front_mask(P), names, ok, max_tracking=2.5).index == 1
    with pytest.raises(RunError, match="no candidate meets peak plate force <= 5 N"):
        pareto.choose(P, U, pareto.front_mask(P), names, ok, max_force=5.0)


def test_push_yield_force_reads_the_ramp_at_10_mm():
    """A TCP moving 1 mm per N of a ramping push yields 10 mm at 10 N (independent linear model)."""
    push = Push(t_start=1.0, duration=4.0, force=np.array([0.0, 30.0, -40.0]), ramp=2.0)  # peak 50 N
    t = np.arange(0.0, 5.0, 1e-3)
    F = 50.0 * np.clip((t - 1.0) / 2.0, 0.0, 1.0)
    p = np.zeros((len(t), 3))
    p[:, 1] = 1e-3 * F
    y = push_yield_force(t, p, np.zeros_like(p), push)
    assert not y.censored and y.force_n == pytest.approx(10.0, abs=0.05)
    stiff = push_yield_force(t, p * 0.1, np.zeros_like(p), push)  # 5 mm at the peak
    assert stiff.censored and stiff.force_n == pytest.approx(50.0)


def test_seed_statistics_median_and_range():
    """Median and [min, max] over seeds; the range's confidence for the median is 1 − 2·0.5^n."""
    s = over_seeds([3.0, 1.0, 2.0])
    assert (s.median, s.lo, s.hi, s.n) == (2.0, 1.0, 3.0, 3)
    assert interval_confidence(2) == pytest.approx(0.5) and interval_confidence(5) == pytest.approx(0.9375)


def _task(**kw):
    base = dict(candidate="a", config_toml='robot = "indy7"\n[bound]\n', mode="bounded", scenario="exp1", seed=0)
    return RunTask(**{**base, **kw})


def test_run_key_changes_with_every_part_of_a_run():
    """Seed, scenario, mode, options, variation and config content each change the key; provenance does not."""
    k = run_key(_task())
    assert run_key(_task()) == k
    assert run_key(_task(config_toml='robot = "indy7"\n[bound]\n[provenance]\nx = 1\n')) == k
    for other in (_task(seed=1), _task(scenario="exp2"), _task(mode="nric"), _task(options=StudyScenarios(speed=0.1)),
                  _task(variation=(("payload", 1.0),)), _task(config_toml='robot = "indy7"\n[bound]\nx = 1\n')):
        assert run_key(other) != k


def test_cache_round_trip_ignores_partial_files(tmp_path):
    """A stored result reads back; a half-written (corrupt) entry counts as missing."""
    c = RunCache(tmp_path)
    c.put("ab" * 32, {"x": 1.5})
    assert c.get("ab" * 32) == {"x": 1.5} and len(c) == 1
    (tmp_path / "cd").mkdir()
    (tmp_path / "cd" / f"{'cd' * 32}.json").write_text('{"x": ')
    assert c.get("cd" * 32) is None
    assert RunCache(None).get("ab" * 32) is None


def _square(x):
    return x * x


def test_parallel_map_hands_over_each_result_as_it_finishes():
    """on_result sees every item's result once, under its index, with one worker and with two."""
    items = list(range(7))
    for workers in (1, 2):
        got = {}
        out = parallel_map(_square, items, workers=workers, on_result=lambda i, r: got.setdefault(i, r))
        assert out == [i * i for i in items] and got == {i: i * i for i in items}


def test_parallel_map_rejects_address_without_ray():
    """--address with the local engine is refused with the option named."""
    with pytest.raises(RunError, match="--address"):
        parallel_map(_square, [1], address="x:1")
