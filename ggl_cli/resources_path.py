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


def studio_hdr() -> Path:
    """The neutral studio environment (``assets/hdr/studio.hdr``) that model files are shown in."""
    installed = _PKG / "_data" / "hdr" / "studio.hdr"
    if installed.is_file():
        return installed
    return _PKG.parent / "assets" / "hdr" / "studio.hdr"
