"""Paths written in a scene file: relative ones resolve against the scene's folder (contract);
``~`` expands and Windows ``\\`` separators are accepted.

Resolving reads no file and never raises: ``~nosuchuser/x.png`` stays as
written (and is then simply not found), so a hostile path cannot crash validation or the
watcher. A path may leave the scene folder (``../shared/wood.png``); rendering allows that,
and ``ggl watch`` serves no file at all (only the page, frames, events and state).
"""

from __future__ import annotations

from pathlib import Path


def resolve_relative(base_dir: Path, rel: str) -> Path:
    p = Path(rel.replace("\\", "/"))
    if rel.startswith("~"):
        try:
            p = p.expanduser()
        except RuntimeError:            # ~user with no such user (or no home): leave it as written
            pass
    return p if p.is_absolute() else base_dir / p

