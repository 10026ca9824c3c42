"""What every ``ggl`` command shares: turning errors into messages and exit codes (``fail``),
printing asset warnings, the ``--debug`` switch, and SIGTERM handling.

The bottom of the cli package: the command modules and :mod:`.main` import it, and it
imports no other cli module (so the cli modules' imports form no circle). Light on
purpose: typer and :mod:`ggl_cli.errors` only, since ``ggl check`` and ``--help`` load it.
"""

from __future__ import annotations

import typer

from ..errors import GglError

#: ``--debug`` given (on the command or before it): errors print their traceback too.
_DEBUG = {"on": False}


def set_debug(on: bool) -> None:
    """Switch tracebacks for errors on or off (``--debug``); on also turns on the executor's
    strict checks (``GGL_STRICT_GPU=1``, inherited by batch workers)."""
    _DEBUG["on"] = bool(on)
    if on:
        import os
        os.environ["GGL_STRICT_GPU"] = "1"


def fail(exc: BaseException) -> typer.Exit:
    """Print an error the contract's way and return the Exit to raise."""
    if _DEBUG["on"]:
        import traceback
        traceback.print_exception(exc)
    if isinstance(exc, GglError):
        for d in exc.diagnostics:
            typer.echo(d.format(), err=True)
        return typer.Exit(exc.exit_code)
    typer.echo(f"ggl: internal error: {type(exc).__name__}: {exc} (run with --debug for a traceback)", err=True)
    return typer.Exit(3)


def print_warnings(warnings) -> None:
    """Print asset warnings (diagnostics) to stderr, one ``warning: ...`` line each."""
    for d in warnings:
        typer.echo(f"warning: {d.format()}", err=True)


def exit_on_sigterm() -> None:
    """Turn SIGTERM into SystemExit(143), so ``finally`` blocks run: an atomic write being
    made removes its temp file instead of leaving it behind."""
    import signal

    def handler(signum, frame):
        raise SystemExit(128 + signum)
    signal.signal(signal.SIGTERM, handler)


__all__ = ["exit_on_sigterm", "fail", "print_warnings", "set_debug"]
