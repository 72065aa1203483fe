"""`bcfe init-robot MODEL`: write a plant profile and a default controller config for any arm."""
from __future__ import annotations

from dataclasses import replace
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
    arm: Annotated[str | None, typer.Option(help="URDF with several arms: the branch whose first link or joint "
                                            "starts with this (e.g. left, right).")] = None,
    base_link: Annotated[str | None, typer.Option("--base-link", help="URDF: the chain's first link (joints "
                                                  "above it locked).")] = None,
    tip_link: Annotated[str | None, typer.Option("--tip-link", help="URDF: the chain's last link (joints off the "
                                                 "path --base-link → --tip-link locked).")] = None,
) -> None:
    """Write OUT/plant.toml (a generic geared cobot's friction and sensors, scaled from the
    model's effort limits and gear ratios) and OUT/bcfe.toml (controller gains from the
    model's inertia and the control rate). Use them as `bcfe identify --robot MODEL --plant
    OUT/plant.toml`, `bcfe fit-bound --gains OUT/bcfe.toml`, `bcfe run --profile OUT/plant.toml`.
    With --arm or --base-link/--tip-link (a URDF with several arms, e.g. Baxter), the chosen
    chain is also written as OUT/<model>_<arm or tip>.urdf (the other joints fixed): give
    that file as the robot."""
    from bcfe_tools.errors import RunError
    from bcfe_tools.paths import bundled_robots
    from bcfe_tools.robot import load_robot
    from bcfe_tools.arm_defaults import write_robot_files

    import math

    if not (math.isfinite(rate) and 100.0 <= rate <= 20000.0):
        raise RunError(f"--rate must be in 100 … 20000 Hz, got {rate:g}")
    from bcfe_tools.robots.chain import ChainRequest
    from bcfe_tools.runs import check_file_output, check_folder

    out = check_folder(out.expanduser(), "--out")  # before loading the model: a file, under a file, unwritable
    chain = ChainRequest(arm=arm, base_link=base_link, tip_link=tip_link)
    chain_name = f"{Path(model).stem}_{arm or tip_link or base_link}.urdf" if chain else None
    for f in ("plant.toml", "bcfe.toml", *([chain_name] if chain else [])):
        if (out / f).exists() and not (out / f).is_file():
            raise RunError(f"--out {out}: {out / f} is not a file; bcfe replaces only files (move it away)")
        if (out / f).exists() and not force:
            raise RunError(f"{out / f}: exists (pass --force to overwrite)")
        check_file_output(out / f, overwrite=force, option="--out")
    rob = load_robot(model, tcp=tcp, chain=chain)
    if chain:
        from bcfe_tools.robots.urdf import write_chain_urdf

        chain_file = out / f"{rob.path.stem}_{arm or tip_link or base_link}.urdf"
        notes = rob.notes
        try:
            rob = load_robot(write_chain_urdf(rob.path, chain, chain_file), tcp=tcp or rob.tcp_frame)
        except Exception:
            chain_file.unlink(missing_ok=True)
            raise
        rob = replace(rob, notes=notes)
        console.print(f"wrote {chain_file}: the chain {chain.label()} (give it as the robot)", highlight=False,
                      soft_wrap=True)
    ref = model if model in bundled_robots() else str(rob.path)
    plant, cfg = write_robot_files(rob, out, robot_ref=ref, rate_hz=rate)
    for note in rob.notes:
        console.print(f"note: {note}", highlight=False)
    console.print(f"{rob.name}: {rob.n} joints ({', '.join(rob.joint_names)}), TCP '{rob.tcp_frame}'", highlight=False)
    console.print(f"wrote {plant} and {cfg}", highlight=False, soft_wrap=True)
