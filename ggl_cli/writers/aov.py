"""Extra outputs (AOVs, CONTRACT.md "Composition"): ``--aov depth,normal,id`` writes, beside an
image ``OUT.png`` (or ``OUT.jpg``), ``OUT.depth.png``, ``OUT.normal.png``, ``OUT.id.png`` and
``OUT.id.json``. Pure functions of arrays (no GL): the CLI, the sequence writers and remote
(Dask) frames all encode through :func:`aov_files`, so the bytes are the same wherever a frame
is rendered.

The arrays (``RenderResult.aovs``, what ``compile/aov.py``'s passes leave in their float
targets, row 0 at the top):

* ``depth``: (H, W) float32, the eye-space depth z (the distance along the view axis, as
  Blender's Z pass) mapped linearly ``clamp((z - near) / (far - near), 0, 1)``; the
  background is 1 (far). Written as a 16-bit grayscale PNG: ``round(value * 65535)``.
* ``normal``: (H, W, 3) float32, the world-space unit normal already encoded ``n * 0.5 + 0.5``
  (a back face shows the normal facing the camera); the background is 0, 0, 0. Written as
  8-bit RGB: ``round(value * 255)``. Black never encodes a unit normal.
* ``id``: (H, W, 3) float32, the object's id colour / 255; the background is 0, 0, 0 (black:
  nothing). Written as 8-bit RGB, exact; ``OUT.id.json`` maps each colour drawn in the id pass
  (``"#rrggbb"``) to its object's name.

Id colours: :func:`id_color` is a hash of the name (BLAKE2b, 24 bits), never black, so an
object keeps its colour across frames, runs, machines and edits of the rest of the scene.
Two names of one scene with the same hash (about a 3 % chance among 1,000 names, 0.03 %
among 100) are told apart by :func:`id_colors`: over the scene's names in sorted order, the
first keeps its hash and a later one takes the hash of ``name`` with a salt (1, 2, ...) until
its colour is unused; only the later name's colour then depends on the other name's presence.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import struct
import zlib
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np

from ..errors import OptionError
from .image import _chunk, encode_png

AOV_NAMES = ("depth", "normal", "id")
#: The files each AOV writes, by suffix after the image's stem (``OUT.png`` -> ``OUT.depth.png``).
AOV_SUFFIXES: dict[str, tuple[str, ...]] = {"depth": (".depth.png",), "normal": (".normal.png",),
                                            "id": (".id.png", ".id.json")}
#: zlib level of every AOV image (stills and frames alike, so a still of frame K of an animated
#: scene has the bytes of the sequence's frame K): large flat areas compress well even at 1.
AOV_COMPRESS_LEVEL = 1
BLACK = (0, 0, 0)
#: Outputs --aov cannot go with (``sequence.plan.VIDEO_SUFFIXES``).
VIDEO_SUFFIXES = (".mp4", ".webm", ".gif")
_PERSON = b"ggl-aov-id"


def parse_aov_option(text: str) -> tuple[str, ...]:
    """``--aov depth,normal,id`` (any order, spaces allowed) as the names in :data:`AOV_NAMES`
    order, duplicates removed; an unknown or empty name is an :class:`OptionError`."""
    parts = [p.strip() for p in str(text).split(",")]
    if not any(parts):
        raise OptionError(f"--aov {text!r}: name one or more of {', '.join(AOV_NAMES)} (comma-separated)")
    for p in parts:
        if not p:
            raise OptionError(f"--aov {text}: an empty name (use commas between {', '.join(AOV_NAMES)})")
        if p not in AOV_NAMES:
            close = difflib.get_close_matches(p.lower(), AOV_NAMES, n=1, cutoff=0.6)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise OptionError(f"--aov {text}: unknown output '{p}'{hint}; use {', '.join(AOV_NAMES)}")
    return tuple(n for n in AOV_NAMES if n in parts)


def id_color(name: str, salt: int = 0) -> tuple[int, int, int]:
    """The 8-bit id colour of object ``name``: 24 bits of its BLAKE2b hash (with ``salt`` > 0:
    of ``name`` and the salt), never black (black hashes move on to the next salt)."""
    while True:
        data = name.encode("utf-8") if salt == 0 else name.encode("utf-8") + b"\0" + str(salt).encode()
        r, g, b = hashlib.blake2b(data, digest_size=3, person=_PERSON).digest()
        if (r, g, b) != BLACK:
            return (r, g, b)
        salt += 1


def id_colors(names: Iterable[str]) -> dict[str, tuple[int, int, int]]:
    """Distinct id colours for a scene's names (see the module's docstring for collisions)."""
    out: dict[str, tuple[int, int, int]] = {}
    used = {BLACK}
    for name in sorted(set(names)):
        salt = 0
        color = id_color(name)
        while color in used:
            salt += 1
            color = id_color(name, salt)
        used.add(color)
        out[name] = color
    return out


def color_hex(rgb: Iterable[int]) -> str:
    r, g, b = (int(c) for c in rgb)
    return f"#{r:02x}{g:02x}{b:02x}"


def _quantise(values: np.ndarray, top: int, dtype) -> np.ndarray:
    """``round(clamp(v, 0, 1) * top)``, halves rounded up (NaN as 0)."""
    v = np.nan_to_num(np.asarray(values, np.float64), nan=0.0)
    return np.floor(np.clip(v, 0.0, 1.0) * top + 0.5).astype(dtype)


def encode_png_gray16(values: np.ndarray, level: int = AOV_COMPRESS_LEVEL) -> bytes:
    """Deterministic 16-bit grayscale PNG bytes of a uint16 (H, W) image (filter None, no
    metadata chunks)."""
    a = np.ascontiguousarray(values, ">u2")
    if a.ndim != 2:
        raise ValueError(f"a 16-bit grayscale PNG needs a (height, width) image, got shape {a.shape}")
    h, w = a.shape
    rows = np.zeros((h, 1 + 2 * w), np.uint8)                   # filter byte 0: None
    rows[:, 1:] = a.view(np.uint8).reshape(h, 2 * w)
    return b"".join([b"\x89PNG\r\n\x1a\n", _chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 16, 0, 0, 0, 0)),
                     _chunk(b"IDAT", zlib.compress(rows.tobytes(), level)), _chunk(b"IEND", b"")])


def _rgb(a: np.ndarray, what: str) -> np.ndarray:
    a = np.asarray(a)
    if a.ndim != 3 or a.shape[2] < 3:
        raise ValueError(f"the {what} AOV must be (height, width, 3), got shape {a.shape}")
    return a[..., :3]


def id_json(names: Mapping[str, str]) -> bytes:
    """``OUT.id.json``: ``{"#rrggbb": "name", ...}`` sorted by colour, UTF-8, one trailing newline."""
    return (json.dumps(dict(sorted(names.items())), indent=2, ensure_ascii=False) + "\n").encode("utf-8")


def aov_files(aovs: Mapping[str, np.ndarray], names: Mapping[str, str]) -> dict[str, bytes]:
    """The encoded files of one frame's AOVs: file suffix (``.depth.png``, ``.normal.png``,
    ``.id.png``, ``.id.json``) -> bytes, in :data:`AOV_NAMES` order. ``aovs``: the arrays
    described in the module's docstring (the names present are written); ``names``: the id
    colours (``"#rrggbb"``) -> object names, for ``id``. A pure function: equal inputs give
    equal bytes."""
    unknown = sorted(set(aovs) - set(AOV_NAMES))
    if unknown:
        raise ValueError(f"unknown AOV {unknown[0]!r}: use {', '.join(AOV_NAMES)}")
    out: dict[str, bytes] = {}
    if "depth" in aovs:
        d = np.asarray(aovs["depth"])
        d = d[..., 0] if d.ndim == 3 else d
        out[".depth.png"] = encode_png_gray16(_quantise(d, 65535, np.uint16))
    if "normal" in aovs:
        out[".normal.png"] = encode_png(_quantise(_rgb(aovs["normal"], "normal"), 255, np.uint8),
                                        level=AOV_COMPRESS_LEVEL)
    if "id" in aovs:
        out[".id.png"] = encode_png(_quantise(_rgb(aovs["id"], "id"), 255, np.uint8), level=AOV_COMPRESS_LEVEL)
        out[".id.json"] = id_json(names)
    return out


def result_aov_files(result) -> dict[str, bytes]:
    """:func:`aov_files` of a :class:`~ggl_cli.pipeline.RenderResult` (its arrays and its
    render list's id table); empty when it has no AOVs."""
    if not result.aovs:
        return {}
    return aov_files(result.aovs, dict(result.renderlist.aov_ids))


def aov_path(image: Path, suffix: str) -> Path:
    """The AOV file ``suffix`` beside ``image``: ``DIR/OUT.png`` -> ``DIR/OUT.depth.png``."""
    image = Path(image)
    return image.with_name(image.stem + suffix)


def aov_paths(image: Path, aovs: Iterable[str]) -> list[Path]:
    """Every file the AOVs ``aovs`` write beside ``image``, in :data:`AOV_NAMES` order."""
    chosen = set(aovs)
    return [aov_path(image, s) for n in AOV_NAMES if n in chosen for s in AOV_SUFFIXES[n]]


def check_aov_paths(image: Path, aovs: Iterable[str]) -> None:
    """The AOV files beside ``image`` can be written (none of them is a folder)."""
    for p in aov_paths(image, aovs):
        if p.is_dir():
            raise OptionError(f"{p}: is a directory (--aov writes this file beside {Path(image).name})")


def write_with_aovs(image: Path, image_bytes: bytes, files: Mapping[str, bytes]) -> None:
    """Write the AOV files (each atomically), then the image itself, so an image on disk means
    its AOV files are complete (``--resume``). Every file is encoded before this is called."""
    from .atomic import write_bytes_atomic
    for suffix, data in files.items():
        write_bytes_atomic(aov_path(image, suffix), data)
    write_bytes_atomic(image, image_bytes)


def aov_files_complete(image: Path, aovs: Iterable[str], width: int, height: int) -> bool:
    """The AOV files beside ``image`` are all complete: each PNG decodes fully at ``width`` x
    ``height`` in its mode (16-bit grayscale for depth, RGB otherwise), the id JSON parses."""
    from PIL import Image
    modes = {".depth.png": ("I;16", "I;16B", "I"), ".normal.png": ("RGB",), ".id.png": ("RGB",)}
    chosen = set(aovs)
    for n in AOV_NAMES:
        if n not in chosen:
            continue
        for suffix in AOV_SUFFIXES[n]:
            path = aov_path(image, suffix)
            try:
                if suffix.endswith(".json"):
                    if not isinstance(json.loads(path.read_text(encoding="utf-8")), dict):
                        return False
                    continue
                with Image.open(path) as im:
                    if im.format != "PNG" or im.size != (width, height) or im.mode not in modes[suffix]:
                        return False
                    im.load()
            except Exception:            # missing, truncated, not an image: not complete
                return False
    return True


def aov_option(text: str | None, output: str | None) -> tuple[str, ...]:
    """``ggl render --aov TEXT`` with ``-o output``, checked before the scene is read: the AOV
    names (empty without ``--aov``); a video or GIF output is an :class:`OptionError`."""
    if text is None:
        return ()
    aovs = parse_aov_option(text)
    if output is not None and not output.endswith(("/", "\\")) and Path(output).suffix.lower() in VIDEO_SUFFIXES:
        raise OptionError(f"{output}: --aov writes PNG images: use -o DIR/ or a .png still")
    return aovs


__all__ = ["AOV_NAMES", "AOV_SUFFIXES", "aov_files", "aov_files_complete", "aov_option", "aov_path", "aov_paths",
           "check_aov_paths", "color_hex", "encode_png_gray16", "id_color", "id_colors", "id_json",
           "parse_aov_option", "result_aov_files", "write_with_aovs"]
