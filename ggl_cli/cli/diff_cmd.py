"""``ggl diff A.png B.png``: the golden rule applied to two image files (B is the reference).

Prints the metrics and the verdict of both tests of the rule (the share of failing pixels,
and the compactness test's blob), optionally writes the amplified difference (``-o``), the
failing-pixel mask (``--mask``) and the compactness picture (``--blob``). Exit 0 within
tolerance, 1 over it, 2 for a missing or unreadable image or a bad option. The comparison
itself is :func:`ggl_cli.golden.runner.diff_files`.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import typer


def _fmt(x: float | None, spec: str, none: str = "n/a") -> str:
    return none if x is None else format(x, spec)


def diff(
    a: Path = typer.Argument(..., help="the new image"),
    b: Path = typer.Argument(..., help="the reference image (golden)"),
    output: Path | None = typer.Option(None, "-o", "--output", help="write the difference x10 as PNG"),
    mask: Path | None = typer.Option(None, "--mask", help="write failing pixels in red over the dimmed reference"),
    threshold: int = typer.Option(5, "--threshold", min=0, max=255,
                                  help="a pixel fails when a channel differs by more than N/255"),
    max_failed: float = typer.Option(0.001, "--max-failed", min=0.0, max=1.0,
                                     help="fail when more than this fraction of pixels fail"),
    blob_threshold: int = typer.Option(32, "--blob-threshold", min=0, max=255,
                                       help="compactness test: pixels differing by more than N/255 must "
                                            "not hold a whole erosion square; 0: off"),
    blob_erode: int = typer.Option(3, "--blob-erode", min=0, max=64,
                                   help="compactness test: edge of the erosion square in pixels; 0: off"),
    blob: Path | None = typer.Option(None, "--blob", help="write the compactness test's picture: strongly "
                                     "differing pixels orange, the blob that survived the erosion yellow"),
    as_json: bool = typer.Option(False, "--json", help="print the metrics as JSON"),
    no_flip: bool = typer.Option(False, "--no-flip", help="skip the FLIP metric"),
) -> None:
    """Compare two images with the golden-test rule; exit 1 when they differ beyond it."""
    from ..errors import GglError
    from .common import fail
    try:
        from ..golden.compare import Tolerance
        from ..golden.runner import diff_files
        tol = Tolerance(pixel_threshold=threshold, max_failed_fraction=max_failed,
                        blob_threshold=blob_threshold, blob_erode=blob_erode)
        out = diff_files(a, b, tol, diff_out=output, mask_out=mask, blob_out=blob,
                         flip=not no_flip)
    except GglError as exc:
        raise fail(exc) from None
    except Exception as exc:
        raise fail(exc) from None
    c = out.compare
    if as_json:
        m = c.metrics()
        m["flip_mean"] = out.flip_mean
        m["diff_image"] = str(out.diff_path) if out.diff_path else None
        m["mask_image"] = str(out.mask_path) if out.mask_path else None
        m["blob_image"] = str(out.blob_path) if out.blob_path else None
        typer.echo(json.dumps(m, indent=2, allow_nan=False))
    else:
        for ln in _text_lines(c, out.flip_mean, flip=not no_flip):
            typer.echo(ln)
    for path in (out.diff_path, out.mask_path, out.blob_path):
        if path is not None:
            typer.echo(f"wrote {path}", err=True)
    raise typer.Exit(out.exit_code)


def _blob_line(c) -> str:
    """The compactness test's line: its rule, what it found, its verdict."""
    t = c.tolerance
    if not t.blob_enabled:
        return "blob test       off"
    k = t.blob_erode
    verdict = "pass" if c.blob_passed else "FAIL"
    where = ""
    if c.blob_boxes():
        x, y, w, h = c.blob_boxes()[0]
        where = f"; largest blob {w}x{h} at x={x}, y={y}"
    return (f"blob test       {verdict}: {c.blob_pixels} px left after a {k}x{k} erosion of the "
            f"{c.strong_pixels} px over {t.blob_limit}/255{where}")


def _text_lines(c, flip_value: float | None, *, flip: bool) -> list[str]:
    """The human-readable metrics of a comparison, one per line."""
    verdict = "pass" if c.passed else "FAIL"
    lines = [f"{verdict}: {c.reason}"]
    if c.size_mismatch:
        lines.append("size            {}x{} vs {}x{} (A vs B)".format(*c.actual_size, *c.expected_size))
    else:
        psnr = "inf" if c.psnr is not None and math.isinf(c.psnr) else _fmt(c.psnr, ".2f")
        share = "pass" if c.fraction_passed else "FAIL"
        lines += [
            f"size            {c.actual_size[0]}x{c.actual_size[1]}",
            f"failed pixels   {share}: {c.failed_pixels} of {c.total_pixels} "
            f"({c.failed_fraction:.4%}; allowed {c.tolerance.max_failed_fraction:.4%})",
            _blob_line(c),
            f"max diff        {c.max_channel_diff}/255 (threshold {c.tolerance.pixel_threshold})",
            f"mean abs diff   {_fmt(c.mean_abs_diff, '.4f')}",
            f"RMSE            {_fmt(c.rmse, '.4f')}",
            f"PSNR            {psnr} dB",
        ]
    if flip:
        from ..golden.compare import flip_available
        why = ("n/a (sizes differ)" if c.size_mismatch else
               "n/a (pip install flip-evaluator)" if not flip_available() else "n/a")
        lines.append(f"FLIP mean       {_fmt(flip_value, '.5f', why)}")
    return lines
