"""`bcfe init-robot MODEL`: write a plant profile and a default controller config for any arm."""
from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from bcfe_cli._common import console


def init_robot(
    model: Annotated[str, typer.Argument(help="Robot model: bundled name (indy7, ur5, panda) or an MJCF/URDF file.")],
    out: Annotated[Path, typer.Option(help="Folder to write plant.toml and bcfe.toml into.")] = Path("."),
    tcp: Annotated[str | None, typer.Option(help="TCP frame (a link or site); default: a 'tcp' site or link, "
                                            "a link ending in 'tcp', else the last link.")] = None,
    rate: Annotated[float, typer.Option(help="Control rate in Hz: the config's control_rate_hz, its NRIC gains "
                                        "(control.checks.default_nric_gains) and the plant step 1/rate.")] = 4000.0,
    force: Annotated[bool, typer.Option(help="Overwrite existing files.")] = False,
) -> None:
    """Write OUT/plant.toml (a generic geared cobot's friction and sensors, scaled from the
    model's effort limits and gear ratios) and OUT/bcfe.toml (controller gains from the
    model's inertia and the control rate). Use them as `bcfe identify --robot MODEL --plant
    OUT/plant.toml`, `bcfe fit-bound --gains OUT/bcfe.toml`, `bcfe run --profile OUT/plant.toml`."""
    from bcfe_tools.errors import RunError
    from bcfe_tools.paths import bundled_robots
    from bcfe_tools.robot import load_robot
    from bcfe_tools.robots.defaults import write_robot_files

    import math

    if not (math.isfinite(rate) and 100.0 <= rate <= 20000.0):
        raise RunError(f"--rate must be in 100 … 20000 Hz, got {rate:g}")
    from bcfe_tools.runs import check_file_output, check_folder

    out = check_folder(out, "--out")  # before loading the model: a file, under a file, unwritable
    for f in ("plant.toml", "bcfe.toml"):
        if (out / f).exists() and not (out / f).is_file():
            raise RunError(f"--out {out}: {out / f} is not a file; bcfe replaces only files (move it away)")
        if (out / f).exists() and not force:
            raise RunError(f"{out / f}: exists (pass --force to overwrite)")
        check_file_output(out / f, overwrite=force, option="--out")
    rob = load_robot(model, tcp=tcp)
    ref = model if model in bundled_robots() else str(rob.path)
    plant, cfg = write_robot_files(rob, out, robot_ref=ref, rate_hz=rate)
    for note in rob.notes:
        console.print(f"note: {note}", highlight=False)
    console.print(f"{rob.name}: {rob.n} joints ({', '.join(rob.joint_names)}), TCP '{rob.tcp_frame}'", highlight=False)
    console.print(f"wrote {plant} and {cfg}", highlight=False, soft_wrap=True)
