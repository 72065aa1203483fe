"""`bcfe run` (being built; see its issue)."""
from __future__ import annotations

import typer


def run() -> None:
    """Not built yet."""
    typer.echo("bcfe run: not built yet", err=True)
    raise typer.Exit(1)
