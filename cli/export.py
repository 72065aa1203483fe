"""`bcfe export`: the identified feed-forward, the fitted bound and the bounded NRIC tick as a
dependency-free C99 library (``--target c``), or with a ros2_control parameters YAML and a C++
wrapper (``--target ros2``); docs/deploy.md."""
from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from bcfe_cli._common import console


def export(
    folder: Annotated[Path | None, typer.Argument(
        metavar="FIT_BOUND_DIR",
        help="A `bcfe fit-bound` output folder holding bcfe.toml (default: the newest runs/*/fit-bound).")] = None,
    config: Annotated[str | None, typer.Option(
        help="A bcfe.toml (or a folder holding one) instead, or a bundled robot name (indy7, ur5, panda) "
             "for its default config.")] = None,
    target: Annotated[str, typer.Option(
        help="c: the C library and the config as constants; ros2: also a ros2_control parameters YAML "
             "and a C++ class.")] = "c",
    out: Annotated[Path | None, typer.Option(
        help="Output folder (default: runs/<stamp>/export beside the config's run); new, empty, or a "
             "previous export with --overwrite.")] = None,
    overwrite: Annotated[bool, typer.Option(help="Replace --out when it holds a previous export.")] = False,
    ff_velocity: Annotated[str, typer.Option(
        help="Velocity the feed-forward is evaluated at: nominal (what `bcfe run` validates) or "
             "measured.")] = "nominal",
) -> None:
    """Export the controller of a bcfe.toml as C source for a real-time loop."""
    from bcfe_tools.export.writer import export as write_export

    res = write_export(folder, config, target, out, overwrite, ff_velocity)
    for note in res.notes:
        console.print(f"[yellow]note:[/] {note}", highlight=False)
    console.print(f"{res.robot}: {res.n} joints, parameter block of {res.block_length} numbers, rigid-body terms "
                  + ("in the library" if res.has_model else "from the caller"), highlight=False)
    console.print(f"wrote {res.out}: {', '.join(res.files)}", highlight=False, soft_wrap=True)
