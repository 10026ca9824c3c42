"""Image comparison for golden tests: tolerance rules, metrics, diff/mask images, FLIP.

Owns the pass/fail rule (:class:`Tolerance`, :func:`compare_images`), the metrics of a
comparison (:class:`CompareResult`), the visual aids shown in reports (amplified
difference, mask of failing pixels, FLIP error map) and PNG loading for goldens. Pure
CPU: numpy and Pillow in, values out; no GPU, no printing.

Images are ``uint8`` arrays of shape ``(H, W, 3)`` (RGB) or ``(H, W, 4)`` (RGBA), row 0 at
the top. Only the channels present in both images are compared (RGB, plus alpha when both
carry it).

The rule: a pixel *fails* when ANY compared channel differs by MORE than
``pixel_threshold`` (out of 255); an image *fails* when MORE than ``max_failed_fraction``
of its pixels fail. Both bounds are inclusive for passing: a diff of exactly the threshold
passes, and exactly the allowed fraction passes. Byte-identical images pass at once,
without computing any difference (renders are deterministic, so this is the common case).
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


@dataclass(frozen=True)
class Tolerance:
    """How different two images may be and still pass.

    ``pixel_threshold``: a pixel fails when any channel differs by more than this (0..255).
    ``max_failed_fraction``: the image fails when more than this fraction (0..1) of pixels fail.
    ``Tolerance(0, 0.0)`` demands exact equality.
    """

    pixel_threshold: int = 5
    max_failed_fraction: float = 0.001

    def __post_init__(self) -> None:
        t = self.pixel_threshold
        if isinstance(t, bool) or not isinstance(t, (int, np.integer)) or not 0 <= t <= 255:
            raise OptionError(f"pixel threshold must be an integer in 0..255 (got {t!r})")
        f = self.max_failed_fraction
        if isinstance(f, bool) or not isinstance(f, (int, float)) or not (0.0 <= f <= 1.0):
            raise OptionError(f"max failed fraction must be a number in 0..1 (got {f!r})")

    def allowed_failed_pixels(self, total_pixels: int) -> Fraction:
        """The number of failing pixels still allowed, exactly (no float rounding).

        The fraction is read as the decimal the user wrote (``0.001`` is exactly 1/1000),
        so 1000 failing pixels out of 1,000,000 pass and 1001 fail.
        """
        return Fraction(repr(float(self.max_failed_fraction))) * total_pixels

    def to_dict(self) -> dict[str, Any]:
        return {"pixel_threshold": int(self.pixel_threshold),
                "max_failed_fraction": float(self.max_failed_fraction)}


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


@dataclass(eq=False)
class CompareResult:
    """Outcome and metrics of one comparison; diff and mask images are computed on demand.

    ``failed_fraction`` is ``failed_pixels / total_pixels``; ``max_channel_diff``,
    ``mean_abs_diff`` and ``rmse`` are in 0..255 units over the compared channels;
    ``psnr`` is in dB (``inf`` when the compared channels are equal). For a size mismatch
    every pixel counts as failing and ``mean_abs_diff``, ``rmse`` and ``psnr`` are ``None``.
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
    _fail_mask: np.ndarray | None = field(default=None, repr=False)
    _absdiff: np.ndarray | None = field(default=None, repr=False)
    _diff_cache: np.ndarray | None = field(default=None, repr=False)
    _mask_cache: np.ndarray | None = field(default=None, repr=False)

    @property
    def actual_size(self) -> tuple[int, int]:
        return size_of(self.actual)

    @property
    def expected_size(self) -> tuple[int, int]:
        return size_of(self.expected)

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

    def mask_image(self) -> np.ndarray:
        """Failing pixels in red over a dimmed grayscale of the expected image, uint8 (H, W, 3)."""
        if self._mask_cache is None:
            _, mask = self._diffs()
            h, w = mask.shape
            rgb = self.expected[:, :, :3].astype(np.float32)
            luma = rgb @ np.array([0.299, 0.587, 0.114], np.float32)
            gray = np.zeros((h, w), np.float32)
            gray[: luma.shape[0], : luma.shape[1]] = luma
            g = np.clip(np.rint(gray * MASK_DIM), 0, 255).astype(np.uint8)
            out = np.repeat(g[:, :, None], 3, axis=2)
            out[mask] = MASK_COLOR
            self._mask_cache = out
        return self._mask_cache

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
        }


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
                      mean_abs_diff=None, rmse=None, psnr=None,
                      reason=f"size mismatch: new image is {_fmt_size(a)}, "
                             f"golden is {_fmt_size(e)} (width x height)")

    d = _channel_absdiff(a, e, channels)
    mask = d.max(axis=2) > tol.pixel_threshold
    failed = int(np.count_nonzero(mask))
    total = h * w
    max_diff = int(d.max())
    mean_abs = float(d.mean())
    rmse = float(np.sqrt(np.mean(np.square(d, dtype=np.float64))))
    psnr = math.inf if rmse == 0.0 else 20.0 * math.log10(255.0 / rmse)
    passed = failed <= tol.allowed_failed_pixels(total)
    frac = failed / total
    if passed:
        reason = (f"within tolerance: {failed} of {total} pixels ({frac:.4%}) differ by more "
                  f"than {tol.pixel_threshold}; max channel diff {max_diff}")
    else:
        reason = (f"{failed} of {total} pixels ({frac:.4%}) differ by more than "
                  f"{tol.pixel_threshold}/255 (allowed {tol.max_failed_fraction:.4%}); "
                  f"max channel diff {max_diff}")
    r = result(passed=passed, identical=False, size_mismatch=False, failed_pixels=failed,
               total_pixels=total, failed_fraction=frac, max_channel_diff=max_diff,
               mean_abs_diff=mean_abs, rmse=rmse, psnr=psnr, reason=reason)
    r._absdiff, r._fail_mask = d, mask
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
    import io

    from PIL import Image

    a = as_image(image)
    buf = io.BytesIO()
    Image.fromarray(a, "RGBA" if a.shape[2] == 4 else "RGB").save(
        buf, format="PNG", compress_level=compress_level, optimize=False)
    return buf.getvalue()
