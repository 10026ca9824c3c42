"""Golden-test results and how they are reported: HTML, results.json, GitHub summary.

Owns :class:`SceneResult` (one scene's outcome), the ordering of results (failures
first), the self-contained ``report.html`` (images embedded as ``data:`` URIs, inline
CSS, no scripts, nothing fetched from anywhere), the machine-readable ``results.json``,
and the Markdown table for ``$GITHUB_STEP_SUMMARY``. JUnit XML lives in
:mod:`ggl_cli.golden.junit`; the names of the images saved beside the report are
:mod:`ggl_cli.golden.check`'s. Nothing here renders or prints.
"""

from __future__ import annotations

import base64
import html
import json
import math
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ggl_cli.golden.check import safe_name, write_failure_files
from ggl_cli.golden.compare import CompareResult, flip_mean, png_bytes
from ggl_cli.golden.metadata import atomic_write_text

#: Every status a scene can end in.
STATUSES: tuple[str, ...] = ("pass", "fail", "missing", "updated", "error")
#: Report order: failures first, then the rest.
STATUS_ORDER: dict[str, int] = {"fail": 0, "error": 1, "missing": 2, "updated": 3, "pass": 4}
#: Statuses that make ``ggl test`` fail (exit 1 for fail/missing, error is an error).
FAILING_STATUSES: frozenset[str] = frozenset({"fail", "missing", "error"})

RESULTS_JSON_VERSION = 1


@dataclass
class SceneResult:
    """The outcome of testing one scene against its golden.

    ``status``: ``pass`` (matches), ``fail`` (differs beyond tolerance), ``missing`` (no
    golden and not updating), ``updated`` (golden written or rewritten), ``error`` (the
    scene could not be rendered; ``message`` says why).
    ``flip_mean``/``flip_map`` are filled by :func:`write_report` for failures when absent.
    """

    scene: Path
    name: str
    status: str
    compare: CompareResult | None = None
    actual: np.ndarray | None = None
    expected: np.ndarray | None = None
    message: str = ""
    renderer_warning: str | None = None
    golden_path: Path | None = None
    actual_path: Path | None = None
    duration_s: float | None = None
    flip_mean: float | None = None
    flip_map: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {', '.join(STATUSES)}; got {self.status!r}")
        self.scene = Path(self.scene)
        if self.golden_path is not None:
            self.golden_path = Path(self.golden_path)
        if self.actual_path is not None:
            self.actual_path = Path(self.actual_path)
        if self.actual is None and self.compare is not None:
            self.actual = self.compare.actual
        if self.expected is None and self.compare is not None:
            self.expected = self.compare.expected

    @property
    def failed(self) -> bool:
        """True for ``fail``, ``missing`` and ``error``."""
        return self.status in FAILING_STATUSES

    def summary(self) -> str:
        """A one-line reason: the message, or the comparison's reason."""
        if self.message:
            return self.message
        if self.compare is not None:
            return self.compare.reason
        return {"missing": "no golden image", "updated": "golden updated",
                "pass": "matches golden"}.get(self.status, self.status)

    def ensure_flip(self) -> float | None:
        """Compute FLIP for a failing comparison if not done yet; returns the mean or None."""
        if (self.flip_mean is None and self.status == "fail" and self.actual is not None
                and self.expected is not None):
            got = flip_mean(self.actual, self.expected)
            if got is not None:
                self.flip_mean, self.flip_map = got
        return self.flip_mean


def sort_results(results: Iterable[SceneResult]) -> list[SceneResult]:
    """Failures first (fail, error, missing), then updated, then passes; stable otherwise."""
    return sorted(results, key=lambda r: STATUS_ORDER[r.status])


def count_statuses(results: Iterable[SceneResult]) -> dict[str, int]:
    """``{"total": n, "pass": .., "fail": .., "missing": .., "updated": .., "error": ..}``."""
    counts = {"total": 0, **{s: 0 for s in STATUSES}}
    for r in results:
        counts["total"] += 1
        counts[r.status] += 1
    return counts


# -- helpers ------------------------------------------------------------------------------

def _unique_slugs(results: Sequence[SceneResult]) -> list[str]:
    seen: dict[str, int] = {}
    out = []
    for r in results:
        base = safe_name(r.name)
        n = seen.get(base, 0)
        seen[base] = n + 1
        out.append(base if n == 0 else f"{base}-{n + 1}")
    return out


def _finite(x: float | None) -> float | None:
    if x is None or not math.isfinite(x):
        return None
    return float(x)


def _pct(x: float) -> str:
    if x == 0:
        return "0 %"
    if x < 0.0001:
        return "<0.01 %"
    return f"{x * 100:.2f} %"


def _posix(p: Path | None) -> str | None:
    return None if p is None else p.as_posix()


def _data_uri(image: np.ndarray) -> str:
    return "data:image/png;base64," + base64.b64encode(png_bytes(image)).decode("ascii")


# -- results.json -------------------------------------------------------------------------

def result_record(r: SceneResult, paths: dict[str, str | None] | None = None) -> dict[str, Any]:
    """The JSON record of one scene (as written to ``results.json``)."""
    metrics: dict[str, Any] | None = None
    if r.compare is not None:
        metrics = r.compare.metrics()
    if r.flip_mean is not None:
        metrics = dict(metrics or {})
        metrics["flip_mean"] = _finite(r.flip_mean)
    all_paths: dict[str, str | None] = {
        "scene": _posix(r.scene),
        "golden": _posix(r.golden_path),
        "actual": _posix(r.actual_path),
    }
    all_paths.update(paths or {})
    return {
        "name": r.name,
        "status": r.status,
        "message": r.summary(),
        "renderer_warning": r.renderer_warning,
        "duration_s": _finite(r.duration_s),
        "metrics": metrics,
        "paths": all_paths,
    }


def results_document(results: Sequence[SceneResult],
                     paths: Sequence[dict[str, str | None]] | None = None) -> dict[str, Any]:
    """The whole ``results.json`` document; scenes in the order given."""
    paths = list(paths) if paths is not None else [{} for _ in results]
    return {
        "version": RESULTS_JSON_VERSION,
        "summary": count_statuses(results),
        "scenes": [result_record(r, p) for r, p in zip(results, paths)],
    }


# -- report.html --------------------------------------------------------------------------

_CSS = """
:root { color-scheme: light dark; --fail: #c62828; --pass: #2e7d32; --warn: #b26a00;
        --line: #8884; }
body { font: 14px/1.4 system-ui, sans-serif; margin: 1.5em; }
h1 { font-size: 1.4em; margin: 0 0 .3em; }
.summary span { margin-right: 1.2em; font-weight: 600; }
table { border-collapse: collapse; width: 100%; margin-top: 1em; }
th, td { border-top: 1px solid var(--line); padding: .5em; vertical-align: top; text-align: left; }
th { font-weight: 600; }
td.imgs { white-space: nowrap; }
figure { display: inline-block; margin: 0 .6em .4em 0; vertical-align: top; }
figcaption { font-size: .8em; opacity: .75; }
img { max-width: 256px; max-height: 256px; image-rendering: pixelated;
      border: 1px solid var(--line); background: repeating-conic-gradient(#aaa 0 25%, #ddd 0 50%) 0 0 / 16px 16px; }
.status { font-weight: 700; text-transform: uppercase; }
.status-fail, .status-error, .status-missing { color: var(--fail); }
.status-pass { color: var(--pass); }
.status-updated, .warning { color: var(--warn); }
.metrics { margin: .3em 0 0; padding: 0; list-style: none; font-size: .9em; }
.placeholder { display: inline-block; width: 128px; font-size: .8em; opacity: .6; }
code { font-size: .9em; }
"""


def _figure(caption: str, image: np.ndarray | None, placeholder: str = "") -> str:
    cap = html.escape(caption)
    if image is None:
        body = f'<span class="placeholder">{html.escape(placeholder or "none")}</span>'
    else:
        h, w = image.shape[:2]
        body = (f'<img alt="{cap}" width="{w}" height="{h}" '
                f'src="{_data_uri(image)}">')
    return f"<figure>{body}<figcaption>{cap}</figcaption></figure>"


def _metrics_html(r: SceneResult) -> str:
    items: list[str] = []
    c = r.compare
    if c is not None:
        if c.size_mismatch:
            items.append("size mismatch: new {}x{}, golden {}x{}".format(*c.actual_size,
                                                                           *c.expected_size))
        else:
            items.append(f"failed: {_pct(c.failed_fraction)} "
                         f"({c.failed_pixels} / {c.total_pixels} px)")
            items.append(f"max diff: {c.max_channel_diff} / 255")
            if c.mean_abs_diff is not None:
                items.append(f"mean abs diff: {c.mean_abs_diff:.3f}")
            if c.psnr is not None:
                items.append("PSNR: " + ("∞" if math.isinf(c.psnr) else f"{c.psnr:.2f} dB"))
        t = c.tolerance
        items.append(f"tolerance: &gt;{t.pixel_threshold} per channel, "
                     f"&le;{_pct(t.max_failed_fraction)} of pixels")
    if r.flip_mean is not None:
        items.append(f"FLIP mean: {r.flip_mean:.4f}")
    if r.duration_s is not None:
        items.append(f"time: {r.duration_s:.2f} s")
    # items hold numbers and fixed text only (with deliberate entities), no user text
    return '<ul class="metrics">' + "".join(f"<li>{i}</li>" for i in items) + "</ul>"


def _row_html(r: SceneResult) -> str:
    status = html.escape(r.status)
    name = html.escape(r.name)
    scene = html.escape(r.scene.as_posix())
    msg = html.escape(r.summary())
    warn = (f'<div class="warning">warning: {html.escape(r.renderer_warning)}</div>'
            if r.renderer_warning else "")
    figs: list[str] = [_figure("new", r.actual, "not rendered"),
                       _figure("golden", r.expected, "no golden")]
    c = r.compare
    if c is not None and c.identical:
        figs.append(_figure("difference ×10", None, "identical"))
        figs.append(_figure("failing pixels", None, "identical"))
    elif c is not None:
        figs.append(_figure("difference ×10", c.diff_image()))
        figs.append(_figure("failing pixels", c.mask_image()))
    if r.status == "fail":
        if r.flip_map is not None:
            figs.append(_figure("FLIP error", r.flip_map))
        else:
            figs.append(_figure("FLIP error", None, "FLIP unavailable"))
    return (f'<tr class="row row-{status}" data-status="{status}" data-name="{name}">'
            f'<td class="name"><strong>{name}</strong><br><code>{scene}</code></td>'
            f'<td><span class="status status-{status}">{status}</span><div>{msg}</div>'
            f'{warn}{_metrics_html(r)}</td>'
            f'<td class="imgs">{"".join(figs)}</td></tr>')


def render_report_html(results: Sequence[SceneResult], title: str = "ggl golden test report") -> str:
    """The HTML text of the report (rows in the order given; see :func:`sort_results`)."""
    counts = count_statuses(results)
    parts = [f'<span class="status-{s}">{counts[s]} {s}</span>'
             for s in ("fail", "error", "missing", "updated", "pass") if counts[s]]
    rows = "\n".join(_row_html(r) for r in results)
    t = html.escape(title)
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{t}</title><style>{_CSS}</style></head>\n<body>"
        f"<h1>{t}</h1>"
        f'<p class="summary"><span>{counts["total"]} scenes</span>{"".join(parts)}</p>\n'
        '<table id="results"><thead><tr><th>scene</th><th>result</th><th>images</th></tr>'
        f"</thead><tbody>\n{rows}\n</tbody></table></body></html>\n"
    )


def write_report(results: Sequence[SceneResult], out_dir: str | Path, *,
                 compute_flip: bool = True, write_images: bool = True) -> Path:
    """Write ``report.html`` and ``results.json`` into ``out_dir``; return the HTML's path.

    The HTML lists failures first and embeds every image, so it can be opened from a CI
    artifact on its own. With ``write_images``, the new image, difference and mask of
    each non-passing scene are also saved under ``out_dir/images/``, named like every
    golden failure file (:func:`ggl_cli.golden.check.write_failure_files`:
    ``images/<name>.new.png``, ``.diff.png``, ``.mask.png``, plus ``.flip.png``; paths in
    ``results.json``, keys ``report_<kind>``, are relative to ``out_dir``). With ``compute_flip``, FLIP is
    computed for failures that lack it (see :meth:`SceneResult.ensure_flip`).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    results = list(results)
    if compute_flip:
        for r in results:
            r.ensure_flip()

    paths: list[dict[str, str | None]] = []
    for r, slug in zip(results, _unique_slugs(results)):
        p: dict[str, str | None] = {}
        if write_images and r.status in ("fail", "missing", "updated") and r.actual is not None:
            written = write_failure_files(out / "images", slug, r.actual, r.compare,
                                          extra={"flip": r.flip_map})
            for kind, path in written.items():
                p["report_" + kind] = path.relative_to(out).as_posix()
        paths.append(p)

    doc = results_document(results, paths)
    atomic_write_text(out / "results.json", json.dumps(doc, indent=2, allow_nan=False) + "\n")
    html_path = out / "report.html"
    atomic_write_text(html_path, render_report_html(sort_results(results)))
    return html_path


# -- GitHub step summary ------------------------------------------------------------------

def _md_cell(text: str) -> str:
    return text.replace("\\", "\\\\").replace("|", "\\|").replace("\n", " ").strip()


_MD_ICON = {"pass": "✅", "fail": "❌", "error": "💥", "missing": "❓", "updated": "📝"}


def github_summary_markdown(results: Sequence[SceneResult], max_rows: int = 500) -> str:
    """A Markdown heading, counts and a table (failures first) for a GitHub job summary."""
    counts = count_statuses(results)
    ordered = sort_results(results)
    parts = [f"{_MD_ICON[s]} {counts[s]} {s}"
             for s in ("fail", "error", "missing", "updated", "pass") if counts[s]]
    lines = ["### ggl golden tests", "",
             f"{counts['total']} scenes: " + (", ".join(parts) if parts else "none"), "",
             "| scene | status | failed pixels | max diff | FLIP | note |",
             "|---|---|---:|---:|---:|---|"]
    for r in ordered[:max_rows]:
        c = r.compare
        failed = maxd = ""
        if c is not None and not c.size_mismatch:
            failed = _pct(c.failed_fraction)
            maxd = str(c.max_channel_diff)
        elif c is not None:
            failed = "size"
        flip = f"{r.flip_mean:.4f}" if r.flip_mean is not None else ""
        note = "" if r.status == "pass" else r.summary()
        if r.renderer_warning:
            note = (note + "; " if note else "") + "⚠ " + r.renderer_warning
        lines.append(f"| `{_md_cell(r.name)}` | {_MD_ICON[r.status]} {r.status} | {failed} "
                     f"| {maxd} | {flip} | {_md_cell(note)} |")
    if len(ordered) > max_rows:
        lines.append("")
        lines.append(f"... and {len(ordered) - max_rows} more (see the report artifact)")
    return "\n".join(lines) + "\n"


def append_github_step_summary(results: Sequence[SceneResult]) -> Path | None:
    """Append :func:`github_summary_markdown` to ``$GITHUB_STEP_SUMMARY`` when it is set.

    Returns the file appended to, or ``None`` when the variable is unset or empty.
    """
    target = os.environ.get("GITHUB_STEP_SUMMARY")
    if not target:
        return None
    path = Path(target)
    with path.open("a", encoding="utf-8") as fh:
        fh.write(github_summary_markdown(results) + "\n")
    return path
