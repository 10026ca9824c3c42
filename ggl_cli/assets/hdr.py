"""High-dynamic-range images: Radiance ``.hdr`` (RGBE) and OpenEXR ``.exr`` files -> float32
linear radiance (H, W, 3), row 0 = top; and a Radiance writer.

Owns reading both formats, telling them apart by their first bytes (not the name), and turning
every way a file can be bad into an :class:`AssetError` naming the file: missing, a directory
or FIFO (:func:`~ggl_cli.assets.files.stat_asset_file`), empty, not an HDR image, a truncated
or malformed header, truncated pixel data (the scanline is named), corrupt run-length data,
no pixels, larger than ``max_size`` on a side (checked from the header, before any pixel is
decoded), or pixels that are NaN, infinite or negative (an EXR can hold them). Never a
traceback.

Radiance: header lines up to an empty line, the first one ``#?RADIANCE`` / ``#?RGBE`` (any
``#?`` line is taken); ``FORMAT=32-bit_rle_rgbe`` or none, or ``32-bit_rle_xyze`` (CIE XYZ,
turned into linear Rec.709 RGB with the standard D65 matrix, out-of-gamut negatives clipped
to 0). ``EXPOSURE``, ``GAMMA``, ``PRIMARIES`` and the rest are ignored, as stb_image and
three.js's RGBELoader do. Resolution ``-Y H +X W`` (top row first) or ``+Y H +X W``
(bottom row first, flipped here), either with ``-X`` (mirrored, flipped here); transposed
orientations (``+X ... -Y ...``) are refused. Scanlines may be new-style RLE (``2 2 hi lo``),
old-style RLE (``1 1 1 n`` repeat records) or flat: in a file that starts with a new-style
scanline any later one may be old-style or flat (as Radiance's ``freadscan`` reads them); a
file that does not, or whose width is outside 8..32767, is old-style / flat throughout.
A pixel is ``c * 2**(e - 136)`` (0 where ``e`` is 0), stb_image's formula.

Decoding is vectorised: one Python loop walks the run headers of a new-style file (a few
hundred thousand for a 2k image), then a single ``np.repeat`` over the file's bytes expands
runs and copies literals. Old-style and flat data are decoded without a per-pixel loop.

OpenEXR: read with the ``OpenEXR`` package (imported on first use): the first part's R, G, B
channels (half, float or uint), or a lone Y channel as grey; the data window's size is the
image size, its offset is ignored. For some damaged files the library itself prints a line on
stdout / stderr before failing; that is left alone (redirecting the process's file descriptors
would swallow other threads' output).
"""

from __future__ import annotations

import importlib
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import AssetError
from ..writers.atomic import write_bytes_atomic
from .files import os_problem, shown, stat_asset_file
from .registry_names import HDR_EXTENSIONS

DEFAULT_MAX_SIZE = 16384
RADIANCE_EXTENSIONS = (".hdr", ".pic")
#: The most header bytes read looking for the end of a Radiance header and its resolution line.
MAX_HEADER_BYTES = 64 * 1024
EXR_MAGIC = b"\x76\x2f\x31\x01"
#: CIE XYZ (D65) -> linear Rec.709 / sRGB primaries.
XYZ_TO_REC709 = np.array([[3.2404542, -1.5371385, -0.4985314],
                          [-0.9692660, 1.8760108, 0.0415560],
                          [0.0556434, -0.2040259, 1.0572252]], np.float32)
_MIN_RLE_WIDTH, _MAX_RLE_WIDTH = 8, 0x7FFF        # Radiance's MINELEN and MAXELEN
_MIN_RUN = 4                                      # shorter repeats are written as literals
# stb_image: c * ldexp(1, e - 136), and 0 for e == 0; exact in float32 for every c and e
_RGBE_SCALE = np.array([0.0] + [np.ldexp(1.0, e - 136) for e in range(1, 256)], np.float32)
_MAX_RGBE = 255.0 * 2.0 ** 119                     # mantissa 255, exponent byte 255


@dataclass(frozen=True, eq=False)
class HdrImage:
    """Decoded HDR image: ``pixels`` (H, W, 3) float32 linear radiance, finite and >= 0,
    row 0 is the top row of the image."""

    pixels: np.ndarray
    width: int
    height: int
    source: str


def is_hdr_path(path: str | os.PathLike[str]) -> bool:
    """True when ``path``'s suffix names an HDR image (``.hdr``, ``.exr``, ``.pic``; any case)."""
    suffix = Path(path).suffix.lower()
    return suffix in HDR_EXTENSIONS or suffix in RADIANCE_EXTENSIONS


@dataclass(frozen=True)
class _Header:
    width: int
    height: int
    xyz: bool              # FORMAT=32-bit_rle_xyze
    bottom_up: bool        # +Y: the first scanline is the bottom row
    mirrored: bool         # -X: each scanline runs right to left
    data_start: int        # offset of the first pixel byte


# ----------------------------------------------------------------------------- entry points


def load_hdr(path: str | Path, max_size: int = DEFAULT_MAX_SIZE) -> HdrImage:
    """Decode ``path`` (Radiance or OpenEXR) to float32 RGB. Raises AssetError for every kind
    of bad file, and nothing else."""
    p = Path(path)
    try:
        head = _open_checks(p)
        if head.startswith(EXR_MAGIC):
            pixels = _load_exr(p, max_size)
            _check_finite(p, pixels)
        else:
            pixels = _load_radiance(p, max_size)
    except AssetError:
        raise
    except MemoryError:
        raise AssetError.at(p, "HDR image too large to decode (out of memory)") from None
    except OSError as e:
        raise AssetError.at(shown(p), f"cannot read HDR image: {os_problem(e)}") from None
    except Exception as e:           # the contract: a bad file is an AssetError, never a traceback
        raise AssetError.at(p, f"corrupt HDR image ({type(e).__name__}: {e})") from None
    return HdrImage(pixels=pixels, width=int(pixels.shape[1]), height=int(pixels.shape[0]),
                    source=str(p))


def read_hdr_header(path: str | Path) -> tuple[int, int]:
    """(width, height) of an HDR image from its header alone (the first few KiB of a Radiance
    file, the header of an EXR). The same AssetErrors as :func:`load_hdr` for what the header
    shows (no pixels included); no size limit is applied."""
    p = Path(path)
    try:
        head = _open_checks(p)
        if head.startswith(EXR_MAGIC):
            w, h = _exr_size(p)
        else:
            with open(p, "rb") as f:
                data = f.read(MAX_HEADER_BYTES)
            hdr = _parse_header(p, data, complete=len(data) < MAX_HEADER_BYTES)
            w, h = hdr.width, hdr.height
    except AssetError:
        raise
    except OSError as e:
        raise AssetError.at(shown(p), f"cannot read HDR image: {os_problem(e)}") from None
    except Exception as e:
        raise AssetError.at(p, f"corrupt HDR image header ({type(e).__name__}: {e})") from None
    _check_pixels(p, w, h)
    return w, h


def write_hdr(path: str | Path, pixels: np.ndarray, rle: bool = True) -> None:
    """Write (H, W, 3) linear radiance as a Radiance RGBE file (``-Y H +X W``, top row first),
    atomically. New-style RLE scanlines when ``rle`` and 8 <= W < 32768, else flat pixels.
    Negative values are written as 0 and values beyond RGBE's range (about 1.7e38) as its
    largest; NaN or infinite values raise ValueError, as does any other shape."""
    a = np.asarray(pixels)
    if a.ndim != 3 or a.shape[2] != 3 or a.shape[0] < 1 or a.shape[1] < 1:
        raise ValueError(f"write_hdr needs (H, W, 3) pixels, got shape {a.shape}")
    if not np.issubdtype(a.dtype, np.number) or np.issubdtype(a.dtype, np.complexfloating):
        raise ValueError(f"write_hdr needs real numbers, got {a.dtype}")
    a = a.astype(np.float64)
    if not np.isfinite(a).all():
        raise ValueError("write_hdr: pixels hold NaN or infinite values")
    h, w = a.shape[:2]
    rgbe = _to_rgbe(a)
    if rle and _MIN_RLE_WIDTH <= w <= _MAX_RLE_WIDTH:
        body = _encode_rle(rgbe)
    else:
        body = rgbe.tobytes()
    head = f"#?RADIANCE\n# written by ggl\nFORMAT=32-bit_rle_rgbe\n\n-Y {h} +X {w}\n".encode("ascii")
    write_bytes_atomic(path, head + body)


# ----------------------------------------------------------------------------- shared checks


def _open_checks(p: Path) -> bytes:
    """The checks before reading (a regular, readable, non-empty file); its first bytes."""
    st = stat_asset_file(p, missing="HDR image file not found", unreadable="cannot read HDR image",
                         directory="is a directory, not an HDR image")
    if st.st_size == 0:
        raise AssetError.at(p, "HDR image file is empty")
    with open(p, "rb") as f:
        head = f.read(4)
    if not (head.startswith(EXR_MAGIC) or head.startswith(b"#?")):
        raise AssetError.at(p, "not an HDR image (no Radiance '#?' signature and no OpenEXR magic "
                               "number)")
    return head


def _check_pixels(p: Path, w: int, h: int) -> None:
    if w < 1 or h < 1:
        raise AssetError.at(p, f"HDR image has no pixels ({w}x{h})")


def _check_size(p: Path, w: int, h: int, max_size: int) -> None:
    _check_pixels(p, w, h)
    if w > max_size or h > max_size:
        raise AssetError.at(p, f"HDR image is {w}x{h} pixels, too large; the limit is {max_size} "
                               "on either side")


def _check_finite(p: Path, pixels: np.ndarray) -> None:
    """An AssetError counting the pixels with a NaN, infinite or negative component."""
    finite = np.isfinite(pixels)
    bad_finite = ~finite.all(axis=2)
    negative = (np.where(finite, pixels, 0.0) < 0).any(axis=2)
    bad = bad_finite | negative
    n = int(np.count_nonzero(bad))
    if not n:
        return
    y, x = divmod(int(np.argmax(bad)), pixels.shape[1])
    kinds = [k for k, present in (("NaN", np.isnan(pixels).any()), ("infinite", np.isinf(pixels).any()),
                                  ("negative", negative.any())) if present]
    what = " or ".join(kinds)
    raise AssetError.at(p, f"{n} pixel{'s hold' if n != 1 else ' holds'} {what} values (the first at "
                           f"x={x}, y={y}); HDR radiance must be finite and >= 0")


# ----------------------------------------------------------------------------- Radiance


def _parse_header(p: Path, data: bytes, complete: bool) -> _Header:
    """The header of a Radiance file from its first bytes ``data`` (``complete``: the whole
    file, so running out means truncated rather than too long)."""
    def ran_out(what: str) -> AssetError:
        if complete:
            return AssetError.at(p, f"truncated Radiance header: the file ends before {what}")
        return AssetError.at(p, f"Radiance header longer than {MAX_HEADER_BYTES // 1024} KiB "
                                f"without {what}")

    pos, fmt, first = 0, None, True
    while True:
        nl = data.find(b"\n", pos, MAX_HEADER_BYTES)
        if nl < 0:
            raise ran_out("the empty line that ends the header")
        line = data[pos:nl].rstrip(b"\r")
        pos = nl + 1
        if first:
            if not line.startswith(b"#?"):
                raise AssetError.at(p, "not a Radiance HDR image (the first line is not '#?RADIANCE')")
            first = False
        elif not line.strip():
            break
        elif line.startswith(b"FORMAT="):
            fmt = line[7:].strip().decode("latin-1")
    if fmt not in (None, "32-bit_rle_rgbe", "32-bit_rle_xyze"):
        raise AssetError.at(p, f"unsupported Radiance pixel format {fmt!r}; "
                               "supported: 32-bit_rle_rgbe, 32-bit_rle_xyze")
    nl = data.find(b"\n", pos, MAX_HEADER_BYTES)
    if nl < 0:
        raise ran_out("the end of the resolution line")
    res = data[pos:nl].decode("latin-1").strip()
    shown_res = res if len(res) <= 60 else res[:60] + "..."
    tokens = res.split()
    if len(tokens) != 4 or not all(_is_int(t) for t in tokens[1::2]):
        raise AssetError.at(p, f"bad Radiance resolution line {shown_res!r} (expected '-Y <height> "
                               "+X <width>')")
    if tokens[0] not in ("-Y", "+Y") or tokens[2] not in ("+X", "-X"):
        raise AssetError.at(p, f"unsupported orientation {shown_res!r} in the Radiance resolution "
                               "line; supported: -Y H +X W, +Y H +X W (and -X)")
    return _Header(width=int(tokens[3]), height=int(tokens[1]), xyz=fmt == "32-bit_rle_xyze",
                   bottom_up=tokens[0] == "+Y", mirrored=tokens[2] == "-X", data_start=nl + 1)


def _is_int(t: str) -> bool:
    s = t[1:] if t[:1] in "+-" else t
    return s.isascii() and s.isdigit() and len(s) <= 12


def _load_radiance(p: Path, max_size: int) -> np.ndarray:
    with open(p, "rb") as f:
        data = f.read(MAX_HEADER_BYTES)
        hdr = _parse_header(p, data, complete=len(data) < MAX_HEADER_BYTES)
        _check_size(p, hdr.width, hdr.height, max_size)
        data += f.read()
    rgbe = _decode_pixels(p, data, hdr.data_start, hdr.width, hdr.height)
    pixels = rgbe[..., :3].astype(np.float32) * _RGBE_SCALE[rgbe[..., 3]][..., None]
    if hdr.xyz:
        pixels = np.maximum(pixels @ XYZ_TO_REC709.T, np.float32(0.0))
    if hdr.bottom_up:
        pixels = pixels[::-1]
    if hdr.mirrored:
        pixels = pixels[:, ::-1]
    return np.ascontiguousarray(pixels, dtype=np.float32)


def _truncated(p: Path, y: int, h: int) -> AssetError:
    return AssetError.at(p, f"truncated pixel data: the file ends in scanline {y} of {h} "
                            "(0-based, in file order)")


def _corrupt(p: Path, y: int, why: str) -> AssetError:
    return AssetError.at(p, f"corrupt RLE data in scanline {y} (0-based, in file order): {why}")


def _decode_pixels(p: Path, buf: bytes, start: int, w: int, h: int) -> np.ndarray:
    """RGBE bytes (H, W, 4), scanlines in file order, from the pixel data at ``start``."""
    size = len(buf)
    if not _MIN_RLE_WIDTH <= w <= _MAX_RLE_WIDTH or start + 4 > size or not _is_rle_start(buf, start):
        if start >= size:
            raise _truncated(p, 0, h)
        px, _ = _decode_old(p, buf, start, w * h, w, 0, h)
        return px.reshape(h, w, 4)

    runs: list[int] = []           # offsets of the count bytes of runs (the value follows) ...
    lits: list[int] = []           # ... and of literals
    lines: list[int] = []          # offsets of new-style scanline headers
    old: list[tuple[int, np.ndarray, int, int]] = []   # (y, pixels, first byte, end) old-style lines
    runs_append, lits_append = runs.append, lits.append
    pos = start
    y = 0
    try:
        for y in range(h):
            if pos + 4 > size:
                raise _truncated(p, y, h)
            if buf[pos] != 2 or buf[pos + 1] != 2 or buf[pos + 2] & 0x80:
                px, end = _decode_old(p, buf, pos, w, w, y, h)      # Radiance allows a mix
                old.append((y, px, pos, end))
                pos = end
                continue
            if (buf[pos + 2] << 8 | buf[pos + 3]) != w:
                raise _corrupt(p, y, f"the scanline header says width {buf[pos + 2] << 8 | buf[pos + 3]}, "
                                     f"the image is {w} wide")
            lines.append(pos)
            pos += 4
            for _channel in range(4):
                x = 0
                while x < w:
                    c = buf[pos]
                    if c > 128:
                        runs_append(pos)
                        pos += 2
                        x += c - 128
                    elif c:
                        lits_append(pos)
                        pos += c + 1
                        x += c
                    else:
                        raise _corrupt(p, y, "a literal run of length 0")
                if x > w:
                    raise _corrupt(p, y, f"a run goes past the end of the scanline ({x} of {w} pixels)")
            if pos > size:
                raise _truncated(p, y, h)
    except IndexError:
        raise _truncated(p, y, h) from None

    arr = np.frombuffer(buf, np.uint8, count=pos - start, offset=start)
    counts = np.ones(arr.size, np.intp)
    counts[np.asarray(lits, np.intp) - start] = 0
    run_heads = np.asarray(runs, np.intp) - start
    counts[run_heads] = 0
    counts[run_heads + 1] = arr[run_heads].astype(np.intp) - 128
    line_heads = np.asarray(lines, np.intp)[:, None] - start + np.arange(4)
    counts[line_heads.ravel()] = 0
    for _y, _px, a, b in old:
        counts[a - start:b - start] = 0
    planar = np.repeat(arr, counts).reshape(len(lines), 4, w)
    rgbe = planar.transpose(0, 2, 1)
    if not old:
        return rgbe
    out = np.empty((h, w, 4), np.uint8)
    new_rows = np.ones(h, bool)
    for y_old, px, _a, _b in old:
        out[y_old] = px
        new_rows[y_old] = False
    out[new_rows] = rgbe
    return out


def _is_rle_start(buf: bytes, pos: int) -> bool:
    return buf[pos] == 2 and buf[pos + 1] == 2 and not buf[pos + 2] & 0x80


def _decode_old(p: Path, buf: bytes, pos: int, npix: int, w: int, y0: int, h: int) -> tuple[np.ndarray, int]:
    """``npix`` pixels (npix, 4) of flat or old-style RLE data at ``pos`` (scanline ``y0``) and
    the offset after them. A record ``1 1 1 n`` repeats the pixel before it ``n`` times, and
    ``n << 8`` times, ``n << 16`` ... when it follows such a record (Radiance's ``oldreadcolrs``)."""
    size = len(buf)
    span = min(size, pos + 4 * npix)        # enough unless some records yield no pixels
    while True:
        nrec = (span - pos) // 4
        rec = np.frombuffer(buf, np.uint8, count=nrec * 4, offset=pos).reshape(nrec, 4)
        idx = np.arange(nrec)
        marker = (rec[:, 0] == 1) & (rec[:, 1] == 1) & (rec[:, 2] == 1)
        last = np.maximum.accumulate(np.where(marker, -1, idx)) if nrec else idx
        rank = np.clip(idx - last - 1, 0, 6)                  # markers in a row before this one
        counts = np.where(marker, rec[:, 3].astype(np.int64) << (8 * rank), 1)
        cum = np.cumsum(counts)
        if nrec and cum[-1] >= npix:
            break
        if span == size:
            done = int(cum[-1]) if nrec else 0
            raise _truncated(p, y0 + done // w, h)
        span = min(size, pos + 2 * (span - pos) + 4)          # records that yield no pixels
    k = int(np.searchsorted(cum, npix))     # the first record that completes the pixels
    used = k + 1
    counts, cum, marker, last = counts[:used], cum[:used], marker[:used], last[:used]
    first = cum - counts                    # the pixel each record starts at
    bad = marker & (counts > 0) & ((first % w == 0) | (first // w != (cum - 1) // w))
    if bad.any():
        i = int(np.argmax(bad))
        y = y0 + int(first[i]) // w
        if first[i] % w == 0:
            raise _corrupt(p, y, "a repeat record at the start of the scanline (nothing to repeat)")
        raise _corrupt(p, y, "a run goes past the end of the scanline")
    value = np.where(marker, last, idx[:used])
    return np.repeat(rec[value], counts, axis=0), pos + 4 * used


def _to_rgbe(a: np.ndarray) -> np.ndarray:
    """(H, W, 3) float64 -> (H, W, 4) uint8 RGBE, Radiance's ``setcolr`` (truncating)."""
    a = np.clip(a, 0.0, _MAX_RGBE)
    m = np.maximum(np.maximum(a[..., 0], a[..., 1]), a[..., 2])
    _, ex = np.frexp(m)                       # m = f * 2**ex, 0.5 <= f < 1
    zero = (m <= 0) | (ex < -127)
    ex[zero] = 0
    scale = np.ldexp(1.0, 8 - ex)             # c * scale < 256 for every component
    out = np.empty(a.shape[:2] + (4,), np.uint8)
    for c in range(3):
        out[..., c] = a[..., c] * scale       # truncated, as Radiance and stb_image_write do
    out[..., 3] = ex + 128
    out[zero] = 0
    return out


def _encode_rle(rgbe: np.ndarray) -> bytes:
    """New-style RLE scanlines (``2 2 hi lo``, then each channel's runs and literals), built
    without a Python loop over pixels or runs: repeats of 4+ bytes become runs (<= 127), the
    rest literals (<= 128)."""
    w = rgbe.shape[1]
    flat = np.ascontiguousarray(rgbe.transpose(0, 2, 1)).ravel()     # (scanline, channel, x)
    n = flat.size
    new = np.ones(n, bool)
    new[1:] = flat[1:] != flat[:-1]
    new[::w] = True                                                  # runs stop at row ends
    rs = np.flatnonzero(new)
    rl = np.diff(np.append(rs, n))
    long = rl >= _MIN_RUN
    after_long = np.zeros_like(long)
    after_long[1:] = long[:-1]
    seg = (rs % w == 0) | long | after_long                          # segment starts
    ss, is_run = rs[seg], long[seg]
    sl = np.diff(np.append(ss, n))
    limit = np.where(is_run, 127, 128)
    nch = (sl + limit - 1) // limit
    si = np.repeat(np.arange(ss.size), nch)                          # chunk -> segment
    k = np.arange(si.size) - np.repeat(np.cumsum(nch) - nch, nch)
    cstart = ss[si] + k * limit[si]
    clen = np.minimum(limit[si], sl[si] - k * limit[si])
    crun = is_run[si]
    csize = np.where(crun, 2, 1 + clen)
    line_head = (cstart % (4 * w)) == 0                              # first chunk of a scanline
    extra = np.where(line_head, 4, 0)
    step = csize + extra
    off = np.cumsum(step) - step + extra                             # where each count byte goes
    out = np.empty(int(step.sum()), np.uint8)
    hp = off[line_head] - 4
    out[hp], out[hp + 1], out[hp + 2], out[hp + 3] = 2, 2, w >> 8, w & 0xFF
    out[off] = np.where(crun, 128 + clen, clen)
    out[off[crun] + 1] = flat[cstart[crun]]
    lit = ~crun
    src = np.flatnonzero(~np.repeat(long, rl))                       # bytes written as literals
    out[src + np.repeat(off[lit] + 1 - cstart[lit], clen[lit])] = flat[src]
    return out.tobytes()


# ----------------------------------------------------------------------------- OpenEXR


def _openexr(p: Path) -> Any:
    try:
        return importlib.import_module("OpenEXR")
    except ImportError:
        raise AssetError.at(p, "reading OpenEXR images needs the OpenEXR package "
                               "(pip install OpenEXR)") from None


def _exr_window(p: Path, header: Any) -> tuple[int, int]:
    try:
        lo, hi = header["dataWindow"]
        return int(hi[0]) - int(lo[0]) + 1, int(hi[1]) - int(lo[1]) + 1
    except Exception as e:
        raise AssetError.at(p, f"EXR image has no usable data window ({e})") from None


def _exr_size(p: Path) -> tuple[int, int]:
    exr = _openexr(p)
    try:
        f = exr.File(str(p), header_only=True)
        header = f.header(0)
    except Exception as e:
        raise AssetError.at(p, f"corrupt or unreadable EXR image ({_one_line(e)})") from None
    return _exr_window(p, header)


def _one_line(e: BaseException) -> str:
    s = " ".join(str(e).split())
    return s if len(s) <= 200 else s[:200] + "..."


def _load_exr(p: Path, max_size: int) -> np.ndarray:
    w, h = _exr_size(p)
    _check_size(p, w, h, max_size)
    exr = _openexr(p)
    try:
        f = exr.File(str(p), separate_channels=True)
        if not f.parts:
            raise AssetError.at(p, "corrupt or truncated EXR image (no part could be read)")
        part = f.parts[0]
        channels = dict(part.channels)
        kind = str(part.header.get("type", ""))
    except AssetError:
        raise
    except Exception as e:
        raise AssetError.at(p, f"corrupt or unreadable EXR image ({_one_line(e)})") from None
    if "deep" in kind:
        raise AssetError.at(p, "deep EXR images are not supported")
    if all(c in channels for c in "RGB"):
        names = ["R", "G", "B"]
    elif "Y" in channels:
        names = ["Y"]
    else:
        found = sorted(channels)
        listed = ", ".join(found[:20]) + (f" ... ({len(found)} channels)" if len(found) > 20 else "")
        raise AssetError.at(p, f"EXR image has no R, G, B (or Y) channels; found: {listed or 'none'}")
    planes = []
    for name in names:
        px = getattr(channels[name], "pixels", None)
        if not isinstance(px, np.ndarray) or px.dtype.kind not in "fui" or px.shape != (h, w):
            shape = getattr(px, "shape", None)
            raise AssetError.at(p, f"EXR channel {name} is not a {w}x{h} plane of numbers "
                                   f"(got {shape}; subsampled channels are not supported)")
        planes.append(px.astype(np.float32, copy=False))
    if len(planes) == 1:
        planes *= 3
    return np.ascontiguousarray(np.stack(planes, axis=-1), dtype=np.float32)
