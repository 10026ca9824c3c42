"""Animated GIF through Pillow, written frame by frame (memory stays at one frame).

* One palette for the whole clip (no colour flicker between frames): 256 colours by median cut
  from a sample of up to :data:`SAMPLE_FRAMES` frames spread over the clip, each reduced to
  about 64k pixels; the sample frames are rendered first and kept, so no frame renders twice.
  Frames are mapped to the palette without dithering (dither noise crawls from frame to frame).
* Delays: a GIF counts in hundredths of a second, so frame ``i`` shows for
  ``round(100 (i + 1) / fps) - round(100 i / fps)`` of them: the delays alternate where needed
  (25 fps: 4 each; 24 fps: 4, 4, 4, 5, ...) and the clip's total is ``round(100 frames / fps)``.
* Loops forever (NETSCAPE2.0, count 0). Every frame is a full frame (no disposal tricks), so
  the GIF has exactly as many frames as were rendered.
* The file is written under a temp name beside the target and renamed when complete.
"""

from __future__ import annotations

import itertools
import struct
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..writers.atomic import commit_temp, discard_temp, temp_name

SAMPLE_FRAMES = 8
SAMPLE_PIXELS = 65_536


def gif_delays(count: int, fps: float) -> list[int]:
    """Per-frame delays in 1/100 s whose running sum tracks ``i / fps`` (total ``round(100 count / fps)``)."""
    edges = [round(100 * i / fps) for i in range(count + 1)]
    return [max(0, b - a) for a, b in itertools.pairwise(edges)]


def sample_frames(frames: Sequence[int], most: int = SAMPLE_FRAMES) -> list[int]:
    """Up to ``most`` frames spread evenly over ``frames``, the first and last included."""
    n = len(frames)
    if n <= most:
        return list(frames)
    return sorted({frames[round(i * (n - 1) / (most - 1))] for i in range(most)})


def build_palette(samples: Sequence[np.ndarray]):
    """A 256-colour ``P`` image whose palette serves every sample (median cut)."""
    from PIL import Image
    parts = []
    for px in samples:
        h, w = px.shape[:2]
        step = max(1, int(np.ceil(np.sqrt(h * w / SAMPLE_PIXELS))))
        parts.append(np.ascontiguousarray(px[::step, ::step, :3]).reshape(-1, 3))
    colours = np.concatenate(parts)
    width = 256
    rows = -(-len(colours) // width)
    pad = rows * width - len(colours)
    if pad:
        colours = np.concatenate([colours, np.repeat(colours[-1:], pad, axis=0)])
    strip = Image.fromarray(colours.reshape(rows, width, 3), "RGB")
    pal = strip.quantize(colors=256, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    entries = pal.getpalette() or []
    entries = (entries + [0] * 768)[:768]               # always a full 256-entry table
    out = Image.new("P", (1, 1))
    out.putpalette(entries)
    return out


class GifSink:
    """One GIF being written; see the module's docstring. ``palette`` from :func:`build_palette`."""

    def __init__(self, target: Path, width: int, height: int, delays: Sequence[int], palette):
        self.target = Path(target)
        self.size = (width, height)
        self.delays = list(delays)
        self.palette = palette
        self.frames = 0
        self._tmp: Path | None = temp_name(self.target)
        self._fh = open(self._tmp, "wb")  # noqa: SIM115 (closed by finish or abort)
        table = bytes(palette.getpalette()[:768])
        self._fh.write(b"GIF89a" + struct.pack("<HHBBB", width, height, 0xF7, 0, 0) + table
                       + b"!\xff\x0bNETSCAPE2.0\x03\x01" + struct.pack("<H", 0) + b"\x00")

    def write(self, frame: int, pixels: np.ndarray) -> None:
        from PIL import GifImagePlugin, Image
        im = Image.fromarray(np.ascontiguousarray(pixels[..., :3]), "RGB")
        p = im.quantize(palette=self.palette, dither=Image.Dither.NONE)
        delay = self.delays[self.frames] if self.frames < len(self.delays) else self.delays[-1]
        # A graphics control block with this frame's delay (disposal: none), then the image
        # (local header without a colour table: the global one, and Pillow's LZW data).
        gce = b"!\xf9\x04\x00" + struct.pack("<H", delay) + b"\x00\x00"
        chunks = GifImagePlugin.getdata(p)
        data = b"".join(chunks)
        if data[:1] == b"!":                  # Pillow wrote its own control block (it does for a duration)
            data = data[8:]
        self._fh.write(gce + data)
        self.frames += 1

    def finish(self) -> Path:
        assert self._tmp is not None
        self._fh.write(b";")
        self._fh.close()
        commit_temp(self._tmp, self.target)
        self._tmp = None
        return self.target

    def abort(self) -> None:
        try:
            self._fh.close()
        except OSError:
            pass
        discard_temp(self._tmp)
        self._tmp = None


__all__ = ["GifSink", "build_palette", "gif_delays", "sample_frames"]
