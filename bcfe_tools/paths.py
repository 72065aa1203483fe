"""Where bundled data lives once installed (robot models, plant profiles, default configs)."""
from __future__ import annotations

import re
from importlib import resources
from pathlib import Path

_PLAIN_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,99}")


def is_plain_name(name: str) -> bool:
    """True for a name of bundled data (``indy7``, ``indy7_default``): letters, digits, ``_``,
    ``.``, ``-``, no path separator, not starting with a dot. Names are names; paths are paths:
    a name never resolves outside the data folder."""
    return isinstance(name, str) and _PLAIN_NAME.fullmatch(name) is not None and ".." not in name


def data_dir() -> Path:
    """The installed ``bcfe_data`` folder (the repository's ``data/``)."""
    try:
        return Path(str(resources.files("bcfe_data")))
    except ModuleNotFoundError:  # running from a source checkout without installing
        return Path(__file__).resolve().parents[1] / "data"


def robot_file(name: str) -> Path:
    """Path of a bundled robot's model: ``data/robots/<name>/<name>.xml`` (e.g. ``indy7``),
    else the example-robot-data URDF of that name (``ur5``, ``panda``)."""
    from bcfe_tools.robots.catalog import external_robot_file

    local = data_dir() / "robots" / name / f"{name}.xml"
    if not is_plain_name(name):
        return data_dir() / "robots" / "<not a name>" / "missing.xml"
    if local.is_file():
        return local
    return external_robot_file(name) or local


def bundled_robots() -> list[str]:
    """Names of the bundled robots (MJCF under data/robots, URDFs of example-robot-data)."""
    from bcfe_tools.robots.catalog import EXAMPLE_ROBOT_DATA, external_robot_file

    root = data_dir() / "robots"
    local = {p.name for p in root.iterdir() if (p / f"{p.name}.xml").is_file()}
    return sorted(local | {n for n in EXAMPLE_ROBOT_DATA if external_robot_file(n) is not None})


def plant_profile_file(name: str) -> Path:
    """Path of a bundled plant profile, e.g. ``plant_profile_file("indy7_default")`` (a path
    that does not exist for a ``name`` that is not a plain name)."""
    if not is_plain_name(name):
        return data_dir() / "plants" / "<not a name>.toml"
    return data_dir() / "plants" / f"{name}.toml"
