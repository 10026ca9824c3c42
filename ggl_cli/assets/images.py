"""Texture images: PNG, JPEG, BMP and TGA files -> RGBA uint8 pixels (row 0 = top).

Owns decoding with Pillow, converting every mode (palette, grayscale, 16-bit grayscale,
alpha, CMYK...) to 8-bit RGBA, and turning every way a file can be bad into an
:class:`AssetError` naming the file: missing, a directory, unknown format, corrupt or
truncated, larger than ``max_size`` on a side, or a decompression bomb. Never a traceback.

Decompression bombs: sizes are checked from the header, before any pixel is decoded. Pillow's
own guard (``Image.MAX_IMAGE_PIXELS``) raises for images over twice that many pixels; it is
raised here to cover ``DEFAULT_MAX_SIZE`` squared, and its error is reported as "too large".

EXIF orientation (tag 0x0112, what cameras write for a photo taken in portrait) is applied
after decoding, the way :func:`PIL.ImageOps.exif_transpose` and image viewers do, so the
pixels come out upright: orientations 5 to 8 swap width and height. A missing, unreadable
or out-of-range tag means "as stored". The size limits are checked on the stored size,
which is the same pair of sides.
"""

from __future__ import annotations

import io
import warnings as _pywarnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image, UnidentifiedImageError

from ..errors import AssetError
from .files import stat_asset_file
from .registry_names import IMAGE_EXTENSIONS

DEFAULT_MAX_SIZE = 16384
SUPPORTED_IMAGE_EXTENSIONS: tuple[str, ...] = IMAGE_EXTENSIONS
_FORMATS = ("PNG", "JPEG", "BMP", "TGA")        # Pillow format names we accept
#: images held inside a model file (glTF ``image/webp`` with EXT_texture_webp) may also be WebP
_EMBEDDED_FORMATS = (*_FORMATS, "WEBP")

# Pillow refuses images over 2 * MAX_IMAGE_PIXELS; let our max_size check speak first
if Image.MAX_IMAGE_PIXELS is not None and Image.MAX_IMAGE_PIXELS < DEFAULT_MAX_SIZE ** 2 // 2:
    Image.MAX_IMAGE_PIXELS = DEFAULT_MAX_SIZE ** 2 // 2


@dataclass(frozen=True, eq=False)
class ImageData:
    """Decoded image: ``pixels`` (H, W, 4) uint8 RGBA, row 0 is the top row of the image.

    ``has_alpha`` says the source carries transparency (an alpha channel or a transparent
    palette entry / colour key), whether or not any pixel actually uses it.
    """

    pixels: np.ndarray
    width: int
    height: int
    source: str
    has_alpha: bool


def _supported() -> str:
    return " ".join(SUPPORTED_IMAGE_EXTENSIONS)


def load_image(path: str | Path, max_size: int = DEFAULT_MAX_SIZE, data: bytes | None = None) -> ImageData:
    """Decode ``path`` to RGBA (or ``data``, an image held inside another file, which ``path``
    then names in messages). Raises AssetError for every kind of bad file."""
    p = Path(path)
    if data is None:
        st = stat_asset_file(p, missing="image file not found", unreadable="cannot read image",
                             directory="is a directory, not an image")
        if st.st_size == 0:
            raise AssetError.at(p, "image file is empty")
    elif not data:
        raise AssetError.at(p, "image is empty")
    source = p if data is None else io.BytesIO(data)
    try:
        with _pywarnings.catch_warnings():
            _pywarnings.simplefilter("ignore", Image.DecompressionBombWarning)
            # "Corrupt EXIF data" and the like: the texture still decodes, and loads stay quiet
            _pywarnings.filterwarnings("ignore", category=UserWarning, module=r"PIL\.")
            with Image.open(source, formats=_FORMATS if data is None else _EMBEDDED_FORMATS) as img:
                w, h = img.size
                if w <= 0 or h <= 0:
                    raise AssetError.at(p, f"image has no pixels ({w}x{h})")
                if w > max_size or h > max_size:
                    raise AssetError.at(p, f"image is {w}x{h} pixels; the limit is "
                                           f"{max_size} on either side")
                try:
                    img.load()
                except (OSError, SyntaxError, ValueError, EOFError, IndexError,
                        TypeError) as e:
                    raise AssetError.at(p, f"corrupt or truncated {img.format} image "
                                           f"({e})") from None
                pixels, has_alpha = _to_rgba(img)
                pixels = apply_orientation(pixels, exif_orientation(img))
    except AssetError:
        raise
    except Image.DecompressionBombError as e:
        raise AssetError.at(p, f"image is too large to decode safely ({e})") from None
    except UnidentifiedImageError:
        kind = _sniff(p, data)
        if kind:
            raise AssetError.at(p, f"corrupt or truncated {kind} image") from None
        raise AssetError.at(p, "unknown image format; supported: " + _supported()) from None
    except PermissionError as e:
        raise AssetError.at(p, f"cannot read image: {e.strerror or e}") from None
    except MemoryError:
        raise AssetError.at(p, "image too large to decode (out of memory)") from None
    except (OSError, SyntaxError, ValueError, EOFError, IndexError, TypeError,
            KeyError, ZeroDivisionError) as e:
        raise AssetError.at(p, f"corrupt image ({e})") from None
    return ImageData(pixels=pixels, width=int(pixels.shape[1]), height=int(pixels.shape[0]),
                     source=str(p), has_alpha=has_alpha)


def exif_orientation(img: Image.Image) -> int:
    """The EXIF orientation of a decoded image, 1 to 8; 1 when absent or unreadable."""
    try:
        value = img.getexif().get(0x0112, 1)
    except Exception:              # a damaged EXIF block must not make the texture fail
        return 1
    return value if isinstance(value, int) and 1 <= value <= 8 else 1


def apply_orientation(pixels: np.ndarray, orientation: int) -> np.ndarray:
    """Turn stored pixels (H, W, C) upright for EXIF ``orientation`` (the transposition
    :func:`PIL.ImageOps.exif_transpose` makes); a new C-contiguous array unless it is 1."""
    if orientation == 2:
        out = pixels[:, ::-1]                        # mirrored left-right
    elif orientation == 3:
        out = pixels[::-1, ::-1]                     # rotated 180
    elif orientation == 4:
        out = pixels[::-1]                           # mirrored top-bottom
    elif orientation == 5:
        out = pixels.transpose(1, 0, 2)              # mirrored along the main diagonal
    elif orientation == 6:
        out = np.rot90(pixels, k=-1)                 # stored rotated 90 left: turn it right
    elif orientation == 7:
        out = pixels[::-1, ::-1].transpose(1, 0, 2)  # mirrored along the other diagonal
    elif orientation == 8:
        out = np.rot90(pixels, k=1)                  # stored rotated 90 right: turn it left
    else:
        return pixels
    return np.ascontiguousarray(out)


_MAGIC = ((b"\x89PNG\r\n\x1a\n", "PNG"), (b"\xff\xd8\xff", "JPEG"), (b"BM", "BMP"))


def _sniff(p: Path, data: bytes | None = None) -> str | None:
    """The format a file's (or ``data``'s) first bytes claim, for a better message when Pillow
    gives up."""
    if data is not None:
        head = data[:8]
    else:
        try:
            with open(p, "rb") as f:
                head = f.read(8)
        except OSError:
            return None
    for magic, name in _MAGIC:
        if head.startswith(magic):
            return name
    return None


def _to_rgba(img: Image.Image) -> tuple[np.ndarray, bool]:
    """Any Pillow mode -> (H, W, 4) uint8 and whether the source had transparency."""
    mode = img.mode
    has_alpha = mode in ("RGBA", "LA", "PA", "RGBa", "La") or "transparency" in img.info
    if mode.startswith("I;16") or mode == "I":
        a = np.asarray(img)
        a = a.astype(np.int64)
        if mode == "I" and a.max(initial=0) <= 255 and img.format != "PNG":
            g = a.astype(np.uint8)
        else:
            g = ((np.clip(a, 0, 65535) + 128) // 257).astype(np.uint8)   # 16 -> 8 bit
        out = np.empty(g.shape + (4,), np.uint8)
        out[..., :3] = g[..., None]
        out[..., 3] = 255
        return out, has_alpha
    if mode == "F":
        g = np.clip(np.asarray(img), 0.0, 255.0).astype(np.uint8)
        out = np.empty(g.shape + (4,), np.uint8)
        out[..., :3] = g[..., None]
        out[..., 3] = 255
        return out, False
    if mode != "RGBA":
        img = img.convert("RGBA")     # palette (with transparency), L, LA, RGB, CMYK, 1...
    return np.array(img, dtype=np.uint8), has_alpha
