"""Overlay (CONTRACT.md "Composition"): image sprites and text drawn over the finished frame.

The layers of a frame (:class:`~ggl_cli.renderlist.OverlayImage`,
:class:`~ggl_cli.renderlist.OverlayText`, built by ``compile/overlay.py``) are composited on
the CPU onto the read-back 8-bit frame, after everything the GPU drew (the main view and the
insets), in file order, in the 8-bit space the PNG holds (sRGB-encoded or linear, per
``output.color_space``)::

    out = round(a * src + (1 - a) * dst),   a = pixel alpha / 255 * opacity

so an opaque sprite pixel at scale 1 and opacity 1 is copied exactly. Positions are output
pixels from the top-left (the layer's top-left pixel); whatever falls outside the frame is
clipped, negative positions included.

- A sprite's pixels are the image file's 8-bit RGBA as stored (a PNG's sRGB values are not
  converted). ``scale`` other than 1 resamples it with Pillow's Lanczos filter (alpha
  premultiplied, Pillow's own handling of RGBA) to ``round(width * scale)`` by
  ``round(height * scale)``; only the part inside the frame is resampled.
- A text is drawn with FreeType antialiasing in its colour (linear RGB in the scene, encoded
  for the output by the compiler) from Pillow's bundled font (Aileron Regular,
  :func:`PIL.ImageFont.load_default`) or a TrueType/OpenType ``font`` file, with Pillow's
  basic layout (the same on every install; no complex-script shaping). ``size`` is the
  font's pixel height (its em size). Lines split at ``"\\n"``; each line is
  ``ascent + descent`` pixels high (:meth:`FreeTypeFont.getmetrics`), its baseline ``ascent``
  below the line's top; the box is as wide as the longest line's advance
  (:meth:`FreeTypeFont.getlength`, rounded up) and ink outside the box is clipped.
- Placeholders: ``{frame}`` (the frame number), ``{time}`` (seconds; ``12.50``: two decimals
  unless a format spec says otherwise) and ``{shot}`` (the shot's name; empty without shots),
  each with an optional Python format spec (``{frame:04d}``, ``{time:.1f}``, ``{shot:>8}``)
  and conversion (``!r``); ``{{`` and ``}}`` are literal braces. :func:`template_problem`
  is the validation's check (an unknown placeholder is a scene error at the text's line).

Decoded sprites are the asset library's images; resampled sprites, fonts and rendered texts
are kept in small least-recently-used caches, so the frames of a sequence do not rasterise
an unchanged text again.
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from ..errors import AssetError
from ..renderlist import OverlayImage, OverlayText
from .templates import PLACEHOLDERS, TIME_FORMAT, fill, template_problem  # noqa: F401 (re-exported)

# -- caches ------------------------------------------------------------------------------------

class _Lru:
    """A small least-recently-used cache (thread-safe; values made by ``make`` outside the lock)."""

    def __init__(self, size: int):
        self.size = size
        self.items: OrderedDict[Any, Any] = OrderedDict()
        self.lock = threading.Lock()
        self.hits = 0
        self.misses = 0

    def get(self, key: Any, make: Callable[[], Any]) -> Any:
        with self.lock:
            if key in self.items:
                self.items.move_to_end(key)
                self.hits += 1
                return self.items[key]
            self.misses += 1
        value = make()
        with self.lock:
            self.items[key] = value
            while len(self.items) > self.size:
                self.items.popitem(last=False)
        return value

    def clear(self) -> None:
        with self.lock:
            self.items.clear()


FONTS = _Lru(16)          # (font key, size) -> FreeTypeFont
TEXTS = _Lru(64)          # (font key, size, text) -> (h, w) uint8 coverage
SPRITES = _Lru(16)        # (image key, scaled size, visible box) -> (h, w, 4) uint8 RGBA
_default_font_bytes: bytes | None = None


def _bundled_font_data() -> bytes:
    """Pillow's bundled Aileron Regular (the bytes :func:`PIL.ImageFont.load_default` reads)."""
    global _default_font_bytes
    if _default_font_bytes is None:
        from PIL import ImageFont
        font = ImageFont.load_default(size=10)
        source: Any = getattr(font, "path", None)
        if not isinstance(font, ImageFont.FreeTypeFont) or not hasattr(source, "getvalue"):
            raise AssetError.at("ggl", "overlay text needs Pillow 10.1 or later built with FreeType")
        _default_font_bytes = bytes(source.getvalue())
    return _default_font_bytes


def _open_font(key: str | None, size: int):
    from io import BytesIO

    from PIL import ImageFont
    basic = ImageFont.Layout.BASIC
    if key is None:
        return ImageFont.truetype(BytesIO(_bundled_font_data()), size, layout_engine=basic)
    from ..assets.files import stat_asset_file
    from ..assets.library import key_path
    path = key_path(key)
    stat_asset_file(path, missing="font file not found", unreadable="cannot read font file",
                    directory="is a directory, not a font file")
    try:
        with open(path, "rb") as f:
            data = f.read()
        return ImageFont.truetype(BytesIO(data), size, layout_engine=basic)
    except OSError as e:
        raise AssetError.at(path, f"not a font file FreeType can read ({e}): use a TrueType or OpenType "
                                  "font (.ttf, .otf)") from None
    except (ValueError, MemoryError) as e:
        raise AssetError.at(path, f"cannot load font ({e})") from None


def load_font(key: str | None, size: int):
    """The font of a text layer: the file under ``key`` (an asset library file key), or Pillow's
    bundled font for None, at ``size`` pixels. Raises AssetError naming a bad file."""
    return FONTS.get((key, size), lambda: _open_font(key, size))


def text_box(font, text: str) -> tuple[int, int]:
    """(width, height) of a text's box in pixels (see the module docstring)."""
    ascent, descent = font.getmetrics()
    lines = text.split("\n")
    return max(math.ceil(font.getlength(line)) for line in lines), (ascent + descent) * len(lines)


def _rasterise(font, text: str) -> np.ndarray:
    from PIL import Image, ImageDraw
    width, height = text_box(font, text)
    if width <= 0 or height <= 0:
        return np.zeros((max(height, 0), max(width, 0)), np.uint8)
    img = Image.new("L", (width, height), 0)
    draw = ImageDraw.Draw(img)
    line_height = height // len(text.split("\n"))
    for i, line in enumerate(text.split("\n")):
        draw.text((0, i * line_height), line, fill=255, font=font, anchor="la")
    mask = np.asarray(img, dtype=np.uint8)
    mask.setflags(write=False)
    return mask


def text_mask(font_key: str | None, size: int, text: str) -> np.ndarray:
    """A text's coverage (h, w) uint8, 255 = fully covered (cached)."""
    return TEXTS.get((font_key, size, text), lambda: _rasterise(load_font(font_key, size), text))


# -- compositing -------------------------------------------------------------------------------

def _blend(out: np.ndarray, x: int, y: int, src, alpha: np.ndarray, opacity: float) -> None:
    """Blend ``src`` ((h, w, 3) uint8, or one RGB colour) with coverage ``alpha`` ((h, w)
    uint8) times ``opacity`` into ``out`` at (x, y), clipped to ``out``."""
    height, width = alpha.shape
    x0, y0 = max(x, 0), max(y, 0)
    x1, y1 = min(x + width, out.shape[1]), min(y + height, out.shape[0])
    if x1 <= x0 or y1 <= y0 or opacity <= 0.0:
        return
    a = alpha[y0 - y:y1 - y, x0 - x:x1 - x]
    if not a.any():
        return
    if isinstance(src, np.ndarray):
        s = src[y0 - y:y1 - y, x0 - x:x1 - x, :3].astype(np.float64)
    else:
        s = np.asarray(src, np.float64).reshape(1, 1, 3)
    dst = out[y0:y1, x0:x1]
    k = (a.astype(np.float64) * (opacity / 255.0))[..., None]
    mixed = np.floor(k * s + (1.0 - k) * dst.astype(np.float64) + 0.5)
    dst[...] = np.clip(mixed, 0, 255).astype(np.uint8)


def _scaled_sprite(layer: OverlayImage, pixels: np.ndarray, frame_size: tuple[int, int]):
    """The visible part of a resampled sprite: ((h, w, 4) uint8, its top-left in the frame)."""
    h, w = pixels.shape[:2]
    sw, sh = max(1, round(w * layer.scale)), max(1, round(h * layer.scale))
    x, y = layer.position
    fw, fh = frame_size
    vx0, vy0 = max(0, -x), max(0, -y)
    vx1, vy1 = min(sw, fw - x), min(sh, fh - y)
    if vx1 <= vx0 or vy1 <= vy0:
        return None, (0, 0)

    def make() -> np.ndarray:
        from PIL import Image
        img = Image.fromarray(np.ascontiguousarray(pixels), "RGBA")
        box = (vx0 * w / sw, vy0 * h / sh, vx1 * w / sw, vy1 * h / sh)
        part = np.asarray(img.resize((vx1 - vx0, vy1 - vy0), Image.Resampling.LANCZOS, box=box), np.uint8)
        part.setflags(write=False)
        return part

    part = SPRITES.get((layer.key, sw, sh, vx0, vy0, vx1, vy1), make)
    return part, (x + vx0, y + vy0)


def composite(pixels: np.ndarray, layers, library, values: Mapping[str, object]) -> np.ndarray:
    """``pixels`` ((h, w, 3) uint8, row 0 at the top) with the overlay ``layers`` drawn over
    it in order; a new array. ``library`` holds the sprites' images (the asset library);
    ``values`` fill the texts' placeholders: ``frame``, ``time``, ``shot``."""
    out = np.array(pixels, dtype=np.uint8, copy=True)
    for layer in layers:
        if isinstance(layer, OverlayImage):
            rgba = library.image(layer.key).pixels
            if layer.scale == 1.0:
                x, y = layer.position
            else:
                rgba, (x, y) = _scaled_sprite(layer, rgba, (out.shape[1], out.shape[0]))
                if rgba is None:
                    continue
            _blend(out, x, y, rgba, rgba[..., 3], layer.opacity)
        elif isinstance(layer, OverlayText):
            text = fill(layer.template, values)
            if not text:
                continue
            mask = text_mask(layer.font, layer.size, text)
            _blend(out, layer.position[0], layer.position[1], layer.color, mask, layer.opacity)
        else:
            raise TypeError(f"not an overlay layer: {layer!r}")
    return out
