"""Physical magnitudes (docs/reliability.md, class "physical magnitudes"): friction, torque
limits and temperatures are checked against what the robot model makes plausible at the
config and identification boundaries — refused naming file and key, or flagged."""
from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
import synthlogs as S  # noqa: E402
from bcfe_cli._common import run_guarded  # noqa: E402
from bcfe_cli.main import app  # noqa: E402
from bcfe_tools.bounds.synthetic import write_identify_folder  # noqa: E402
from bcfe_tools.config import default_config, default_config_path, load_config  # noqa: E402
from bcfe_tools.errors import ConfigError  # noqa: E402
from cli_checks import one_line_error

pytestmark = pytest.mark.filterwarnings("ignore:.*rings at the Nyquist")




@pytest.mark.parametrize("joint,key,value", [("joint0", "Fc", 1e300), ("joint3", "Fc", 500.0),
                                             ("joint5", "Fs", 1e9)])
def test_friction_beyond_the_torque_limit_is_refused_at_load(tmp_path, joint, key, value):
    """bcfe.toml friction (Fc = 1e300 ran: 292 mm RMS, exit 0) above limits.torque: refused naming the key."""
    import tomli_w
    import tomllib

    doc = tomllib.loads(default_config_path("indy7").read_text())
    entry = doc["friction"][joint]
    if key not in entry:  # another model on this joint: take its first torque-valued parameter
        key = next(k for k in entry if k.startswith("F"))
    entry[key] = value
    p = tmp_path / "bcfe.toml"
    p.write_text(tomli_w.dumps(doc))
    with pytest.raises(ConfigError, match=rf"key 'friction\.{joint}\.{key}'.*torque limit"):
        load_config(p)


@pytest.mark.parametrize("limit", ["1e-300", "0.0001"])
def test_absurdly_small_torque_limit_is_refused_at_load(tmp_path, limit):
    """limits.torque = 1e-300 ran (107 mm, exit 0)."""
    import tomli_w
    import tomllib

    doc = tomllib.loads(default_config_path("indy7").read_text())
    doc["limits"]["torque"][2] = float(limit)
    p = tmp_path / "bcfe.toml"
    p.write_text(tomli_w.dumps(doc))
    with pytest.raises(ConfigError, match=r"limits\.torque\[2\]"):
        load_config(p)


def test_viscous_friction_beyond_the_effort_at_the_velocity_limit_is_refused(robot):
    """Fv1 = 1e6 N m reached within the speed range (Fv2 = 0.5 rad/s): refused where config
    meets robot; a large Fv1 with a large Fv2 (nearly linear viscous, in range) is not."""
    from bcfe_tools.control import BoundedNric
    from bcfe_tools.friction import StaticParams

    cfg = default_config("indy7")
    bad = cfg.replace(friction={**cfg.friction, "joint3": StaticParams(Fc=2.0, Fv1=1e6, Fv2=0.5)},
                      torque_limit=np.full(6, 1e7))
    with pytest.raises(ConfigError, match=r"friction\.joint3.*velocity limit"):
        BoundedNric(robot, bad)
    ok = cfg.replace(friction={**cfg.friction, "joint3": StaticParams(Fc=2.0, Fv1=500.0, Fv2=100.0)})
    BoundedNric(robot, ok)


def test_torque_limit_far_below_the_models_effort_is_refused_where_config_meets_robot(robot, tmp_path, capsys):
    """1 N m on a 432 N m joint saturates every command: refused when the controller is built."""
    from bcfe_tools.control import BoundedNric

    cfg = default_config("indy7")
    small = cfg.replace(torque_limit=np.array([1.0, *cfg.torque_limit[1:]]),
                        friction={**cfg.friction, "joint0": None})
    with pytest.raises(ConfigError, match=r"limits\.torque\[0\].*effort limit"):
        BoundedNric(robot, small)


@pytest.mark.parametrize("value", ["1e999", "5000.0"])
def test_identification_friction_that_is_infinite_or_beyond_the_limit_is_refused(tmp_path, value, capsys):
    """identification.json Fc = inf was written to bcfe.toml by fit-bound."""
    ident = write_identify_folder(tmp_path / "ident", joints=("joint0",))
    ij = ident / "identification.json"
    ij.write_text(ij.read_text().replace('"Fc": 10.0', f'"Fc": {value}', 1))
    out = tmp_path / "fb"
    assert run_guarded(app, ["fit-bound", str(ident), "--no-plots", "--out", str(out)]) == 2
    one_line_error(capsys, "identification.json", "joint0")
    assert not out.exists()


def _wheel_with_effort(tmp_path, effort: float = 20.0) -> Path:
    p = tmp_path / "wheel.xml"
    p.write_text(S.WHEEL.read_text().replace('limited="false"/>',
                                             f'limited="false" actuatorfrclimited="true" '
                                             f'actuatorfrcrange="-{effort} {effort}"/>'))
    return p


def _identify(frame, tmp_path, capsys, robot):
    path = tmp_path / "log.csv"
    frame.to_csv(path, index=False)
    capsys.readouterr()
    out = Path(tempfile.mkdtemp(dir=tmp_path)) / "out"
    code = run_guarded(app, ["identify", "--log", str(path), "--robot", str(robot), "--out", str(out), "--json"])
    cap = capsys.readouterr()
    return code, (json.loads(cap.out) if code == 0 else None), " ".join(cap.err.split())


def test_log_torque_in_millinewton_metres_is_refused_against_the_effort_limit(tmp_path, capsys):
    """A log whose torque is in mN m gave Fc = 21 864 N m on a 432 N m joint."""
    frame = S.sweep(0)
    frame["tau_spin"] *= 1000.0
    code, _, err = _identify(frame, tmp_path, capsys, _wheel_with_effort(tmp_path))
    assert code == 2 and "effort limit" in err and "spin" in err, err


def test_all_zero_torque_is_flagged(tmp_path, capsys):
    """An all-zero torque gave Fc ≈ 4e-8 with only 'not identified' notes: now a warning on the joint."""
    frame = S.sweep(0)
    frame["tau_spin"] = 0.0
    code, doc, err = _identify(frame, tmp_path, capsys, _wheel_with_effort(tmp_path))
    if code == 0:
        warns = " ".join(doc["joints"]["spin"]["warnings"])
        assert "implausibly small" in warns, warns
    else:  # refused outright is as good
        assert code == 2 and "Traceback" not in err


def test_absurd_temperatures_are_not_fitted(tmp_path, capsys):
    """Temperatures of 1e6 °C were fitted; now flagged and no temperature law written."""
    frame = S.sweep(0)
    frame["temp_spin"] = np.linspace(1e5, 1e6, len(frame))
    code, doc, err = _identify(frame, tmp_path, capsys, S.WHEEL)
    assert code == 0, err
    j = doc["joints"]["spin"]
    assert j.get("temperature") is None
    assert any("°C" in w for w in j["warnings"]), j["warnings"]
