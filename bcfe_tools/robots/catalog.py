"""Bundled robot names: MJCF files under ``data/robots/`` and URDFs of the pip package
``example-robot-data`` (a dependency of bcfe; it installs its models under
``site-packages/cmeel.prefix/share/example-robot-data/robots``, meshes included)."""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path

#: bundled name → URDF path inside example-robot-data's ``robots/`` folder
EXAMPLE_ROBOT_DATA = {
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "panda": "panda_description/urdf/panda.urdf",
}


@lru_cache(maxsize=1)
def example_robot_data_dir() -> Path | None:
    """The installed ``share/example-robot-data/robots`` folder, or None when not installed."""
    from importlib import metadata

    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        return None
    p = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    return p if p.is_dir() else None


def external_robot_file(name: str) -> Path | None:
    """URDF of a bundled example-robot-data name, or None (unknown name, package missing)."""
    root = example_robot_data_dir()
    if name not in EXAMPLE_ROBOT_DATA or root is None:
        return None
    p = root / EXAMPLE_ROBOT_DATA[name]
    return p if p.is_file() else None
