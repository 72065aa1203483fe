"""`bcfe fit-bound` (being built; see its issue)."""
from __future__ import annotations

import typer


def fit_bound() -> None:
    """Not built yet."""
    typer.echo("bcfe fit-bound: not built yet", err=True)
    raise typer.Exit(1)
