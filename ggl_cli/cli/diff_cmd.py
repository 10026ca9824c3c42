"""`ggl diff` (placeholder being implemented)."""

import typer


def diff() -> None:
    """Not implemented yet."""
    typer.echo("ggl diff: not implemented yet", err=True)
    raise typer.Exit(3)
