"""Checks every asset loader makes before reading a file: it exists, is readable, is not a
folder. Each loader passes its own wording (an image, an OBJ file, ...)."""

from __future__ import annotations

import os
import stat as _stat
from pathlib import Path

from ..errors import AssetError


def stat_asset_file(p: Path, *, missing: str, unreadable: str, directory: str) -> os.stat_result:
    """``os.stat`` of ``p``, or an AssetError naming it: ``missing`` when it does not exist,
    ``unreadable: <reason>`` when it cannot be read, ``directory`` when it is a folder."""
    try:
        st = p.stat()
    except FileNotFoundError:
        raise AssetError.at(p, missing) from None
    except OSError as e:
        raise AssetError.at(p, f"{unreadable}: {e.strerror or e}") from None
    if _stat.S_ISDIR(st.st_mode):
        raise AssetError.at(p, directory)
    return st
