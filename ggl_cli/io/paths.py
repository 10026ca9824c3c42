"""Paths written in a scene file: relative ones resolve against the scene's folder (contract);
``~`` expands and Windows ``\\`` separators are accepted.

Resolving reads no file and never raises: ``~nosuchuser/x.png`` stays as
written (and is then simply not found), so a hostile path cannot crash validation or the
watcher. A path may leave the scene folder (``../shared/wood.png``); rendering allows that,
and ``ggl watch`` serves no file at all (only the page, frames, events and state).
:func:`special_kind` names what a path is when it is not a regular file (FIFO, device,
socket), for the scene loader and the asset loaders, which refuse such files unread.
"""

from __future__ import annotations

import stat as _stat
from pathlib import Path


def resolve_relative(base_dir: Path, rel: str) -> Path:
    p = Path(rel.replace("\\", "/"))
    if rel.startswith("~"):
        try:
            p = p.expanduser()
        except RuntimeError:            # ~user with no such user (or no home): leave it as written
            pass
    return p if p.is_absolute() else base_dir / p


_KINDS = ((_stat.S_ISFIFO, "a FIFO (named pipe)"), (_stat.S_ISCHR, "a character device"),
          (_stat.S_ISBLK, "a block device"), (_stat.S_ISSOCK, "a socket"))


def special_kind(mode: int) -> str | None:
    """What a non-regular, non-directory file is ("a FIFO (named pipe)", "a character device",
    ...), or None for a regular file or a folder."""
    if _stat.S_ISREG(mode) or _stat.S_ISDIR(mode):
        return None
    for test, name in _KINDS:
        if test(mode):
            return name
    return "not a regular file"
