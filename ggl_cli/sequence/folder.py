"""The folder of frames: complete-frame checks for ``--resume``, temp-file sweeping, and the
PNG writer (every frame written atomically: a temp name in the folder, then a rename).

A *complete* frame is a PNG that decodes fully, with the clip's size and RGB pixels; anything
else under a frame's name (a truncated file from another tool, a wrong size) is rendered
again. Temp files (``.frame_0012.png.<random>.tmp``, see :mod:`ggl_cli.writers.atomic`) are
what a killed run can leave: they are removed when a run starts and when it ends.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from ..writers.atomic import temp_pattern, write_bytes_atomic
from .plan import FRAME_PREFIX, Plan


def is_complete(path: Path, width: int, height: int) -> bool:
    """``path`` is a PNG that decodes fully to ``width`` x ``height`` RGB pixels."""
    from PIL import Image
    try:
        with Image.open(path) as im:
            if im.format != "PNG" or im.size != (width, height) or im.mode != "RGB":
                return False
            im.load()
        return True
    except Exception:            # missing, truncated, not an image: not complete
        return False


def complete_frames(plan: Plan, width: int, height: int, threads: int = 2, aovs: tuple[str, ...] = ()) -> set[int]:
    """The frames of ``plan`` already complete in its folder (decoded in a few threads:
    Pillow's decoder releases the GIL); with ``aovs``, only those whose AOV files are too."""
    candidates = [f for f in plan.frames if plan.frame_path(f).is_file()]
    if not candidates:
        return set()
    with ThreadPoolExecutor(max_workers=threads) as pool:
        ok = list(pool.map(lambda f: is_complete(plan.frame_path(f), width, height)
                           and _aovs_complete(plan.frame_path(f), aovs, width, height), candidates))
    return {f for f, good in zip(candidates, ok) if good}


def sweep_temp_files(folder: Path, names: Iterable[str] = (f"{FRAME_PREFIX}*.png", f"{FRAME_PREFIX}*.id.json")) -> int:
    """Remove the temp files an interrupted or killed run left in ``folder`` for files named
    like ``names`` (globs). Returns how many were removed."""
    removed = 0
    if not folder.is_dir():
        return 0
    for name in names:
        for tmp in folder.glob(temp_pattern(name)):
            try:
                tmp.unlink()
                removed += 1
            except OSError:
                pass
    return removed


def frame_metadata(base: Mapping[str, str], frame: int) -> dict[str, str]:
    """A frame's PNG text chunks: the still's (renderer, versions, scene) and its number (a
    still of frame K of an animated scene carries the same, so the bytes are the same)."""
    return {**base, "frame": str(frame)}


def encode_frame(pixels: np.ndarray, base_meta: Mapping[str, str], frame: int) -> bytes:
    """A frame's PNG bytes: its metadata, zlib level ``FRAME_COMPRESS_LEVEL`` (fast)."""
    from ..writers.image import FRAME_COMPRESS_LEVEL, encode_png
    return encode_png(pixels, frame_metadata(base_meta, frame), level=FRAME_COMPRESS_LEVEL)


def encode_still(pixels: np.ndarray, base_meta: Mapping[str, str], suffix: str, frame: int,
                 animated: bool) -> bytes:
    """The bytes of a still written to a file with ``suffix`` (what ``ggl render -o`` writes,
    and the API's ``Result.save``): a PNG of a frame of an animated scene is encoded as the
    frames of a sequence are (its frame number recorded, the frames' zlib level), so
    ``--frame K -o x.png`` has the bytes of the sequence's frame K."""
    if animated and suffix.lower() == ".png":
        return encode_frame(pixels, base_meta, frame)
    from ..writers.image import encode_image
    return encode_image(pixels, suffix, dict(base_meta))


def write_frame(path: Path, pixels: np.ndarray, base_meta: Mapping[str, str], frame: int,
                aov: tuple | None = None) -> Path:
    """Encode and write one frame atomically (safe to call from several threads); ``aov``: its
    ``--aov`` arrays and id names, encoded too and written (atomically each) before the frame."""
    if aov is not None:
        from ..writers.aov import aov_files, write_with_aovs
        data = encode_frame(pixels, base_meta, frame)
        write_with_aovs(path, data, aov_files(*aov))
        return path
    return write_bytes_atomic(path, encode_frame(pixels, base_meta, frame))


def _aovs_complete(path: Path, aovs: tuple[str, ...], width: int, height: int) -> bool:
    if not aovs:
        return True
    from ..writers.aov import aov_files_complete
    return aov_files_complete(path, aovs, width, height)


__all__ = ["complete_frames", "encode_frame", "frame_metadata", "is_complete", "sweep_temp_files", "write_frame"]
