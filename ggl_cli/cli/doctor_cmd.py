"""`ggl doctor` (placeholder being implemented)."""

import typer


def doctor() -> None:
    """Not implemented yet."""
    typer.echo("ggl doctor: not implemented yet", err=True)
    raise typer.Exit(3)
