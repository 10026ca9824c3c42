"""Checks every asset loader makes before reading a file: it exists, is readable, is not a
folder, and is a regular file. Each loader passes its own wording (an image, an OBJ file, ...).

Scenes come from other people, so a path may be hostile: a symlink loop (``a -> b -> a``)
is reported as one, not as a hang or a traceback; a FIFO would block a reader forever and a
device (``/dev/zero``, ``/dev/urandom``) never ends, so anything that is not a regular file is
refused from its ``stat`` alone, before it is opened. A path too long for the OS is an error
too, and messages never quote more than the first few hundred characters of a path.
"""

from __future__ import annotations

import errno
import os
import stat as _stat
from pathlib import Path

from ..errors import AssetError
from ..io.paths import special_kind

SHOWN_PATH_CHARS = 200


def shown(p: str | os.PathLike[str]) -> str:
    """``p`` for a message: at most :data:`SHOWN_PATH_CHARS` characters."""
    s = str(p)
    if len(s) <= SHOWN_PATH_CHARS:
        return s
    return s[: SHOWN_PATH_CHARS - 40] + f"... ({len(s):,} characters)"


def os_problem(e: OSError) -> str:
    """A short reason for an ``os.stat``/``open`` failure, naming symlink loops and over-long paths."""
    if e.errno == errno.ELOOP:
        return "symlink loop (too many levels of symbolic links)"
    if e.errno == errno.ENAMETOOLONG:
        return "path too long for the file system"
    return str(e.strerror or e)


def stat_asset_file(p: Path, *, missing: str, unreadable: str, directory: str) -> os.stat_result:
    """``os.stat`` of ``p``, or an AssetError naming it: ``missing`` when it does not exist,
    ``unreadable: <reason>`` when it cannot be read (a symlink loop, a path too long, no
    permission), ``directory`` when it is a folder, and ``is a FIFO (named pipe), not a
    regular file`` (or a device, a socket) without opening it."""
    try:
        st = p.stat()
    except FileNotFoundError:
        raise AssetError.at(shown(p), missing) from None
    except OSError as e:
        raise AssetError.at(shown(p), f"{unreadable}: {os_problem(e)}") from None
    except ValueError as e:                    # an embedded NUL byte
        raise AssetError.at(shown(p), f"{unreadable}: {e}") from None
    if _stat.S_ISDIR(st.st_mode):
        raise AssetError.at(p, directory)
    kind = special_kind(st.st_mode)
    if kind is not None:
        raise AssetError.at(p, f"is {kind}, not a regular file; it is not read")
    return st


def asset_path_problem(p: Path, kind: str) -> str | None:
    """Why the ``kind`` ("mesh", "texture") file a scene names cannot be used, as the message
    for the scene key that names it; None when it is a regular file. Never reads the file and
    never raises: for validation (``ggl check``) to report at the scene's file:line."""
    try:
        st = os.stat(p)
    except FileNotFoundError:
        return f"{kind} file not found: {shown(p)}"
    except NotADirectoryError:
        return f"{kind} file not found: {shown(p)} (a folder on the way is a file)"
    except OSError as e:
        return f"{kind} path {shown(p)}: {os_problem(e)}"
    except ValueError:
        return f"{kind} path contains a NUL byte"
    if _stat.S_ISDIR(st.st_mode):
        return f"{kind} path is a directory, expected a file: {shown(p)}"
    special = special_kind(st.st_mode)
    if special is not None:
        return f"{kind} path is {special}, not a regular file: {shown(p)}"
    return None


def is_regular_file(p: str | os.PathLike[str]) -> bool:
    """True when ``p`` (followed through symlinks) is a regular file; never raises. For code
    that reads optional side files (MTL libraries, cache dependencies) and must not open a FIFO."""
    try:
        return _stat.S_ISREG(os.stat(p).st_mode)
    except (OSError, ValueError):
        return False


#: mesh files larger than this are refused, not parsed
MAX_MESH_BYTES = 4 * 1024 ** 3


def read_mesh_bytes(path: str | Path, what: str, limit: int = MAX_MESH_BYTES) -> bytes:
    """The raw bytes of a mesh file (``what``: "PLY", "STL"), or an AssetError saying why
    they can't be read: missing, unreadable, a folder, not a regular file, over ``limit``."""
    p = Path(path)
    article = "an" if what[:1] in "AEFHILMNORSX" else "a"     # an STL, a PLY
    st = stat_asset_file(p, missing="file not found", unreadable="cannot read file",
                         directory=f"is a directory, not {article} {what} file")
    if st.st_size > limit:
        raise AssetError.at(p, f"file is {st.st_size} bytes; {what} files over "
                               f"{limit / 1024 ** 3:g} GiB are not loaded")
    try:
        return p.read_bytes()
    except OSError as e:
        raise AssetError.at(p, f"cannot read file: {e.strerror or e}") from None
