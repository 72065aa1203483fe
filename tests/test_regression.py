"""Results regression: a short identify → fit-bound → run chain on the bundled Indy7 gives the
stored numbers (identified parameters and standard errors, bound tables, scenario metrics).

The numbers live in tests/data/regression/expected.json, written by
tests/data/regression/make_regression.py. A refactor must leave them unchanged to rtol 1e-9.
An intentional physics (or identification, bound, controller) change regenerates the file with
``python tests/data/regression/make_regression.py`` and says why in its commit message.
"""
from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import pytest

HERE = Path(__file__).parent / "data" / "regression"
RTOL = 1e-9


def _load_script():
    spec = importlib.util.spec_from_file_location("make_regression", HERE / "make_regression.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _diff(got, want, path: str, out: list[str]) -> None:
    if isinstance(want, dict):
        if not isinstance(got, dict) or set(got) != set(want):
            out.append(f"{path}: keys {sorted(got) if isinstance(got, dict) else type(got).__name__} "
                       f"!= {sorted(want)}")
            return
        for k in want:
            _diff(got[k], want[k], f"{path}.{k}", out)
    elif isinstance(want, list):
        if not isinstance(got, list) or len(got) != len(want):
            out.append(f"{path}: {got!r} != {want!r}")
            return
        for i, (g, w) in enumerate(zip(got, want)):
            _diff(g, w, f"{path}[{i}]", out)
    elif isinstance(want, float) and not isinstance(want, bool):
        if not (isinstance(got, (int, float)) and math.isclose(got, want, rel_tol=RTOL, abs_tol=1e-300)):
            out.append(f"{path}: {got!r} != {want!r}")
    elif got != want:
        out.append(f"{path}: {got!r} != {want!r}")


@pytest.fixture(scope="module")
def fresh(tmp_path_factory):
    return _load_script().chain()


def test_chain_reproduces_the_stored_numbers(fresh):
    """Every stored number (identified parameters, bounds, metrics) is reproduced to 1e-9.

    Only with the OpenBLAS kernels and numpy SIMD loops the file was made with
    (tests/blas_kernels.py pins both): others round differently and the closed loop amplifies
    it (up to 2e-3 relative)."""
    want = json.loads((HERE / "expected.json").read_text())
    got = json.loads(json.dumps(fresh))  # same JSON round trip as the stored file
    assert got.get("blas_cores") == want.get("blas_cores"), (
        f"OpenBLAS kernels {got.get('blas_cores')} differ from the stored file's {want.get('blas_cores')}: "
        "run with OPENBLAS_CORETYPE set as tests/blas_kernels.py does (set before numpy loads)")
    assert got.get("numpy_simd") == want.get("numpy_simd"), (
        f"numpy's SIMD dispatch targets {got.get('numpy_simd')} differ from the stored file's "
        f"{want.get('numpy_simd')}: run with NPY_DISABLE_CPU_FEATURES set as tests/blas_kernels.py "
        "does, on a CPU with AVX2 and FMA, and the numpy version the file was made with")
    problems: list[str] = []
    _diff(got, want, "expected", problems)
    assert not problems, f"{len(problems)} differences, first: " + "; ".join(problems[:8])


def test_the_comparison_can_fail(fresh):
    """A change in the 10th significant digit of one identified parameter is caught."""
    want = json.loads((HERE / "expected.json").read_text())
    got = json.loads(json.dumps(fresh))
    j = next(iter(got["identify"]["joints"]))
    got["identify"]["joints"][j]["static"]["Fc"] *= 1 + 1e-8
    problems: list[str] = []
    _diff(got, want, "expected", problems)
    assert len(problems) == 1 and "static.Fc" in problems[0]
