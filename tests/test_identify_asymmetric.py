"""`bcfe identify --asymmetric` → `bcfe fit-bound --model asymmetric` → bcfe.toml and the
feed-forward with the per-direction static model."""
from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np
import pytest

import synthlogs as S
from bcfe_cli._common import run_guarded
from bcfe_cli.main import app

POS = {"Fc": 1.2, "Fv1": 1.5, "Fv2": 0.4}
NEG = {"Fc": 0.8, "Fv1": 2.0, "Fv2": 0.3}


def _asymmetric_sweep():
    from bcfe_tools.friction import static_friction

    f = S.sweep(seed=4)
    v = np.gradient(f["q_spin"].to_numpy(), f["t"].to_numpy())
    pos = static_friction(v, POS["Fc"], POS["Fv1"], POS["Fv2"])
    neg = static_friction(v, NEG["Fc"], NEG["Fv1"], NEG["Fv2"])
    f["tau_spin"] = f["tau_spin"] - S.true_friction(v) + np.where(v > 0, pos, neg)
    return f


def test_per_direction_parameters_are_recovered(tmp_path, capsys):
    """Different friction in each direction: --asymmetric recovers both sides within 3 %, and
    the residual column of the asymmetric model is written."""
    import pandas as pd

    path = tmp_path / "asym.csv"
    _asymmetric_sweep().to_csv(path, index=False)
    out = Path(tempfile.mkdtemp(dir=tmp_path)) / "out"
    capsys.readouterr()
    assert run_guarded(app, ["identify", "--log", str(path), "--robot", str(S.WHEEL), "--out", str(out), "--json",
                             "--asymmetric"]) == 0
    j = json.loads(capsys.readouterr().out)["joints"]["spin"]
    for side, want in (("pos", POS), ("neg", NEG)):
        for k, w in want.items():
            assert abs(j["asymmetric"][f"{k}_{side}"] - w) <= 0.03 * w, (k, side)
    r = pd.read_parquet(out / "residuals.parquet")
    r = r[~r["settling"]]
    rms_asym = np.sqrt(np.mean((r["friction"] - r["model_asymmetric"]) ** 2))
    assert rms_asym < 0.05
    assert np.sqrt(np.mean((r["friction"] - r["model_static"]) ** 2)) > 3 * rms_asym  # the symmetric model cannot


@pytest.mark.slow
def test_asymmetric_model_reaches_the_config_and_the_feedforward(tmp_path):
    """A short Indy7 sweep with --asymmetric, fit-bound --model asymmetric: bcfe.toml holds the
    per-direction model for the joint and the feed-forward evaluates it."""
    from bcfe_tools.config import load_config
    from bcfe_tools.friction import MODELS

    ident = tmp_path / "identify"
    assert run_guarded(app, ["identify", "--joints", "joint5", "--speeds", "6", "--plateau-s", "0.6", "--centres",
                             "1", "--workers", "1", "--seed", "1", "--asymmetric", "--out", str(ident)]) == 0
    doc = json.loads((ident / "identification.json").read_text())["joints"]["joint5"]
    fb = tmp_path / "fit-bound"
    assert run_guarded(app, ["fit-bound", str(ident), "--model", "asymmetric", "--no-plots", "--out", str(fb)]) == 0
    cfg = load_config(fb / "bcfe.toml")
    p = cfg.friction["joint5"]
    assert p.model is MODELS["asymmetric"]
    for k, v in doc["asymmetric"].items():
        assert abs(getattr(p, k) - v) <= 1e-9 * max(abs(v), 1)
    v = np.array([0.5, -0.5])
    tau = np.asarray(p.steady_state(v), float)
    assert tau[0] > 0 > tau[1] and abs(tau[0] - (p.Fc_pos + p.Fv1_pos * (1 - np.exp(-0.5 / p.Fv2_pos)))) < 1e-9


def test_trajectory_mode_fits_per_direction_parameters(tmp_path, capsys):
    """A Fourier excitation (no plateaus) with different friction each way: --method
    trajectory --asymmetric recovers both sides' curves within 1 % over the excited speeds
    (measured: 0.05 %), and fit-bound --model asymmetric carries them into bcfe.toml."""
    import pandas as pd
    from bcfe_tools.friction import MODELS, static_friction

    f = S.fourier(seed=5, duration=20.0, amplitude=1.5)
    v = np.gradient(f["q_spin"].to_numpy(), f["t"].to_numpy())
    pos = static_friction(v, POS["Fc"], POS["Fv1"], POS["Fv2"])
    neg = static_friction(v, NEG["Fc"], NEG["Fv1"], NEG["Fv2"])
    f["tau_spin"] = f["tau_spin"] - S.true_friction(v) + np.where(v > 0, pos, neg)
    path = tmp_path / "asym_fourier.csv"
    f.to_csv(path, index=False)
    out = Path(tempfile.mkdtemp(dir=tmp_path)) / "out"
    capsys.readouterr()
    assert run_guarded(app, ["identify", "--log", str(path), "--robot", str(S.WHEEL), "--out", str(out), "--json",
                             "--method", "trajectory", "--asymmetric"]) == 0
    j = json.loads(capsys.readouterr().out)["joints"]["spin"]
    assert j["method"] == "trajectory" and not any("not supported" in w for w in j["warnings"])
    speeds = np.geomspace(0.05, 1.2, 20)
    got = MODELS["asymmetric"].steady_state(np.concatenate([speeds, -speeds]), j["asymmetric"])
    want = np.concatenate([static_friction(speeds, POS["Fc"], POS["Fv1"], POS["Fv2"]),
                           -static_friction(speeds, NEG["Fc"], NEG["Fv1"], NEG["Fv2"])])
    assert np.max(np.abs(got - want) / np.abs(want)) < 0.01
    r = pd.read_parquet(out / "residuals.parquet")
    rms_asym = np.sqrt(np.mean((r["friction"] - r["model_asymmetric"]) ** 2))
    assert rms_asym < 0.5 * np.sqrt(np.mean((r["friction"] - r["model_static"]) ** 2))
    from bcfe_tools.config import load_config

    fb = tmp_path / "fit-bound"
    assert run_guarded(app, ["fit-bound", str(out), "--model", "asymmetric", "--no-plots", "--out", str(fb)]) == 0
    p = load_config(fb / "bcfe.toml").friction["spin"]
    assert p.model is MODELS["asymmetric"] and p.as_dict() == pytest.approx(j["asymmetric"], rel=1e-12)
