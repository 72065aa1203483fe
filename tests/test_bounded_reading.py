"""Every TOML/JSON file bcfe reads is parsed with bounded size and depth and refused with one
line (docs/reliability.md, class "input files"); the tune cache discards a corrupt entry."""
from __future__ import annotations

import json
import time

import pytest

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app
from bcfe_tools.bounds.residuals import read_identification
from bcfe_tools.bounds.synthetic import write_identify_folder
from bcfe_tools.config import default_config_path, load_config
from bcfe_tools.config.profile import load_profile
from bcfe_tools.errors import ConfigError, ProfileError, RunError
from bcfe_tools.paths import plant_profile_file
from bcfe_tools.reading import MAX_BYTES, depth
from cli_checks import one_line_error

DEEP = 100_000




def _deep_toml(base: str, levels: int = DEEP) -> str:
    return base + "\nextra = " + "[" * levels + "]" * levels + "\n"


@pytest.mark.parametrize("levels", [DEEP, 40])
def test_deep_bcfe_toml_is_one_error(tmp_path, levels):
    """Nesting too deep for the parser (RecursionError before) or deeper than bcfe's bound."""
    p = tmp_path / "bcfe.toml"
    p.write_text(_deep_toml(default_config_path("indy7").read_text(), levels))
    t0 = time.perf_counter()
    with pytest.raises(ConfigError, match="nested"):
        load_config(p)
    assert time.perf_counter() - t0 < 10


def test_deep_plant_profile_is_one_error(tmp_path):
    p = tmp_path / "plant.toml"
    p.write_text(_deep_toml(plant_profile_file("indy7_default").read_text()))
    with pytest.raises(ProfileError, match="nested"):
        load_profile(p)


def test_deep_identification_json_through_the_cli(tmp_path, capsys):
    ident = write_identify_folder(tmp_path / "ident")
    (ident / "identification.json").write_text('{"robot": "indy7", "joints": ' + "[" * DEEP + "]" * DEEP + "}")
    assert run_guarded(app, ["fit-bound", str(ident), "--no-plots", "--out", str(tmp_path / "fb")]) == 2
    one_line_error(capsys, "identification.json", "nested")


@pytest.mark.parametrize("kind", ["toml", "json"])
def test_oversized_file_is_refused_before_reading(tmp_path, kind):
    """A file larger than MAX_BYTES is refused from its size (a sparse file: nothing is read)."""
    if kind == "toml":
        p = tmp_path / "bcfe.toml"
        with open(p, "wb") as fh:
            fh.truncate(MAX_BYTES + 1)
        with pytest.raises(ConfigError, match="larger than"):
            load_config(p)
    else:
        folder = tmp_path / "ident"
        folder.mkdir()
        with open(folder / "identification.json", "wb") as fh:
            fh.truncate(MAX_BYTES + 1)
        with pytest.raises(RunError, match="larger than"):
            read_identification(folder)


def test_identification_json_with_a_bom_is_read(tmp_path):
    ident = write_identify_folder(tmp_path / "ident")
    p = ident / "identification.json"
    p.write_bytes(b"\xef\xbb\xbf" + p.read_bytes())
    assert read_identification(ident).robot == "indy7"


def test_bare_nan_in_json_is_refused(tmp_path):
    """bcfe writes null for an undefined number; a bare NaN/Infinity is not JSON."""
    ident = write_identify_folder(tmp_path / "ident")
    p = ident / "identification.json"
    p.write_text(p.read_text().replace('"Fc": 10.0', '"Fc": NaN', 1))
    with pytest.raises(RunError, match="not valid JSON"):
        read_identification(ident)


def test_depth_counts_without_recursion():
    doc = []
    for _ in range(50_000):
        doc = [doc]
    assert depth(doc) == 50_001
    assert depth({"a": {"b": [1, 2]}}) == 3 and depth(3) == 0


def test_run_with_a_deep_config_is_one_line(tmp_path, capsys):
    p = tmp_path / "bcfe.toml"
    p.write_text(_deep_toml(default_config_path("indy7").read_text()))
    assert run_guarded(app, ["run", "--config", str(p), "--scenario", "exp1", "--mode", "none", "--duration", "0.1",
                             "--out", str(tmp_path / "out")]) == 2
    one_line_error(capsys, str(p), "nested")


# ---- the tune cache ---------------------------------------------------------------------

GOOD = {"tracking_rms_m": 0.001, "fault_ticks": 0, "peak_abs_tau_a_n_m": [1.0] * 6, "warnings": []}


@pytest.mark.parametrize("text", [json.dumps({"tracking_rms_m": 0.001}), "[1, 2]", "{\"a\": " * 10 + "1" + "}" * 10,
                                  json.dumps({**GOOD, "tracking_rms_m": "0.00x"}),
                                  json.dumps({**GOOD, "fault_ticks": -1}), json.dumps(GOOD)[:-5], "\x00\x01"])
def test_corrupt_cache_entry_is_discarded_with_a_note(tmp_path, text):
    """A valid-JSON entry of the wrong shape (KeyError/TypeError before), a corrupted number,
    a truncated file: discarded with a note naming the cache file, then recomputed (a miss)."""
    from bcfe_tools.studies.cache import RunCache

    cache = RunCache(tmp_path)
    key = "ab" + "0" * 62
    cache.put(key, GOOD)
    assert cache.get(key, "exp1") == GOOD and not cache.notes
    path = tmp_path / "ab" / f"{key}.json"
    path.write_text(text)
    assert cache.get(key, "exp1") is None
    assert len(cache.notes) == 1 and str(path) in cache.notes[0] and "discarded" in cache.notes[0]
    assert not path.exists()


def test_cyclic_urdf_is_one_model_error(tmp_path):
    """A URDF whose joints form a cycle: ModelError (RecursionError before, in the joint-name reader)."""
    from bcfe_tools.config._joints import joint_names
    from bcfe_tools.errors import ModelError

    inertial = '<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>'
    links = "".join(f'<link name="{n}">{inertial}</link>' for n in "abc")
    joints = "".join(f'<joint name="j{k}" type="revolute"><parent link="{p}"/><child link="{c}"/><axis xyz="0 0 1"/>'
                     '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
                     for k, (p, c) in enumerate([("root", "a"), ("a", "b"), ("b", "c"), ("c", "b")]))
    p = tmp_path / "cyc.urdf"
    p.write_text(f'<?xml version="1.0"?><robot name="cyc"><link name="root"/>{links}{joints}</robot>')
    with pytest.raises(ModelError):
        joint_names(str(p))
