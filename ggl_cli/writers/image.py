"""Still images: PNG (default, with optional tEXt metadata) and JPEG, deterministic bytes."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from ..errors import OptionError
from .atomic import write_bytes_atomic

STILL_EXTENSIONS = (".png", ".jpg", ".jpeg")


def encode_png(pixels: np.ndarray, metadata: dict[str, str] | None = None) -> bytes:
    from PIL import Image, PngImagePlugin
    info = None
    if metadata:
        info = PngImagePlugin.PngInfo()
        for k in sorted(metadata):
            info.add_text(k, str(metadata[k]))
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(pixels)).save(buf, format="PNG", pnginfo=info, compress_level=6)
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
