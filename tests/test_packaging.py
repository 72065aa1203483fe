"""Packaging: every library folder is installed, and bundled data is found."""
from __future__ import annotations

import tomllib
from pathlib import Path

from bcfe_tools.paths import bundled_robots, data_dir

ROOT = Path(__file__).resolve().parents[1]


def test_every_subpackage_is_listed_in_pyproject():
    """Each folder under bcfe_tools/ with an __init__.py is in [tool.setuptools] packages."""
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {"bcfe_tools." + ".".join(p.parent.relative_to(ROOT / "bcfe_tools").parts)
             for p in (ROOT / "bcfe_tools").rglob("__init__.py") if p.parent != ROOT / "bcfe_tools"}
    assert found <= listed, f"add to pyproject.toml packages: {sorted(found - listed)}"


def test_bundled_indy7_is_found():
    """The bundled data folder holds the Indy7 model and its default config."""
    assert "indy7" in bundled_robots()
    assert (data_dir() / "configs" / "indy7_default.toml").is_file()
