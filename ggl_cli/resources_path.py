"""Where the shipped data lives: ``ggl_cli/_data`` in a wheel, the repository root in a checkout."""

from __future__ import annotations

from pathlib import Path

_PKG = Path(__file__).resolve().parent


def data_dir(name: str) -> Path:
    """``shaders`` or ``schemas``: the installed copy if present, else the checkout's folder."""
    installed = _PKG / "_data" / name
    if installed.is_dir():
        return installed
    return _PKG.parent / name
