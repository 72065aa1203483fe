"""`bcfe identify` (being built; see its issue)."""
from __future__ import annotations

import typer


def identify() -> None:
    """Not built yet."""
    typer.echo("bcfe identify: not built yet", err=True)
    raise typer.Exit(1)
