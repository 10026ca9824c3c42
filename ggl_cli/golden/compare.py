"""Image comparison for golden tests: tolerance rules, metrics, diff/mask/heat images, FLIP.

Owns the pass/fail rule (:class:`Tolerance`, :func:`compare_images`), the metrics of a
comparison (:class:`CompareResult`), the visual aids shown in reports (amplified
difference, mask of failing pixels, heat map and its colour scale, the blob that failed
the compactness test and its bounding boxes, FLIP error map) and PNG loading for goldens.
Pure CPU: numpy and Pillow in, values out; no GPU, no printing.

Images are ``uint8`` arrays of shape ``(H, W, 3)`` (RGB) or ``(H, W, 4)`` (RGBA), row 0 at
the top. Only the channels present in both images are compared (RGB, plus alpha when both
carry it); a pixel's *difference* is the largest absolute difference of its compared
channels.

The rule has two tests, and an image passes only when it passes both:

- *fraction*: a pixel *fails* when its difference is MORE than ``pixel_threshold`` (out
  of 255); the image fails when MORE than ``max_failed_fraction`` of its pixels fail. Both
  bounds are inclusive for passing: a diff of exactly the threshold passes, and exactly
  the allowed fraction passes.
- *compactness* (the blob test): the pixels whose difference is MORE than
  ``blob_threshold`` (and than ``pixel_threshold``) are eroded with a square of
  ``blob_erode`` x ``blob_erode`` pixels (a pixel survives when the whole square around
  it differs that much; outside the image counts as not differing); any survivor fails
  the image. This catches a small hole or a missing small object that the fraction test
  lets through, while anti-aliasing noise along edges, one or two pixels wide, is eroded
  away. ``blob_threshold`` or ``blob_erode`` 0 turns the test off; ``blob_erode`` 1 fails
  on any single pixel over the threshold.

Byte-identical images pass at once, without computing any difference (renders are
deterministic, so this is the common case).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from ggl_cli.errors import AssetError, OptionError

#: Factor applied to absolute differences in :meth:`CompareResult.diff_image`.
DIFF_AMPLIFY = 10
#: Brightness kept of the expected image's grayscale under the failing-pixel mask.
MASK_DIM = 0.35
MASK_COLOR = (255, 0, 0)
#: Defaults of the compactness (blob) test: strongly differing means MORE than this ...
BLOB_THRESHOLD = 32
#: ... and a blob is what survives an erosion with a square of this edge (pixels).
BLOB_ERODE = 3
#: Largest erosion square accepted (a larger one would hide real holes anyway).
MAX_BLOB_ERODE = 64
#: Colours of :meth:`CompareResult.blob_image`: strongly differing pixels, and the
#: survivors of the erosion (the blob that failed the image).
BLOB_STRONG_COLOR = (255, 140, 0)
BLOB_CORE_COLOR = (255, 255, 64)
#: At most this many blob bounding boxes are reported (largest first).
MAX_BLOB_BOXES = 16


def _check_int(value: object, lo: int, hi: int, what: str) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not lo <= value <= hi:
        raise OptionError(f"{what} must be an integer in {lo}..{hi} (got {value!r})")


@dataclass(frozen=True)
class Tolerance:
    """How different two images may be and still pass (the module docs give the rule).

    ``pixel_threshold``: a pixel fails when any channel differs by more than this (0..255).
    ``max_failed_fraction``: the image fails when more than this fraction (0..1) of pixels fail.
    ``blob_threshold`` (0..255) and ``blob_erode`` (0..64): the compactness test fails the
    image when the pixels differing by more than :attr:`blob_limit` hold a whole
    ``blob_erode`` x ``blob_erode`` square; either one 0 turns that test off.
    ``Tolerance(0, 0.0)`` demands exact equality.
    """

    pixel_threshold: int = 5
    max_failed_fraction: float = 0.001
    blob_threshold: int = BLOB_THRESHOLD
    blob_erode: int = BLOB_ERODE

    def __post_init__(self) -> None:
        _check_int(self.pixel_threshold, 0, 255, "pixel threshold")
        f = self.max_failed_fraction
        if isinstance(f, bool) or not isinstance(f, (int, float)) or not (0.0 <= f <= 1.0):
            raise OptionError(f"max failed fraction must be a number in 0..1 (got {f!r})")
        _check_int(self.blob_threshold, 0, 255, "blob threshold")
        _check_int(self.blob_erode, 0, MAX_BLOB_ERODE, "blob erosion size")

    @property
    def blob_enabled(self) -> bool:
        """Whether the compactness test runs (neither of its knobs is 0)."""
        return self.blob_threshold > 0 and self.blob_erode > 0

    @property
    def blob_limit(self) -> int:
        """The difference a pixel must exceed to count for the compactness test: the blob
        threshold, but never below the pixel threshold (a pixel that passes
        ``pixel_threshold`` never fails anything, so ``pixel_threshold: 255`` still
        passes everything of the same size)."""
        return max(int(self.blob_threshold), int(self.pixel_threshold))

    def allowed_failed_pixels(self, total_pixels: int) -> Fraction:
        """The number of failing pixels still allowed, exactly (no float rounding).

        The fraction is read as the decimal the user wrote (``0.001`` is exactly 1/1000),
        so 1000 failing pixels out of 1,000,000 pass and 1001 fail.
        """
        return Fraction(repr(float(self.max_failed_fraction))) * total_pixels

    def describe(self) -> str:
        """The rule in words, e.g. ``>5/255 on <=0.1000% of pixels; no 3x3 blob >32/255``."""
        text = f">{self.pixel_threshold}/255 on <={self.max_failed_fraction:.4%} of pixels"
        if not self.blob_enabled:
            return text + "; blob test off"
        k = self.blob_erode
        return text + f"; no {k}x{k} blob >{self.blob_limit}/255"

    def to_dict(self) -> dict[str, Any]:
        return {"pixel_threshold": int(self.pixel_threshold),
                "max_failed_fraction": float(self.max_failed_fraction),
                "blob_threshold": int(self.blob_threshold),
                "blob_erode": int(self.blob_erode)}


def as_image(image: Any, what: str = "image") -> np.ndarray:
    """Return ``image`` as a ``uint8`` (H, W, 3|4) array.

    Grayscale (H, W) or (H, W, 1) becomes RGB, gray+alpha (H, W, 2) becomes RGBA.
    Raises ``ValueError`` for other dtypes or shapes (a programming error, not user input).
    """
    a = np.asarray(image)
    if a.dtype != np.uint8:
        raise ValueError(f"{what} must be uint8, got {a.dtype}")
    if a.ndim == 2:
        a = a[:, :, None]
    if a.ndim != 3 or a.shape[2] not in (1, 2, 3, 4):
        raise ValueError(f"{what} must have shape (H, W, 3) or (H, W, 4), got {a.shape}")
    if a.shape[0] == 0 or a.shape[1] == 0:
        raise ValueError(f"{what} is empty: shape {a.shape}")
    if a.shape[2] == 1:
        a = np.repeat(a, 3, axis=2)
    elif a.shape[2] == 2:
        a = np.concatenate([np.repeat(a[:, :, :1], 3, axis=2), a[:, :, 1:]], axis=2)
    return a


def size_of(image: np.ndarray) -> tuple[int, int]:
    """``(width, height)`` of an image array."""
    return int(image.shape[1]), int(image.shape[0])


def _fmt_size(image: np.ndarray) -> str:
    w, h = size_of(image)
    return f"{w}x{h}"


def _channel_absdiff(actual: np.ndarray, expected: np.ndarray, channels: int) -> np.ndarray:
    """Per-channel absolute difference (H, W, channels) as int16."""
    return np.abs(actual[:, :, :channels].astype(np.int16)
                  - expected[:, :, :channels].astype(np.int16))


# -- the compactness test: erosion, opening, connected regions ----------------------------

def _window_reduce(mask: np.ndarray, before: int, after: int, op: Any) -> np.ndarray:
    """``op`` (``np.logical_and`` or ``np.logical_or``) over the square of pixels from
    ``before`` rows/columns ahead of each pixel to ``after`` behind it, done as shifted
    copies one axis at a time; outside the image counts as False."""
    out = np.asarray(mask, bool)
    for axis in (0, 1):
        n = out.shape[axis]
        pad = [(0, 0), (0, 0)]
        pad[axis] = (before, after)
        padded = np.pad(out, pad, constant_values=False)
        window = [padded[i:i + n] if axis == 0 else padded[:, i:i + n]
                  for i in range(before + after + 1)]
        acc = window[0].copy()
        for shifted in window[1:]:
            op(acc, shifted, out=acc)
        out = acc
    return out


def erode(mask: np.ndarray, size: int) -> np.ndarray:
    """Binary erosion with a ``size`` x ``size`` square: True where every pixel of the
    square at offsets ``-(size - 1) // 2 .. size // 2`` around it is True (outside the
    image counts as False). numpy only: shifted ANDs."""
    lo = (size - 1) // 2
    return _window_reduce(mask, lo, size - 1 - lo, np.logical_and)


def dilate_back(core: np.ndarray, size: int) -> np.ndarray:
    """The union of the ``size`` x ``size`` squares whose centres are True in ``core``:
    with ``core = erode(mask, size)`` this is the opening of ``mask``, the part of it
    made of whole squares (shifted ORs)."""
    lo = (size - 1) // 2
    return _window_reduce(core, size - 1 - lo, lo, np.logical_or)


def _row_runs(row: np.ndarray) -> list[tuple[int, int]]:
    """``(start, end)`` (end exclusive) of the runs of True in a 1-D bool array."""
    d = np.diff(np.concatenate(([0], row.astype(np.int8), [0])))
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist()))


class _Regions:
    """Union-find over runs, keeping each region's bounding box and pixel count."""

    def __init__(self) -> None:
        self.parent: list[int] = []
        self.box: list[list[int]] = []          # x0, y0, x1, y1 (inclusive), count

    def add(self, x0: int, x1: int, y: int) -> int:
        self.parent.append(len(self.parent))
        self.box.append([x0, y, x1, y, x1 - x0 + 1])
        return len(self.parent) - 1

    def find(self, i: int) -> int:
        while self.parent[i] != i:
            self.parent[i] = self.parent[self.parent[i]]
            i = self.parent[i]
        return i

    def union(self, a: int, b: int) -> None:
        ra, rb = self.find(a), self.find(b)
        if ra == rb:
            return
        A, B = self.box[ra], self.box[rb]
        A[:] = [min(A[0], B[0]), min(A[1], B[1]), max(A[2], B[2]), max(A[3], B[3]), A[4] + B[4]]
        self.parent[rb] = ra

    def roots(self) -> list[list[int]]:
        return [self.box[i] for i in range(len(self.parent)) if self.parent[i] == i]


def region_boxes(mask: np.ndarray, limit: int = MAX_BLOB_BOXES) -> list[tuple[int, int, int, int]]:
    """Bounding boxes ``(x, y, width, height)`` of the 8-connected regions of ``mask``,
    the largest (most pixels) first, at most ``limit`` of them."""
    regions = _Regions()
    prev: list[tuple[int, int, int]] = []          # runs of the row above: start, end, id
    last_y = -2
    for y in np.flatnonzero(np.asarray(mask, bool).any(axis=1)).tolist():
        if y != last_y + 1:
            prev = []
        cur, j = [], 0
        for s, e in _row_runs(mask[y]):
            i = regions.add(s, e - 1, y)
            while j < len(prev) and prev[j][1] < s:       # ends left of the diagonal neighbour
                j += 1
            k = j
            while k < len(prev) and prev[k][0] <= e:      # touches (diagonals included)
                regions.union(i, prev[k][2])
                k += 1
            cur.append((s, e, i))
        prev, last_y = cur, y
    boxes = sorted(regions.roots(), key=lambda b: (-b[4], b[1], b[0]))[:limit]
    return [(x0, y0, x1 - x0 + 1, y1 - y0 + 1) for x0, y0, x1, y1, _ in boxes]


# -- heat map -----------------------------------------------------------------------------

#: The heat map's colour scale (an inferno-like ramp): ``(position 0..1, (r, g, b))``.
HEAT_ANCHORS: tuple[tuple[float, tuple[int, int, int]], ...] = (
    (0.0, (0, 0, 4)), (0.125, (31, 12, 72)), (0.25, (85, 15, 109)), (0.375, (136, 34, 106)),
    (0.5, (186, 54, 85)), (0.625, (227, 89, 51)), (0.75, (249, 140, 10)),
    (0.875, (249, 201, 50)), (1.0, (252, 255, 164)))
#: Differences labelled on the heat map's legend.
HEAT_TICKS: tuple[int, ...] = (0, 5, 32, 64, 128, 255)


def heat_position(value: float) -> float:
    """Where a difference (0..255) sits on the heat scale, 0..1: ``sqrt(value / 255)``, so
    small differences get room (5/255 is at 0.14, 32/255 at 0.35)."""
    return math.sqrt(min(max(float(value), 0.0), 255.0) / 255.0)


def heat_ramp(t: np.ndarray | float) -> np.ndarray:
    """Colours of scale positions ``t`` (0..1) as uint8 (..., 3)."""
    xs = [a for a, _ in HEAT_ANCHORS]
    tt = np.clip(np.asarray(t, np.float64), 0.0, 1.0)
    chans = [np.interp(tt, xs, [c[i] for _, c in HEAT_ANCHORS]) for i in range(3)]
    return np.clip(np.rint(np.stack(chans, axis=-1)), 0, 255).astype(np.uint8)


_HEAT_LUT = heat_ramp(np.sqrt(np.arange(256) / 255.0))


def heat_colors(diff: np.ndarray) -> np.ndarray:
    """Heat-map colours of per-pixel differences (ints 0..255) as uint8 (..., 3)."""
    return _HEAT_LUT[np.clip(np.asarray(diff), 0, 255).astype(np.intp)]


@dataclass(eq=False)
class CompareResult:
    """Outcome and metrics of one comparison; diff, mask and heat images are made on demand.

    ``failed_fraction`` is ``failed_pixels / total_pixels``; ``max_channel_diff``,
    ``mean_abs_diff`` and ``rmse`` are in 0..255 units over the compared channels;
    ``psnr`` is in dB (``inf`` when the compared channels are equal). For a size mismatch
    every pixel counts as failing and ``mean_abs_diff``, ``rmse`` and ``psnr`` are ``None``.
    The two tests of the rule: ``fraction_passed`` (the share of failing pixels) and
    :attr:`blob_passed` (compactness: ``strong_pixels`` differ by more than the blob
    threshold, ``blob_pixels`` of them survive the erosion; both 0 when the test is off
    or the sizes differ).
    """

    passed: bool
    identical: bool
    size_mismatch: bool
    failed_pixels: int
    total_pixels: int
    failed_fraction: float
    max_channel_diff: int
    mean_abs_diff: float | None
    rmse: float | None
    psnr: float | None
    channels: int
    tolerance: Tolerance
    reason: str
    actual: np.ndarray = field(repr=False)
    expected: np.ndarray = field(repr=False)
    fraction_passed: bool = True
    strong_pixels: int = 0
    blob_pixels: int = 0
    _fail_mask: np.ndarray | None = field(default=None, repr=False)
    _absdiff: np.ndarray | None = field(default=None, repr=False)
    _diff_cache: np.ndarray | None = field(default=None, repr=False)
    _mask_cache: np.ndarray | None = field(default=None, repr=False)
    _blob_core: np.ndarray | None = field(default=None, repr=False)
    _blob_boxes: list[tuple[int, int, int, int]] | None = field(default=None, repr=False)

    @property
    def actual_size(self) -> tuple[int, int]:
        return size_of(self.actual)

    @property
    def expected_size(self) -> tuple[int, int]:
        return size_of(self.expected)

    @property
    def blob_passed(self) -> bool:
        """True unless the compactness test found a blob (also when it is off)."""
        return self.blob_pixels == 0

    # -- visual aids -------------------------------------------------------------------

    def _canvas_shape(self) -> tuple[int, int]:
        return (max(self.actual.shape[0], self.expected.shape[0]),
                max(self.actual.shape[1], self.expected.shape[1]))

    def _diffs(self) -> tuple[np.ndarray, np.ndarray]:
        """(absdiff (H, W, C) int16, failing mask (H, W) bool) on the canvas."""
        if self._absdiff is None or self._fail_mask is None:
            c = self.channels
            if self.size_mismatch:
                h, w = self._canvas_shape()
                pa = np.zeros((h, w, c), np.uint8)
                pe = np.zeros((h, w, c), np.uint8)
                ah, aw = self.actual.shape[:2]
                eh, ew = self.expected.shape[:2]
                pa[:ah, :aw] = self.actual[:, :, :c]
                pe[:eh, :ew] = self.expected[:, :, :c]
                d = _channel_absdiff(pa, pe, c)
                mask = np.ones((h, w), bool)          # outside the overlap: failing
                oh, ow = min(ah, eh), min(aw, ew)
                mask[:oh, :ow] = d[:oh, :ow].max(axis=2) > self.tolerance.pixel_threshold
            else:
                d = _channel_absdiff(self.actual, self.expected, c)
                mask = d.max(axis=2) > self.tolerance.pixel_threshold
            self._absdiff, self._fail_mask = d, mask
        return self._absdiff, self._fail_mask

    def fail_mask(self) -> np.ndarray:
        """Boolean (H, W) array, True where a pixel fails (on the larger canvas if sizes differ)."""
        return self._diffs()[1]

    def pixel_diff(self) -> np.ndarray:
        """Each pixel's difference (the largest over the compared channels), int16 (H, W)."""
        return self._diffs()[0].max(axis=2)

    def strong_mask(self) -> np.ndarray:
        """Boolean (H, W): pixels differing by more than the blob threshold (all False when
        the compactness test is off or the sizes differ)."""
        t = self.tolerance
        if self.size_mismatch or not t.blob_enabled:
            return np.zeros(self._canvas_shape(), bool)
        return self.pixel_diff() > t.blob_limit

    def blob_core(self) -> np.ndarray:
        """Boolean (H, W): the survivors of the erosion, the pixels that failed the
        compactness test (all False when it passed)."""
        if self._blob_core is None:
            strong = self.strong_mask()
            k = self.tolerance.blob_erode
            self._blob_core = erode(strong, k) if strong.any() else strong
        return self._blob_core

    def blob_region(self) -> np.ndarray:
        """Boolean (H, W): the blob itself, every pixel of the whole squares that survived
        the erosion (the opening of :meth:`strong_mask`)."""
        core = self.blob_core()
        return dilate_back(core, self.tolerance.blob_erode) if core.any() else core

    def blob_boxes(self) -> list[tuple[int, int, int, int]]:
        """Bounding boxes ``(x, y, width, height)`` of the blobs that failed the
        compactness test, largest first (at most :data:`MAX_BLOB_BOXES`; [] when none)."""
        if self._blob_boxes is None:
            self._blob_boxes = region_boxes(self.blob_region()) if self.blob_pixels else []
        return self._blob_boxes

    def diff_image(self, amplify: int = DIFF_AMPLIFY) -> np.ndarray:
        """Absolute RGB difference times ``amplify``, clipped, as uint8 (H, W, 3).

        An alpha difference (when both images carry alpha) shows as gray: each output
        channel is the larger of its own difference and the alpha difference.
        """
        if amplify == DIFF_AMPLIFY and self._diff_cache is not None:
            return self._diff_cache
        d, _ = self._diffs()
        rgb = d[:, :, :3].astype(np.int32)
        if d.shape[2] == 4:
            rgb = np.maximum(rgb, d[:, :, 3:4].astype(np.int32))
        out = np.clip(rgb * int(amplify), 0, 255).astype(np.uint8)
        if amplify == DIFF_AMPLIFY:
            self._diff_cache = out
        return out

    def heat_image(self) -> np.ndarray:
        """Each pixel's difference on the heat scale (:func:`heat_colors`), uint8 (H, W, 3)."""
        return heat_colors(self.pixel_diff())

    def _dimmed_expected(self) -> np.ndarray:
        """A dimmed grayscale of the expected image on the canvas, uint8 (H, W, 3)."""
        h, w = self._canvas_shape()
        rgb = self.expected[:, :, :3].astype(np.float32)
        luma = rgb @ np.array([0.299, 0.587, 0.114], np.float32)
        gray = np.zeros((h, w), np.float32)
        gray[: luma.shape[0], : luma.shape[1]] = luma
        g = np.clip(np.rint(gray * MASK_DIM), 0, 255).astype(np.uint8)
        return np.repeat(g[:, :, None], 3, axis=2)

    def mask_image(self) -> np.ndarray:
        """Failing pixels in red over a dimmed grayscale of the expected image, uint8 (H, W, 3)."""
        if self._mask_cache is None:
            out = self._dimmed_expected()
            out[self.fail_mask()] = MASK_COLOR
            self._mask_cache = out
        return self._mask_cache

    def blob_image(self) -> np.ndarray:
        """The compactness test, uint8 (H, W, 3): pixels differing by more than the blob
        threshold in orange and the survivors of the erosion in yellow, over a dimmed
        grayscale of the expected image."""
        out = self._dimmed_expected()
        out[self.strong_mask()] = BLOB_STRONG_COLOR
        out[self.blob_core()] = BLOB_CORE_COLOR
        return out

    # -- serialisation -----------------------------------------------------------------

    def metrics(self) -> dict[str, Any]:
        """JSON-ready metrics (``psnr`` of ``inf`` becomes ``None``)."""
        psnr = self.psnr
        if psnr is not None and math.isinf(psnr):
            psnr = None
        return {
            "passed": self.passed,
            "identical": self.identical,
            "size_mismatch": self.size_mismatch,
            "actual_size": list(self.actual_size),
            "expected_size": list(self.expected_size),
            "channels": self.channels,
            "failed_pixels": self.failed_pixels,
            "total_pixels": self.total_pixels,
            "failed_fraction": self.failed_fraction,
            "max_channel_diff": self.max_channel_diff,
            "mean_abs_diff": self.mean_abs_diff,
            "rmse": self.rmse,
            "psnr": psnr,
            "tolerance": self.tolerance.to_dict(),
            "reason": self.reason,
            "fraction_passed": self.fraction_passed,
            "blob_passed": self.blob_passed,
            "strong_pixels": self.strong_pixels,
            "blob_pixels": self.blob_pixels,
            "blob_boxes": [list(b) for b in self.blob_boxes()],
        }


def _blob_test(pixel_diff: np.ndarray, tol: Tolerance) -> tuple[int, np.ndarray | None]:
    """The compactness test on per-pixel differences: ``(strong pixel count, erosion
    survivors)``; ``(0, None)`` when the test is off."""
    if not tol.blob_enabled:
        return 0, None
    strong = pixel_diff > tol.blob_limit
    n = int(np.count_nonzero(strong))
    return n, (erode(strong, tol.blob_erode) if n else strong)


def _blob_reason(r: CompareResult) -> str:
    t = r.tolerance
    k = t.blob_erode
    x, y, w, h = r.blob_boxes()[0]
    return (f"a compact blob differs: {r.blob_pixels} pixel(s) survive a {k}x{k} erosion of "
            f"the {r.strong_pixels} pixels that differ by more than {t.blob_limit}/255 "
            f"(largest blob {w}x{h} px at x={x}, y={y})")


def _reason(r: CompareResult) -> str:
    """The one-line verdict of a compared (same-size, not identical) pair."""
    tol, failed, total, frac = r.tolerance, r.failed_pixels, r.total_pixels, r.failed_fraction
    if r.passed:
        return (f"within tolerance: {failed} of {total} pixels ({frac:.4%}) differ by more "
                f"than {tol.pixel_threshold}; max channel diff {r.max_channel_diff}")
    parts = []
    if not r.fraction_passed:
        parts.append(f"{failed} of {total} pixels ({frac:.4%}) differ by more than "
                     f"{tol.pixel_threshold}/255 (allowed {tol.max_failed_fraction:.4%})")
    if not r.blob_passed:
        parts.append(_blob_reason(r))
    return "; ".join(parts) + f"; max channel diff {r.max_channel_diff}"


def compare_images(actual: np.ndarray, expected: np.ndarray,
                   tol: Tolerance | None = None) -> CompareResult:
    """Compare a new render with its golden under ``tol`` (default :class:`Tolerance`)."""
    tol = Tolerance() if tol is None else tol
    a = as_image(actual, "actual image")
    e = as_image(expected, "expected image")
    channels = 4 if a.shape[2] == 4 and e.shape[2] == 4 else 3
    h, w = e.shape[:2]

    def result(**kw: Any) -> CompareResult:
        return CompareResult(channels=channels, tolerance=tol, actual=a, expected=e, **kw)

    if a.shape == e.shape and a.tobytes() == e.tobytes():
        return result(passed=True, identical=True, size_mismatch=False, failed_pixels=0,
                      total_pixels=h * w, failed_fraction=0.0, max_channel_diff=0,
                      mean_abs_diff=0.0, rmse=0.0, psnr=math.inf, reason="identical")

    if a.shape[:2] != e.shape[:2]:
        return result(passed=False, identical=False, size_mismatch=True, failed_pixels=h * w,
                      total_pixels=h * w, failed_fraction=1.0, max_channel_diff=255,
                      mean_abs_diff=None, rmse=None, psnr=None, fraction_passed=False,
                      reason=f"size mismatch: new image is {_fmt_size(a)}, "
                             f"golden is {_fmt_size(e)} (width x height)")

    d = _channel_absdiff(a, e, channels)
    per_pixel = d.max(axis=2)
    mask = per_pixel > tol.pixel_threshold
    failed = int(np.count_nonzero(mask))
    total = h * w
    rmse = float(np.sqrt(np.mean(np.square(d, dtype=np.float64))))
    strong, core = _blob_test(per_pixel, tol)
    blob = int(np.count_nonzero(core)) if core is not None else 0
    fraction_ok = failed <= tol.allowed_failed_pixels(total)
    r = result(passed=fraction_ok and blob == 0, identical=False, size_mismatch=False,
               failed_pixels=failed, total_pixels=total, failed_fraction=failed / total,
               max_channel_diff=int(d.max()), mean_abs_diff=float(d.mean()), rmse=rmse,
               psnr=math.inf if rmse == 0.0 else 20.0 * math.log10(255.0 / rmse),
               reason="", fraction_passed=fraction_ok, strong_pixels=strong, blob_pixels=blob)
    r._absdiff, r._fail_mask, r._blob_core = d, mask, core
    r.reason = _reason(r)
    return r


# -- FLIP ---------------------------------------------------------------------------------

def flip_available() -> bool:
    """Whether the optional ``flip-evaluator`` package can be imported."""
    try:
        import flip_evaluator  # noqa: F401
    except Exception:  # ImportError, or a broken native library
        return False
    return True


def flip_mean(actual: np.ndarray, expected: np.ndarray) -> tuple[float, np.ndarray] | None:
    """NVIDIA FLIP (LDR) of ``actual`` against the reference ``expected``.

    Returns ``(mean FLIP error in 0..1, magma error map as uint8 (H, W, 3))``, or ``None``
    when ``flip-evaluator`` is not installed, the sizes differ, or FLIP itself fails:
    FLIP is an advisory metric in reports, never part of the pass/fail rule.
    Only RGB is evaluated (alpha is ignored).
    """
    try:
        import flip_evaluator
    except Exception:
        return None
    a = as_image(actual, "actual image")
    e = as_image(expected, "expected image")
    if a.shape[:2] != e.shape[:2]:
        return None
    ref = e[:, :, :3].astype(np.float32) / 255.0
    test = a[:, :, :3].astype(np.float32) / 255.0
    try:
        error_map, mean, _params = flip_evaluator.evaluate(ref, test, "LDR")
    except Exception:
        return None
    emap = np.asarray(error_map, dtype=np.float32)
    if emap.ndim == 2:
        emap = np.repeat(emap[:, :, None], 3, axis=2)
    rgb = np.clip(np.rint(emap[:, :, :3] * 255.0), 0, 255).astype(np.uint8)
    return float(mean), rgb


# -- PNG loading --------------------------------------------------------------------------

def load_png(path: str | Path) -> np.ndarray:
    """Read a PNG (or any Pillow-readable image) as uint8 RGB or RGBA (H, W, 3|4).

    Images with transparency come back RGBA, others RGB. A missing or unreadable file
    raises :class:`~ggl_cli.errors.AssetError` naming it.
    """
    from PIL import Image, UnidentifiedImageError

    p = Path(path)
    try:
        with Image.open(p) as im:
            im.load()
            has_alpha = im.mode in ("RGBA", "LA", "PA", "La", "RGBa") or (
                im.mode == "P" and "transparency" in im.info) or (
                im.mode in ("L", "RGB") and "transparency" in im.info)
            if im.mode in ("I;16", "I;16B", "I;16L", "I") and not has_alpha:
                arr16 = np.asarray(im, dtype=np.uint32)
                return as_image((arr16 >> 8).astype(np.uint8))
            conv = im.convert("RGBA" if has_alpha else "RGB")
            return np.array(conv, dtype=np.uint8)
    except FileNotFoundError:
        raise AssetError.at(p, "image file not found") from None
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError) as exc:
        raise AssetError.at(p, f"cannot read image: {exc}") from None


def png_bytes(image: np.ndarray, compress_level: int = 6) -> bytes:
    """Encode an image as PNG bytes (deterministic: no metadata, fixed compression)."""
    from ggl_cli.writers.image import encode_png
    return encode_png(as_image(image), None, level=compress_level)
