"""On-disk cache of prefiltered environments and the BRDF LUT (``gpu/environment.py`` makes them),
so the second render of a scene with a 2k HDR pays nothing for prefiltering.

Entries live beside the mesh cache's, in the same folder, format and size cap
(``assets/diskcache.py``: a JSON header, then 64-byte aligned little-endian arrays; written
to a temporary file and renamed; least recently used pruned first; ``ggl cache info`` counts
them and ``ggl cache clear`` removes them), as ``<key[:2]>/<key>.gglenv``. A key is the sha256
of the prefilter version and sizes and of the source images' keys, which carry each file's path,
mtime and size (``path@mtime_ns:size``): an edited image is a new key, like an edited mesh (the
old entry ages out). A damaged entry is deleted and made again; a cache that cannot be written
never fails a render.
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np

from .diskcache import (
    ALIGN,
    _layout,
    _read_entry_file,
    _touch,
    cache_limit,
    default_cache_root,
    prune_cache,
    write_entry_file,
)

SUFFIX = ".gglenv"
FORMAT = 1
_DTYPES = {"<f2": np.float16, "<f4": np.float32, "|u1": np.uint8}


def content_key(kind: str, version: int, parts: tuple[str, ...]) -> str:
    h = hashlib.sha256(f"ggl-env:{FORMAT}:{kind}:{version}\0".encode())
    for p in parts:
        h.update(p.encode("utf-8", "surrogateescape") + b"\0")
    return h.hexdigest()


class EnvironmentDiskCache:
    """Arrays by key under ``root`` (default: the mesh cache's folder)."""

    def __init__(self, root: str | Path | None = None, max_bytes: int | None = None):
        self.root = Path(root) if root is not None else default_cache_root()
        self.max_bytes = max_bytes if max_bytes is not None else cache_limit()[0]
        self.hits = self.misses = self.writes = self.corrupt = 0

    def path(self, key: str) -> Path:
        return self.root / key[:2] / f"{key}{SUFFIX}"

    def load(self, key: str, copy: bool = True) -> dict[str, np.ndarray] | None:
        """The arrays stored under ``key`` (read into memory), or None. ``copy=False``: read-only
        views of the entry (a big one stays memory-mapped while they live)."""
        path = self.path(key)
        try:
            with open(path, "rb") as f:
                header, buf = _read_entry_file(f)
        except OSError:
            self.misses += 1
            return None
        except Exception:
            self._damaged(path)
            return None
        try:
            if header.get("format") != FORMAT or header.get("key") != key:
                raise ValueError("entry does not match its key")
            out = {}
            for name, d in header["arrays"].items():
                dtype = _DTYPES[d["dtype"]]
                shape = tuple(int(x) for x in d["shape"])
                offset = int(d["offset"])
                count = math.prod(shape)
                end = offset + count * np.dtype(dtype).itemsize
                if any(x < 0 for x in shape) or offset % ALIGN or end > header["size"]:
                    raise ValueError(f"bad array {name}")
                if copy:        # no view may outlive this loop: the map is closed below
                    out[name] = np.frombuffer(buf, dtype, count=count, offset=offset).reshape(shape).copy()
                else:
                    out[name] = np.frombuffer(buf, dtype, count=count, offset=offset).reshape(shape)
        except Exception:
            self._damaged(path)
            return None
        finally:
            if copy and hasattr(buf, "close"):
                buf.close()
        self.hits += 1
        _touch(path)
        return out

    def _damaged(self, path: Path) -> None:
        self.corrupt += 1
        self.misses += 1
        try:
            path.unlink()
        except OSError:
            pass
        return None

    def store(self, key: str, arrays: dict[str, np.ndarray]) -> None:
        arrays = {k: np.ascontiguousarray(v) for k, v in arrays.items()}
        head, layout, total = _layout({"format": FORMAT, "key": key}, arrays)
        if total > self.max_bytes:
            return
        path = self.path(key)
        try:
            write_entry_file(path, head, layout, arrays)
            self.writes += 1
        except OSError:
            return
        prune_cache(self.root, self.max_bytes, keep={path})

