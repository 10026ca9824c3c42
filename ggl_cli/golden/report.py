"""Golden-test results and how they are reported: results.json, the report folder, GitHub summary.

Owns the machine-readable ``results.json``, writing a report folder
(:func:`write_report`: ``report.html``, ``results.json`` and the images of scenes that
did not pass) and the Markdown table for ``$GITHUB_STEP_SUMMARY``. The self-contained
``report.html`` page itself (layout, CSS, flicker and swipe views) is
:mod:`ggl_cli.golden.report_html`'s; JUnit XML lives in :mod:`ggl_cli.golden.junit`; the
names of the images saved beside the report are :mod:`ggl_cli.golden.check`'s.
:class:`SceneResult` (one scene's outcome), its statuses and their order (failures
first) are :mod:`ggl_cli.golden.results`', re-exported here. Nothing here renders or prints.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ggl_cli.golden.check import safe_name, write_failure_files
from ggl_cli.golden.metadata import atomic_write_text
from ggl_cli.golden.report_html import render_report_html
from ggl_cli.golden.results import (
    FAILING_STATUSES,
    STATUS_ORDER,
    STATUSES,
    SceneResult,
    count_statuses,
    percent,
    sort_results,
)

RESULTS_JSON_VERSION = 1


# -- helpers ------------------------------------------------------------------------------

def _unique_slugs(results: Sequence[SceneResult]) -> list[str]:
    seen: dict[str, int] = {}
    out = []
    for r in results:
        base = safe_name(r.golden_key)
        n = seen.get(base, 0)
        seen[base] = n + 1
        out.append(base if n == 0 else f"{base}-{n + 1}")
    return out


def _finite(x: float | None) -> float | None:
    if x is None or not math.isfinite(x):
        return None
    return float(x)


def _posix(p: Path | None) -> str | None:
    return None if p is None else p.as_posix()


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
        "frame": r.frame,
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


# -- writing the report -------------------------------------------------------------------

def write_report(results: Sequence[SceneResult], out_dir: str | Path, *,
                 compute_flip: bool = True, write_images: bool = True) -> Path:
    """Write ``report.html`` and ``results.json`` into ``out_dir``; return the HTML's path.

    The HTML (:func:`ggl_cli.golden.report_html.render_report_html`) lists failures first
    and embeds every image, so it can be opened from a CI artifact on its own. With
    ``write_images``, the new image, difference and mask of each non-passing scene are
    also saved under ``out_dir/images/``, named like every golden failure file
    (:func:`ggl_cli.golden.check.write_failure_files`: ``images/<name>.new.png``,
    ``.diff.png``, ``.mask.png``, ``.blob.png`` when the compactness test found a blob,
    plus ``.flip.png``; paths in ``results.json``, keys ``report_<kind>``, are relative
    to ``out_dir``). With ``compute_flip``, FLIP is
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
             "| scene | status | failed pixels | max diff | blob px | FLIP | note |",
             "|---|---|---:|---:|---:|---:|---|"]
    for r in ordered[:max_rows]:
        c = r.compare
        failed = maxd = blob = ""
        if c is not None and not c.size_mismatch:
            failed = percent(c.failed_fraction)
            maxd = str(c.max_channel_diff)
            blob = str(c.blob_pixels) if c.tolerance.blob_enabled else "off"
        elif c is not None:
            failed = "size"
        flip = f"{r.flip_mean:.4f}" if r.flip_mean is not None else ""
        note = "" if r.status == "pass" else r.summary()
        if r.renderer_warning:
            note = (note + "; " if note else "") + "⚠ " + r.renderer_warning
        lines.append(f"| `{_md_cell(r.name)}` | {_MD_ICON[r.status]} {r.status} | {failed} "
                     f"| {maxd} | {blob} | {flip} | {_md_cell(note)} |")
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


__all__ = ["FAILING_STATUSES", "RESULTS_JSON_VERSION", "STATUSES", "STATUS_ORDER", "SceneResult",
           "append_github_step_summary", "count_statuses", "github_summary_markdown",
           "result_record", "results_document", "sort_results", "write_report"]
