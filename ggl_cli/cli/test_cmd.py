"""`ggl test` (placeholder being implemented)."""

import typer


def test() -> None:
    """Not implemented yet."""
    typer.echo("ggl test: not implemented yet", err=True)
    raise typer.Exit(3)
