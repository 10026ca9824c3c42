"""What every ``ggl`` command shares: turning errors into messages and exit codes
(:func:`report`, :func:`fail`), printing to stderr (:func:`echo`) and asset warnings, the
``--debug`` switch, and SIGTERM handling.

The bottom of the cli package: the command modules, :mod:`.main` and :mod:`.entry` import
it, and it imports no other cli module (so the cli modules' imports form no circle). Light
on purpose: :mod:`ggl_cli.errors` only; typer is imported only by :func:`fail`, so the
fast ``ggl render`` path of :mod:`.entry` never loads it.
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

from ..errors import GglError

if TYPE_CHECKING:
    import typer

#: ``--debug`` given (on the command or before it): errors print their traceback too.
_DEBUG = {"on": False}


def echo(message: str) -> None:
    """One line to stderr, flushed (what ``typer.echo(..., err=True)`` does for text)."""
    sys.stderr.write(message + "\n")
    sys.stderr.flush()


def quiet_blas() -> None:
    """One OpenBLAS thread unless the user chose: ggl's numpy work is small (4x4 matrices,
    vectorised arrays) and starting a BLAS thread pool costs about 50 ms of every process's
    start-up on this kind of machine. Must run before numpy is imported."""
    import os
    for var in ("OPENBLAS_NUM_THREADS",):
        os.environ.setdefault(var, "1")


def set_debug(on: bool) -> None:
    """Switch tracebacks for errors on or off (``--debug``); on also turns on the executor's
    strict checks (``GGL_STRICT_GPU=1``, inherited by batch workers)."""
    _DEBUG["on"] = bool(on)
    if on:
        import os
        os.environ["GGL_STRICT_GPU"] = "1"


def report(exc: BaseException) -> int:
    """Print an error the contract's way (file:line diagnostics, or one internal-error line;
    a traceback with ``--debug``) and return its exit code."""
    if _DEBUG["on"]:
        import traceback
        traceback.print_exception(exc)
    if isinstance(exc, GglError):
        for d in exc.diagnostics:
            echo(d.format())
        return exc.exit_code
    echo(f"ggl: internal error: {type(exc).__name__}: {exc} (run with --debug for a traceback)")
    return 3


def fail(exc: BaseException) -> typer.Exit:
    """:func:`report` the error and return the typer Exit to raise."""
    import typer
    return typer.Exit(report(exc))


def print_warnings(warnings) -> None:
    """Print asset warnings (diagnostics) to stderr, one ``warning: ...`` line each."""
    for d in warnings:
        echo(f"warning: {d.format()}")


def exit_on_sigterm() -> None:
    """Turn SIGTERM into SystemExit(143), so ``finally`` blocks run: an atomic write being
    made removes its temp file instead of leaving it behind."""
    import signal

    def handler(signum, frame):
        raise SystemExit(128 + signum)
    signal.signal(signal.SIGTERM, handler)


__all__ = ["echo", "exit_on_sigterm", "fail", "print_warnings", "quiet_blas", "report", "set_debug"]
