"""Thin typer commands: parse options, call the pipeline, hand results to writers/reporters."""
