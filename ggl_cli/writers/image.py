"""Still images: PNG (default, with optional tEXt metadata) and JPEG, deterministic bytes."""

from __future__ import annotations

import io
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ..errors import OptionError
from .atomic import write_bytes_atomic

STILL_EXTENSIONS = (".png", ".jpg", ".jpeg")


#: Text chunks written first, in this order (then any others, sorted): what an image records.
PNG_TEXT_ORDER = ("renderer", "gl_version", "ggl_version", "scene")
PNG_COMPRESS_LEVEL = 6      # fixed: changing it changes the bytes of every golden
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


def encode_png(pixels: np.ndarray, metadata: Mapping[str, object] | None = None,
               level: int = PNG_COMPRESS_LEVEL) -> bytes:
    """Deterministic PNG bytes (no timestamps, fixed chunk order and zlib ``level``) of a uint8
    (H, W, 3|4) image, with ``metadata`` as text chunks."""
    from PIL import Image, PngImagePlugin
    a = np.ascontiguousarray(pixels)
    info = PngImagePlugin.PngInfo()
    for k, v in png_text_items(metadata):
        info.add_text(k, v)
    buf = io.BytesIO()
    Image.fromarray(a, "RGBA" if a.ndim == 3 and a.shape[2] == 4 else "RGB").save(
        buf, format="PNG", pnginfo=info, compress_level=level, optimize=False)
    return buf.getvalue()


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
