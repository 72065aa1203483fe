"""`bcfe plant-demo`: runs, writes its figure, and turns bad input into one line + exit 2."""
from __future__ import annotations

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app


def test_plant_demo_runs_and_reports_every_joint(capsys, tmp_path):
    """A short demo exits 0, prints a row per joint and writes the requested PNG."""
    png = tmp_path / "fig" / "demo.png"
    code = run_guarded(app, ["plant-demo", "--seconds", "0.3", "--push", "20", "--plot", str(png)])
    out = capsys.readouterr().out
    assert code == 0
    assert all(f"joint{j}" in out for j in range(6))
    assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in png.parent.iterdir()] == ["demo.png"]  # no temporary left behind


def test_plant_demo_bad_profile_is_one_line_and_exit_2(capsys, tmp_path):
    """A profile with a negative parameter gives exit 2 and one error line naming file and key."""
    from bcfe_tools.paths import plant_profile_file

    bad = tmp_path / "bad.toml"
    bad.write_text(plant_profile_file("indy7_default").read_text().replace("Fc = 20.0", "Fc = -20.0", 1))
    png = tmp_path / "never.png"
    code = run_guarded(app, ["plant-demo", "--profile", str(bad), "--plot", str(png)])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert "bad.toml" in err and "joints.joint0.Fc" in err
    assert not png.exists()


def test_plant_demo_missing_robot_is_exit_2(capsys):
    """An unknown robot model file gives exit 2 and a message naming it."""
    code = run_guarded(app, ["plant-demo", "--robot", "no_such_robot.xml"])
    err = capsys.readouterr().err
    assert code == 2 and "no_such_robot.xml" in err
