"""Option ranges are physical, not only positive (docs/reliability.md, class "option ranges"):
refused with one line naming the option, before any work."""
from __future__ import annotations

import json

import pytest

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app
from cli_checks import ID_SHORT, one_line_error




def _one_line(capsys, *needles) -> str:
    return one_line_error(capsys, *needles, no_progress=True)



def _no_sweep(monkeypatch):
    from bcfe_tools.identify import sweep

    def boom(*a, **k):
        raise AssertionError("simulated before checking the options")

    monkeypatch.setattr(sweep, "run_sweeps", boom)


@pytest.mark.parametrize("pose", ["nan,0,0,0,0,0", "0,0,inf,0,0,0", "100,0,0,0,0,0", "0,0,0,0,0,-3.8"])
def test_identify_pose_outside_the_joint_ranges_is_refused(pose, runs, tmp_path, monkeypatch, capsys):
    """--pose nan (ValueError from plant.reset before) or beyond a joint's range (MuJoCo went
    unstable and identify exited 0 with results)."""
    _no_sweep(monkeypatch)
    assert run_guarded(app, [*ID_SHORT, "--pose", pose, "--out", str(tmp_path / "o")]) == 2
    _one_line(capsys, "--pose", "outside its range")


@pytest.mark.parametrize("rate", ["1", "1e-6", "50", "40000", "inf"])
def test_identify_control_rate_outside_the_controller_range_is_refused(rate, runs, tmp_path, monkeypatch, capsys):
    """--control-rate 1 (UnboundLocalError after 20 s) and 1e-6 (hang) are refused at once."""
    _no_sweep(monkeypatch)
    assert run_guarded(app, [*ID_SHORT, "--control-rate", rate, "--out", str(tmp_path / "o")]) == 2
    _one_line(capsys, "--control-rate", "100 … 20000 Hz")


@pytest.mark.parametrize("rate", ["1e-6", "0.5", "1e9"])
def test_identify_log_rate_outside_the_physical_range_is_refused(rate, runs, tmp_path, capsys):
    """--rate 1e-6 was answered with 'looks like degrees'."""
    log = tmp_path / "log.csv"
    log.write_text("q_joint0,dq_joint0,tau_joint0\n0,0,0\n")
    assert run_guarded(app, ["identify", "--log", str(log), "--rate", rate, "--out", str(tmp_path / "o")]) == 2
    _one_line(capsys, "--rate", "Hz")


def test_identify_records_the_pose(runs, tmp_path):
    """The sweep pose is written into identification.json (it was not)."""
    out = tmp_path / "o"
    pose = "0,-0.3,-1.5,0,-1.3,0"
    assert run_guarded(app, [*ID_SHORT, "--pose", pose, "--out", str(out)]) == 0
    doc = json.loads((out / "identification.json").read_text())
    assert doc["pose"] == [0.0, -0.3, -1.5, 0.0, -1.3, 0.0]


def test_an_unstable_sweep_is_not_a_result(runs, tmp_path, monkeypatch, capsys):
    """A sweep during which MuJoCo reported an instability exits 3 with one line, nothing written."""
    from bcfe_tools.plant.plant import Plant

    monkeypatch.setattr(Plant, "sim_warnings", lambda self: {"BADQACC": 1})
    out = tmp_path / "o"
    assert run_guarded(app, [*ID_SHORT, "--out", str(out)]) == 3
    cap = capsys.readouterr()
    err = " ".join(cap.err.split())
    assert "Traceback" not in cap.err and "unstable" in err and "BADQACC" in err, err
    assert not out.exists()


@pytest.mark.parametrize("seeds", ["0", "101", "100000"])
def test_tune_seeds_has_run_s_range(seeds, runs, tmp_path, capsys):
    """tune --seeds had no upper limit (run caps at 100)."""
    from bcfe_tools.bounds.pipeline import fit_bounds
    from bcfe_tools.bounds.synthetic import write_identify_folder

    fb = fit_bounds(write_identify_folder(tmp_path / "ident"), out=tmp_path / "fb", plots=False).out
    assert run_guarded(app, ["tune", str(fb), "--seeds", seeds, "--out", str(tmp_path / "t")]) == 2
    _one_line(capsys, "--seeds", "1 … 100")
