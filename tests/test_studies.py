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
from bcfe_tools.scenarios.metrics import push_yield
from bcfe_tools.studies.objectives import interval_confidence, over_seeds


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
    y = push_yield(t, p, np.zeros_like(p), push.t_start, push.ramp, float(np.linalg.norm(push.force)))
    assert not y.push_force_10mm_censored and y.push_force_10mm_n == pytest.approx(10.0, abs=0.05)
    stiff = push_yield(t, p * 0.1, np.zeros_like(p), push.t_start, push.ramp, 50.0)  # 5 mm at the peak
    assert stiff.push_force_10mm_censored and stiff.push_force_10mm_n == pytest.approx(50.0)


def test_variations_grid_labels_and_checks():
    """Every combination once; the nominal plant has no pairs (its cache key is the one without
    variations); `bcfe run`'s range checks refuse a bad value naming the option."""
    from bcfe_tools.studies.adapter import NOMINAL, Variation
    from bcfe_tools.studies.parsing import parse_list, variation_grid

    g = variation_grid(parse_list("0,3.5", "--payload"), (1.0, 1.5), (0.0,))
    assert len(g) == 4 and g[0] == NOMINAL and NOMINAL.pairs == () and NOMINAL.label == "nominal"
    v = Variation(3.5, 1.5, 0.0)
    assert v in g and v.pairs == (("payload_kg", 3.5), ("friction_scale", 1.5)) and v.label == "p3.5-f1.5-e0"
    assert v.run_options() == ["--payload", "3.5", "--friction-scale", "1.5"]
    assert run_key(_task(variation=v.pairs)) != run_key(_task()) == run_key(_task(variation=NOMINAL.pairs))
    with pytest.raises(RunError, match="--friction-scale"):
        variation_grid((0.0,), (0.0,), (0.0,))
    with pytest.raises(RunError, match="--payload 'x'"):
        parse_list("x", "--payload")


def test_code_version_leaves_out_only_modules_a_run_does_not_import():
    """No module outside NOT_IN_A_RUN imports one inside it, so a run's code is all in the code version."""
    import ast
    from pathlib import Path

    import bcfe_tools
    from bcfe_tools.studies.cache import NOT_IN_A_RUN

    root = Path(bcfe_tools.__file__).parent
    excluded = {"bcfe_tools." + m[:-3].replace("/", ".") for m in NOT_IN_A_RUN}
    excluded.discard("bcfe_tools.studies.__init__")
    assert all((root / m).is_file() for m in NOT_IN_A_RUN)
    for p in root.rglob("*.py"):
        if p.relative_to(root).as_posix() in NOT_IN_A_RUN:
            continue
        for node in ast.walk(ast.parse(p.read_text())):
            names = [node.module or ""] if isinstance(node, ast.ImportFrom) else (
                [a.name for a in node.names] if isinstance(node, ast.Import) else [])
            if isinstance(node, ast.ImportFrom) and node.module == "bcfe_tools.studies":
                names += [f"bcfe_tools.studies.{a.name}" for a in node.names]
            assert not excluded & set(names), f"{p} imports {excluded & set(names)}"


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
                  _task(variation=(("payload_kg", 1.0),)), _task(config_toml='robot = "indy7"\n[bound]\nx = 1\n')):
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


def _table(rows):
    import pandas as pd

    cols = ["candidate", "family", "alpha", "coverage", "margin", "scale_base", "scale_wrist", "on_front"]
    return pd.DataFrame([dict(zip(cols, r)) for r in rows])


def test_refinement_adds_midpoints_next_to_front_points_of_every_family():
    """α, fitted coverage/margin and group scales each get the midpoints between a front point and
    its neighbours on each axis (coverage in −log10(1 − c), scales in log2); off-front points and
    gaps below the smallest one get none."""
    from bcfe_tools.studies import refine

    nan = float("nan")
    t = _table([
        ("a0", "alpha", 0.0, nan, nan, nan, nan, False), ("a4", "alpha", 4.0, nan, nan, nan, nan, True),
        ("a8", "alpha", 8.0, nan, nan, nan, nan, False), ("a8.3", "alpha", 8.3, nan, nan, nan, nan, True),
        ("a20", "alpha", 20.0, nan, nan, nan, nan, False),
        ("f1", "fitted", nan, 0.95, 1.0, nan, nan, True), ("f2", "fitted", nan, 0.99, 1.2, nan, nan, False),
        ("f3", "fitted", nan, 0.999, 1.5, nan, nan, False),
        ("f2-b0.5-w1", "scaled", nan, 0.99, 1.2, 0.5, 1.0, True), ("f2-b2-w2", "scaled", nan, 0.99, 1.2, 2.0, 2.0, False),
        ("f2-b1-w0.5", "scaled", nan, 0.99, 1.2, 1.0, 0.5, False)])
    # a4: 2 and 6; a8.3: 8.3-8 < 0.5 (none below), 14.15 above
    assert refine.refine_alpha(t) == [2.0, 6.0, 14.15]
    # f1 (0.95, 1): coverage midpoint to 0.99 in -log10(1-c): 1 - 10**-1.6505 = 0.9776; margin 1 -> 1.1
    assert refine.refine_fitted(t) == [(0.95, 1.1), (0.9776, 1.0)]
    # the front point (0.5, 1): base scale midpoint to 1 (the fitted bound f2 itself) is 2**-0.5; wrist 0.5..1..2
    assert refine.refine_scaled(t, "f2") == [(0.5, 0.707), (0.5, 1.414), (0.707, 1.0)]
    t.loc[:, "on_front"] = False
    assert refine.refine_alpha(t) == [] and refine.refine_fitted(t) == [] and refine.refine_scaled(t, "f2") == []
