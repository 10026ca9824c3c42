"""Atomic file writes for every file ggl produces (images, goldens, reports, JUnit XML, the
mesh cache): a temp file in the target folder, fsync, then ``os.replace``. A killed run leaves
either the old file or the complete new one, never a partial file, and no temp file on failure."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import BinaryIO


@contextmanager
def atomic_file(path: str | Path, make_parents: bool = False) -> Iterator[BinaryIO]:
    """A binary file to write; on a clean exit it replaces ``path``. The file gets the usual
    permissions for new files (``0o666`` less the umask), not the temp file's ``0o600``."""
    target = Path(path)
    if make_parents:
        target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def write_bytes_atomic(path: str | Path, data: bytes, make_parents: bool = False) -> Path:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_file`)."""
    with atomic_file(path, make_parents) as fh:
        fh.write(data)
    return Path(path)


def temp_name(path: str | Path) -> Path:
    """A new, empty temp file beside ``path``, named like :func:`atomic_file`'s
    (``.<name>.<random>.tmp``), for a writer that needs a file name rather than a file object
    (ffmpeg). Finish with :func:`commit_temp` or remove it."""
    target = Path(path)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    os.close(fd)
    return Path(tmp)


def commit_temp(tmp: str | Path, path: str | Path) -> Path:
    """Make a finished temp file from :func:`temp_name` the file ``path``: fsync, the usual
    permissions for new files, then ``os.replace`` (atomic in one folder)."""
    fd = os.open(tmp, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    os.replace(tmp, path)
    return Path(path)


def discard_temp(tmp: str | Path | None) -> None:
    """Remove an unfinished temp file from :func:`temp_name` (gone already is fine)."""
    if tmp is not None:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass


def temp_pattern(name: str) -> str:
    """The glob of the temp files :func:`atomic_file` and :func:`temp_name` make for files
    whose names match ``name`` (itself a glob): ``.<name>.*.tmp``."""
    return f".{name}.*.tmp"
