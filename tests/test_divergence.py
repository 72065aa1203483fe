"""D6: a run that diverges is not a result: clear error, non-zero exit, strict JSON with null."""
from __future__ import annotations

import json

import numpy as np
import pytest

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app
from bcfe_tools.jsonio import dumps
from bcfe_tools.paths import plant_profile_file
from bcfe_tools.scenarios.divergence import MAX_FAULT_SHARE, divergence, fault_warning
from bcfe_tools.scenarios.trace import Trace, none_run


def _strict(text: str):
    def refuse(c):
        raise ValueError(f"bare {c} is not JSON")
    return json.loads(text, parse_constant=refuse)


@pytest.fixture()
def coarse_profile(tmp_path):
    """The default plant stepping at 0.1 s (MuJoCo went unstable on it before the dt range)."""
    p = tmp_path / "coarse.toml"
    text = plant_profile_file("indy7_default").read_text()
    assert "\ndt = 0.00025 " in text
    p.write_text(text.replace("\ndt = 0.00025 ", "\ndt = 0.1 ", 1))
    return p


RUN = ["run", "--scenario", "exp1", "--mode", "nric", "--duration", "0.3", "--no-traces"]


def test_coarse_plant_step_is_refused_before_running(coarse_profile, tmp_path, capsys):
    """D6/D4: a profile dt of 0.1 s (MuJoCo NaN, RMS ~1 m, exit 0 before) is refused naming the key, exit 2."""
    out = tmp_path / "out"
    assert run_guarded(app, [*RUN, "--profile", str(coarse_profile), "--out", str(out)]) == 2
    err = " ".join(capsys.readouterr().err.split())
    assert "coarse.toml" in err and "'dt'" in err and not out.exists()


def test_unstable_simulation_exits_non_zero_with_strict_json(tmp_path, capsys, monkeypatch):
    """A run in which MuJoCo reports an instability: exit 3, one line naming the run and MuJoCo, strict JSON."""
    from bcfe_tools.plant import Plant

    monkeypatch.setenv("COLUMNS", "200")
    monkeypatch.setattr(Plant, "sim_warnings", lambda self: {"BADQACC": 1})  # as MuJoCo counts it
    out = tmp_path / "out"
    code = run_guarded(app, [*RUN, "--out", str(out)])
    err = " ".join(capsys.readouterr().err.split())
    assert code == 3, err
    assert "Traceback" not in err and err.count("error:") == 1
    assert "exp1/nric" in err and "diverged" in err and "MuJoCo" in err and "BADQACC" in err
    doc = _strict((out / "metrics.json").read_text())
    assert "exp1/nric" in doc["diverged"] and doc["runs"][0]["diverged"]


def test_run_whose_measurements_go_non_finite_exits_non_zero(tmp_path, capsys, monkeypatch):
    """A plant whose measurements turn NaN mid-run: the fault latches and holds, the run is
    marked diverged, exit 3, and metrics.json is strict JSON."""
    from bcfe_tools.plant import Plant

    real_step = Plant.step

    def step(self, tau):
        m = real_step(self, tau)
        if m.t > 0.1 and not self.ideal:
            m.q[:] = np.nan
        return m

    monkeypatch.setenv("COLUMNS", "200")
    monkeypatch.setattr(Plant, "step", step)
    out = tmp_path / "out"
    code = run_guarded(app, [*RUN, "--out", str(out)])
    err = " ".join(capsys.readouterr().err.split())
    assert code == 3 and "fault latched" in err and "non-finite q" in err, err
    doc = _strict((out / "metrics.json").read_text())
    entry = doc["runs"][0]
    assert entry["fault_ticks"] > 100 and "fault latched" in entry["diverged"]


def test_healthy_run_is_not_diverged(tmp_path, monkeypatch):
    """The bundled plant: exit 0, no run marked diverged, no MuJoCo warning in the traces."""
    monkeypatch.setenv("COLUMNS", "200")
    out = tmp_path / "out"
    assert run_guarded(app, ["run", "--scenario", "exp1", "--mode", "nric", "--duration", "0.3", "--no-traces",
                             "--out", str(out)]) == 0
    doc = _strict((out / "metrics.json").read_text())
    assert doc["diverged"] == {} and doc["runs"][0]["diverged"] is None


def _trace(fault: np.ndarray, q_bad: bool = False, sim_warnings=None) -> Trace:
    T, n = len(fault), 6
    z = np.zeros((T, n))
    q = z.copy()
    if q_bad:
        q[-1, 0] = np.nan
    return Trace(spec=none_run("exp1"), joint_names=tuple(f"j{i}" for i in range(n)), seed=0,
                 t=np.arange(T) * 1e-3, q=q, dq=z, tau=z, p=np.zeros((T, 3)), R=np.tile(np.eye(3), (T, 1, 1)),
                 p_des=np.zeros((T, 3)), plate_force=np.zeros(T), tau_a=z, to_real=z, bound=z, fault=fault,
                 sim_warnings=sim_warnings or {})


def test_divergence_conditions():
    """Fault ticks over the share, a MuJoCo warning, a non-finite signal or metric each mean diverged."""
    T = 1000
    few = np.zeros(T, bool)
    few[-int(MAX_FAULT_SHARE * T):] = True
    many = np.zeros(T, bool)
    many[-int(MAX_FAULT_SHARE * T) - 1:] = True
    assert divergence(_trace(np.zeros(T, bool))) is None
    assert divergence(_trace(few)) is None and "latched" in fault_warning(_trace(few))
    assert "fault latched" in divergence(_trace(many))
    assert "BADQACC" in divergence(_trace(np.zeros(T, bool), sim_warnings={"BADQACC": 1}))
    assert "non-finite q" in divergence(_trace(np.zeros(T, bool), q_bad=True))
    assert "rms_position_error_m" in divergence(_trace(np.zeros(T, bool)), {"rms_position_error_m": float("nan")})


def test_json_writes_null_for_undefined():
    """NaN and ±inf (also inside numpy arrays) are written as null; the text is strict JSON."""
    text = dumps({"a": float("nan"), "b": [1.0, float("inf")], "c": np.array([np.nan, 2.0]), "d": np.float64(-np.inf)})
    assert _strict(text) == {"a": None, "b": [1.0, None], "c": [None, 2.0], "d": None}
