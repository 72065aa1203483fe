"""Where bundled data lives once installed (robot models, plant profiles, default configs)."""
from __future__ import annotations

from importlib import resources
from pathlib import Path


def data_dir() -> Path:
    """The installed ``bcfe_data`` folder (the repository's ``data/``)."""
    try:
        return Path(str(resources.files("bcfe_data")))
    except ModuleNotFoundError:  # running from a source checkout without installing
        return Path(__file__).resolve().parents[1] / "data"


def robot_file(name: str) -> Path:
    """Path of a bundled robot's MJCF, e.g. ``robot_file("indy7")``."""
    return data_dir() / "robots" / name / f"{name}.xml"


def bundled_robots() -> list[str]:
    """Names of the bundled robots."""
    root = data_dir() / "robots"
    return sorted(p.name for p in root.iterdir() if (p / f"{p.name}.xml").is_file())


def plant_profile_file(name: str) -> Path:
    """Path of a bundled plant profile, e.g. ``plant_profile_file("indy7_default")``."""
    return data_dir() / "plants" / f"{name}.toml"
