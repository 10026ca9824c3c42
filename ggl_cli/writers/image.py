"""Still images: PNG (default, with optional tEXt metadata) and JPEG, deterministic bytes."""

from __future__ import annotations

import io
import struct
import zlib
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ..errors import OptionError
from .atomic import write_bytes_atomic

STILL_EXTENSIONS = (".png", ".jpg", ".jpeg")


#: Text chunks written first, in this order (then any others, sorted): what an image records.
PNG_TEXT_ORDER = ("renderer", "gl_version", "ggl_version", "scene")
PNG_COMPRESS_LEVEL = 6      # fixed: changing it (or the encoder) changes the bytes of every golden
#: zlib level of the frames of an animated scene (a sequence's, and a still of one of its
#: frames): 2.3x faster to encode than level 6 for about 12% more bytes (Blender's default
#: PNG compression, 15%, is about as light).
FRAME_COMPRESS_LEVEL = 1


def png_text_items(meta: Mapping[str, object] | None) -> list[tuple[str, str]]:
    meta = meta or {}
    items: list[tuple[str, str]] = []
    for key in list(PNG_TEXT_ORDER) + sorted(k for k in meta if k not in PNG_TEXT_ORDER):
        if key not in meta or meta[key] is None:
            continue
        if not isinstance(key, str) or not 1 <= len(key) <= 79:
            raise ValueError(f"PNG text key must be 1..79 characters, got {key!r}")
        try:
            key.encode("latin-1")
        except UnicodeEncodeError:
            raise ValueError(f"PNG text key must be latin-1, got {key!r}") from None
        items.append((key, str(meta[key])))
    return items


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def _text_chunk(key: str, value: str) -> bytes:
    """tEXt when the value is Latin-1 (what Pillow writes too), else an uncompressed iTXt."""
    try:
        return _chunk(b"tEXt", key.encode("latin-1") + b"\0" + value.encode("latin-1"))
    except UnicodeEncodeError:
        return _chunk(b"iTXt", key.encode("latin-1") + b"\0\0\0\0\0" + value.encode("utf-8"))


#: Rows deflated at once: bounds the filtered copy of a huge image.
_ROWS = 256


def encode_png(pixels: np.ndarray, metadata: Mapping[str, object] | None = None,
               level: int = PNG_COMPRESS_LEVEL) -> bytes:
    """Deterministic PNG bytes (no timestamps, fixed chunk order, filter None on every row,
    zlib ``level``) of a uint8 (H, W, 3|4) image, with ``metadata`` as text chunks before the
    image data. Written with zlib directly: it needs no Pillow import (about 20 ms of every
    ``ggl render``) and encodes rendered images about 2.5x faster than Pillow's adaptive
    filters; files come out between about 15% smaller and 50% larger (renders have large flat
    areas, where filters gain little)."""
    a = np.ascontiguousarray(pixels, np.uint8)
    if a.ndim != 3 or a.shape[2] not in (3, 4):
        raise ValueError(f"encode_png needs a (height, width, 3 or 4) uint8 image, got shape {a.shape}")
    h, w, c = a.shape
    out = [b"\x89PNG\r\n\x1a\n",
           _chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2 if c == 3 else 6, 0, 0, 0))]
    out += [_text_chunk(k, v) for k, v in png_text_items(metadata)]
    deflate = zlib.compressobj(level)
    data = []
    rows = a.reshape(h, w * c)
    for first in range(0, h, _ROWS):
        block = rows[first:first + _ROWS]
        filtered = np.zeros((len(block), 1 + w * c), np.uint8)     # filter byte 0: None
        filtered[:, 1:] = block
        data.append(deflate.compress(filtered.tobytes()))
    data.append(deflate.flush())
    out += [_chunk(b"IDAT", b"".join(data)), _chunk(b"IEND", b"")]
    return b"".join(out)


def encode_image(pixels: np.ndarray, suffix: str, metadata: dict[str, str] | None = None) -> bytes:
    suffix = suffix.lower()
    if suffix == ".png":
        return encode_png(pixels, metadata)
    if suffix in (".jpg", ".jpeg"):
        from PIL import Image
        buf = io.BytesIO()
        Image.fromarray(np.ascontiguousarray(pixels)).save(buf, format="JPEG", quality=95)
        return buf.getvalue()
    raise OptionError(f"unsupported output type '{suffix}': use one of {', '.join(STILL_EXTENSIONS)}")


def check_output_path(path: Path) -> None:
    if path.suffix.lower() not in STILL_EXTENSIONS:
        raise OptionError(f"{path}: unsupported output type '{path.suffix or '(none)'}': use one of "
                          f"{', '.join(STILL_EXTENSIONS)}")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise OptionError(f"{path}: output folder {parent} does not exist")
    if path.is_dir():
        raise OptionError(f"{path}: is a directory")


def write_image(path: str | Path, pixels: np.ndarray, metadata: dict[str, str] | None = None) -> Path:
    path = Path(path)
    check_output_path(path)
    write_bytes_atomic(path, encode_image(pixels, path.suffix, metadata))
    return path
