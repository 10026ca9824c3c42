"""``ggl diff A.png B.png``: the golden rule applied to two image files (B is the reference).

Prints the metrics, optionally writes the amplified difference (``-o``) and the failing-pixel
mask (``--mask``). Exit 0 within tolerance, 1 over it, 2 for a missing or unreadable image or
a bad option. The comparison itself is :func:`ggl_cli.golden.runner.diff_files`.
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
    as_json: bool = typer.Option(False, "--json", help="print the metrics as JSON"),
    no_flip: bool = typer.Option(False, "--no-flip", help="skip the FLIP metric"),
) -> None:
    """Compare two images with the golden-test rule; exit 1 when they differ beyond it."""
    from ..errors import GglError
    from .common import fail
    try:
        from ..golden.compare import Tolerance
        from ..golden.runner import diff_files
        tol = Tolerance(pixel_threshold=threshold, max_failed_fraction=max_failed)
        out = diff_files(a, b, tol, diff_out=output, mask_out=mask, flip=not no_flip)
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
        typer.echo(json.dumps(m, indent=2, allow_nan=False))
    else:
        verdict = "pass" if c.passed else "FAIL"
        lines = [f"{verdict}: {c.reason}"]
        if c.size_mismatch:
            lines.append("size            {}x{} vs {}x{} (A vs B)".format(*c.actual_size, *c.expected_size))
        else:
            psnr = "inf" if c.psnr is not None and math.isinf(c.psnr) else _fmt(c.psnr, ".2f")
            lines += [
                f"size            {c.actual_size[0]}x{c.actual_size[1]}",
                f"failed pixels   {c.failed_pixels} of {c.total_pixels} "
                f"({c.failed_fraction:.4%}; allowed {c.tolerance.max_failed_fraction:.4%})",
                f"max diff        {c.max_channel_diff}/255 (threshold {c.tolerance.pixel_threshold})",
                f"mean abs diff   {_fmt(c.mean_abs_diff, '.4f')}",
                f"RMSE            {_fmt(c.rmse, '.4f')}",
                f"PSNR            {psnr} dB",
            ]
        if not no_flip:
            from ..golden.compare import flip_available
            why = ("n/a (sizes differ)" if c.size_mismatch else
                   "n/a (pip install flip-evaluator)" if not flip_available() else "n/a")
            lines.append(f"FLIP mean       {_fmt(out.flip_mean, '.5f', why)}")
        for ln in lines:
            typer.echo(ln)
    if out.diff_path is not None:
        typer.echo(f"wrote {out.diff_path}", err=True)
    if out.mask_path is not None:
        typer.echo(f"wrote {out.mask_path}", err=True)
    raise typer.Exit(out.exit_code)
