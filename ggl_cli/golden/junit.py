"""JUnit XML for golden-test results, for CI test reporters.

Owns the mapping of :class:`~ggl_cli.golden.report.SceneResult` statuses onto JUnit:
``fail`` and ``missing`` are ``<failure>``, ``error`` is ``<error>``, ``pass`` and
``updated`` pass (an update is noted in ``<system-out>``). A failure's text lists the
metrics, the verdict of both tests of the rule (``fraction_passed``, ``blob_passed`` with
``strong_pixels``, ``blob_pixels`` and ``blob_boxes``) and the tolerance. One ``<testsuite>`` inside
``<testsuites>``, both carrying ``tests``/``failures``/``errors``/``skipped`` counts; no
timestamps or host names, so the same results give the same bytes. Written atomically.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path

from ggl_cli.golden.metadata import atomic_write_bytes
from ggl_cli.golden.report import SceneResult

# Characters XML 1.0 cannot carry at all (ElementTree would write them verbatim).
_XML_ILLEGAL = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]")


def _clean(text: object) -> str:
    return _XML_ILLEGAL.sub("\ufffd", str(text))


def _classname(r: SceneResult) -> str:
    parent = r.scene.parent.as_posix()
    if parent in ("", "."):
        return "ggl"
    return "ggl." + re.sub(r"[/\\]+", ".", parent).strip(".")


def _details(r: SceneResult) -> str:
    lines = [f"scene: {r.scene.as_posix()}"]
    if r.golden_path is not None:
        lines.append(f"golden: {r.golden_path.as_posix()}")
    c = r.compare
    if c is not None:
        m = c.metrics()
        for key in ("actual_size", "expected_size", "failed_pixels", "total_pixels",
                    "failed_fraction", "max_channel_diff", "mean_abs_diff", "rmse", "psnr",
                    "fraction_passed", "strong_pixels", "blob_pixels", "blob_passed",
                    "blob_boxes"):
            lines.append(f"{key}: {m[key]}")
        lines.append("tolerance: " + " ".join(f"{k}={v}" for k, v in c.tolerance.to_dict().items()))
    if r.flip_mean is not None:
        lines.append(f"flip_mean: {r.flip_mean:.6f}")
    if r.renderer_warning:
        lines.append(f"warning: {r.renderer_warning}")
    return "\n".join(lines)


def junit_tree(results: Sequence[SceneResult], suite_name: str = "ggl") -> ET.ElementTree:
    """The JUnit document as an ElementTree (testcases in the order given)."""
    tests = len(results)
    failures = sum(r.status in ("fail", "missing") for r in results)
    errors = sum(r.status == "error" for r in results)
    total_time = sum(r.duration_s or 0.0 for r in results)
    counts = {"tests": str(tests), "failures": str(failures), "errors": str(errors),
              "skipped": "0", "time": f"{total_time:.3f}"}

    root = ET.Element("testsuites", {"name": _clean(suite_name), **counts})
    suite = ET.SubElement(root, "testsuite", {"name": _clean(suite_name), **counts})
    for r in results:
        case = ET.SubElement(suite, "testcase", {
            "classname": _clean(_classname(r)),
            "name": _clean(r.name),
            "file": _clean(r.scene.as_posix()),
            "time": f"{(r.duration_s or 0.0):.3f}",
        })
        if r.status in ("fail", "missing"):
            kind = "GoldenMismatch" if r.status == "fail" else "MissingGolden"
            el = ET.SubElement(case, "failure", {"message": _clean(r.summary()), "type": kind})
            el.text = _clean(_details(r))
        elif r.status == "error":
            el = ET.SubElement(case, "error", {"message": _clean(r.summary()),
                                               "type": "RenderError"})
            el.text = _clean(_details(r))
        out_lines = []
        if r.status == "updated":
            out_lines.append(f"golden updated: {r.summary()}")
        if r.renderer_warning and r.status not in ("fail", "missing", "error"):
            out_lines.append(f"warning: {r.renderer_warning}")
        if out_lines:
            ET.SubElement(case, "system-out").text = _clean("\n".join(out_lines))
    ET.indent(root)
    return ET.ElementTree(root)


def junit_bytes(results: Sequence[SceneResult], suite_name: str = "ggl") -> bytes:
    """The JUnit XML document as UTF-8 bytes, with an XML declaration."""
    root = junit_tree(results, suite_name).getroot()
    assert root is not None                # junit_tree always builds one around its testsuites
    return (b'<?xml version="1.0" encoding="UTF-8"?>\n'
            + ET.tostring(root, encoding="utf-8", xml_declaration=False) + b"\n")


def write_junit(results: Sequence[SceneResult], path: str | Path,
                suite_name: str = "ggl") -> Path:
    """Write the results as JUnit XML to ``path`` atomically; return the path."""
    return atomic_write_bytes(path, junit_bytes(results, suite_name))
