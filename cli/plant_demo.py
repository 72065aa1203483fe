"""`bcfe plant-demo` (being built; see its issue)."""
from __future__ import annotations

import typer


def plant_demo() -> None:
    """Not built yet."""
    typer.echo("bcfe plant-demo: not built yet", err=True)
    raise typer.Exit(1)
