"""`bcfe fit-bound` on real sweeps of the simulated plant: held-out coverage on a second seed."""
from __future__ import annotations

import json

import pytest

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app
from bcfe_tools.config import load_config

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory):
    root = tmp_path_factory.mktemp("bounds_real")
    out = {}
    for seed in (3, 4):  # one joint, default sweep design: about 6 s each on this machine
        folder = root / f"identify-{seed}"
        assert run_guarded(app, ["identify", "--joints", "joint3", "--seed", str(seed), "--out", str(folder),
                                 "--workers", "1"]) == 0
        out[seed] = folder
    return root, out


def test_held_out_coverage_real_sweep(sweeps):
    """Fitted on the seed-3 sweep of joint3, the bound covers ≥ 99 % − 1 pp of the seed-4 sweep's residuals."""
    root, ident = sweeps
    out = root / "fit-bound"
    assert run_guarded(app, ["fit-bound", str(ident[3]), "--holdout", str(ident[4]), "--out", str(out),
                             "--no-plots"]) == 0
    summary = json.loads((out / "bounds.json").read_text())
    assert summary["held_out"]["joint3"]["coverage"] >= 0.99 - 0.01
    assert load_config(out / "bcfe.toml").provenance["holdout"]


def test_mean_bound_below_equal_coverage_constant_real_sweep(sweeps):
    """On the real seed-3 sweep of joint3 the mean bound that compensates the sign deficit
    (log-uniform over |q̇|) is below the constant of equal coverage of the demand; the bound that
    leaves the deficit to the nominal plant covers the residual with the exact sign at ≥ 99 %."""
    root, ident = sweeps
    out = root / "fit-bound-2"
    assert run_guarded(app, ["fit-bound", str(ident[3]), "--out", str(out), "--no-plots", "--deficit", "compensate"]) == 0
    j3 = json.loads((out / "bounds.json").read_text())["joints"]["joint3"]
    assert j3["ratio_log"] < 1.0 and j3["ratio_samples"] < 1.0
    out = root / "fit-bound-3"
    assert run_guarded(app, ["fit-bound", str(ident[3]), "--out", str(out), "--no-plots", "--deficit", "nominal"]) == 0
    doc = json.loads((out / "bounds.json").read_text())
    assert doc["provenance"]["deficit"] == "nominal" and doc["joints"]["joint3"]["coverage"] >= 0.99
