"""The self-contained HTML page of a golden-test run (``report.html``).

Owns the page's layout and CSS. Scenes that did not pass come first, each as a card: its
message and metrics (both tests of the rule with their verdicts), a *flicker* view (new
and golden in one place: hovering it swaps them; a click, or Space on its checkbox, keeps
them swapped), a *swipe* view (new left of the pointer, golden right of it), the
difference heat map with its colour scale, the amplified difference, the failing pixels,
the compactness test's picture, the largest blob up close and the FLIP error map. A blob
that failed the compactness test is outlined (an SVG box) on every image. Passing scenes
are one summary line each, their images folded away (``<details>``).

Images keep their aspect ratio (width and height attributes, ``height: auto``) and the
page fits a 1280 px wide window. Everything is inline: images as ``data:`` URIs, CSS in
a ``<style>`` element, no scripts, nothing fetched from anywhere; the interactions are
CSS (``:hover``, a checkbox). Nothing here computes a verdict, renders or writes files:
:func:`ggl_cli.golden.report.write_report` does that and calls :func:`render_report_html`.
"""

from __future__ import annotations

import base64
import html
import math
from collections.abc import Sequence

import numpy as np

from ggl_cli.golden.compare import HEAT_TICKS, CompareResult, Tolerance, heat_position, heat_ramp, png_bytes
from ggl_cli.golden.results import SceneResult, count_statuses, percent

#: Hover zones of a swipe view: the line follows the pointer in this many steps.
SWIPE_STEPS = 40
#: Colour of the blob outlines.
BOX_COLOR = "#00e5ff"
#: Colour stops of the heat legend's gradient.
LEGEND_STOPS = 12

_BASE_CSS = """
:root { color-scheme: light dark; --fail: #c62828; --pass: #2e7d32; --warn: #b26a00;
        --line: #8884; --box: BOX_COLOR; }
* { box-sizing: border-box; }
body { font: 14px/1.4 system-ui, sans-serif; margin: 0 auto; padding: 16px 24px; max-width: 1280px; }
h1 { font-size: 1.4em; margin: 0 0 .3em; }
h2 { font-size: 1.1em; margin: 1.2em 0 .3em; }
.summary span { margin-right: 1.2em; font-weight: 600; }
code, .message, .warning { overflow-wrap: anywhere; }
.scene { border-top: 1px solid var(--line); padding: .6em 0; min-width: 0; }
.scene > header { display: flex; flex-wrap: wrap; gap: .2em .8em; align-items: baseline; }
.message { margin: .3em 0 0; }
.status { font-weight: 700; text-transform: uppercase; }
.status-fail, .status-error, .status-missing, .verdict-fail { color: var(--fail); }
.status-pass, .verdict-pass { color: var(--pass); }
.status-updated, .warning { color: var(--warn); }
.verdict { font-weight: 700; text-transform: uppercase; font-size: .85em; }
.metrics { margin: .3em 0 0; padding: 0; list-style: none; font-size: .9em;
           display: flex; flex-wrap: wrap; gap: .1em 1.4em; }
.views { display: grid; grid-template-columns: repeat(auto-fit, minmax(300px, 1fr)); gap: 12px;
         margin: .7em 0 0; }
.figs { display: grid; grid-template-columns: repeat(auto-fill, minmax(180px, 1fr)); gap: 12px;
        margin: .7em 0 0; }
figure { margin: 0; min-width: 0; }
figcaption { font-size: .8em; opacity: .75; margin-top: 2px; }
.placeholder { display: block; padding: 2em 0; text-align: center; font-size: .8em; opacity: .6;
               border: 1px dashed var(--line); }
.stack { position: relative; line-height: 0; max-width: 100%; overflow: hidden;
         border: 1px solid var(--line);
         background: repeating-conic-gradient(#aaa 0 25%, #ddd 0 50%) 0 0 / 16px 16px; }
.stack img { display: block; width: 100%; height: auto; image-rendering: pixelated; }
.view .stack { width: min(100%, calc(72vh * var(--ar, 1.3333))); }
.stack > svg, .flicker .b, .swipe .cut, .swipe .z, .swipe .divider, .tag { position: absolute; }
.stack > svg { inset: 0; width: 100%; height: 100%; z-index: 2; pointer-events: none; }
.boxes rect { fill: none; stroke: var(--box); stroke-width: 2; vector-effect: non-scaling-stroke; }
.tag { top: 4px; left: 4px; z-index: 4; padding: 1px 5px; border-radius: 3px; pointer-events: none;
       font: 600 11px/1.3 system-ui, sans-serif; background: #000b; color: #fff; }
.tag-r { left: auto; right: 4px; }
.flicker { display: grid; grid-template-columns: auto 1fr; align-items: center; column-gap: 4px; }
.flicker .stack { display: block; cursor: pointer; grid-area: 1 / 1 / 2 / 3; }
.flicker .flip { grid-area: 2 / 1; margin: 2px 0 0; }
.flicker figcaption { grid-area: 2 / 2; }
.flicker .flip:focus-visible ~ .stack { outline: 2px solid var(--box); outline-offset: 1px; }
.flicker .b { inset: 0; height: 100%; visibility: hidden; }
.flicker .tag-b { display: none; }
.flicker .stack:hover .b, .flip:checked ~ .stack .b { visibility: visible; }
.flicker .stack:hover .tag-b, .flip:checked ~ .stack .tag-b { display: inline; }
.flicker .stack:hover .tag-a, .flip:checked ~ .stack .tag-a { display: none; }
.flip:checked ~ .stack:hover .b { visibility: hidden; }
.flip:checked ~ .stack:hover .tag-a { display: inline; }
.flip:checked ~ .stack:hover .tag-b { display: none; }
.swipe .stack { cursor: ew-resize; }
.swipe .cut { inset: 0; z-index: 1; clip-path: inset(0 50% 0 0); }
.swipe .cut img { height: 100%; }
.swipe .divider { top: 0; bottom: 0; left: 50%; width: 2px; margin-left: -1px; z-index: 2;
                  background: #fff; box-shadow: 0 0 0 1px #0008; pointer-events: none; }
.swipe .z { top: 0; bottom: 0; z-index: 3; width: calc(100% / SWIPE_STEPS); }
.legend { margin-top: 4px; line-height: 1.2; }
.legend .bar { position: relative; height: 10px; border: 1px solid var(--line); }
.legend .mark { position: absolute; top: -4px; bottom: -4px; width: 2px; margin-left: -1px;
                background: currentColor; }
.legend .ticks { position: relative; height: 1.3em; font-size: .75em; }
.legend .tick { position: absolute; top: 1px; transform: translateX(-50%); }
.legend .tick:first-child { transform: none; }
.legend .tick:last-child { transform: translateX(-100%); }
.legend .note { font-size: .75em; opacity: .75; }
details.scene > summary { white-space: nowrap; overflow: hidden; text-overflow: ellipsis;
                          cursor: pointer; }
details.scene > summary > * { margin-right: .6em; }
details.scene > .body { padding: .3em 0 0 1.2em; }
details.scene .figs { grid-template-columns: repeat(auto-fill, minmax(160px, 240px)); }
"""


def _swipe_css(steps: int = SWIPE_STEPS) -> str:
    """One rule per hover zone of a swipe view: the line (and the clip of the new image)
    moves to the middle of the zone under the pointer."""
    rules = []
    for k in range(steps):
        p = (k + 0.5) * 100.0 / steps
        z = f".swipe .z:nth-of-type({k + 1}):hover"
        rules.append(f"{z} ~ .cut {{ clip-path: inset(0 {100 - p:.2f}% 0 0); }}\n"
                     f"{z} ~ .divider {{ left: {p:.2f}%; }}")
    return "\n".join(rules) + "\n"


def page_css() -> str:
    """The page's whole stylesheet."""
    return (_BASE_CSS.replace("BOX_COLOR", BOX_COLOR).replace("SWIPE_STEPS", str(SWIPE_STEPS))
            + _swipe_css())


# -- small pieces -------------------------------------------------------------------------

def _data_uri(image: np.ndarray) -> str:
    return "data:image/png;base64," + base64.b64encode(png_bytes(image)).decode("ascii")


def _img(image: np.ndarray, alt: str, cls: str = "") -> str:
    h, w = image.shape[:2]
    c = f' class="{cls}"' if cls else ""
    return f'<img alt="{html.escape(alt)}" width="{w}" height="{h}"{c} src="{_data_uri(image)}">'


def _padded_box(box: tuple[int, int, int, int], w: int, h: int) -> tuple[float, float, float, float]:
    """A blob's box grown so it stays visible when the image is shown small: a margin of
    2 % of the image, and at least 6 % of it on each side; clipped to the image."""
    x, y, bw, bh = box
    big = max(w, h)
    pad, least = max(2.0, 0.02 * big), 0.06 * big
    sw, sh = max(bw + 2 * pad, least), max(bh + 2 * pad, least)
    x0, y0 = max(0.0, x + bw / 2 - sw / 2), max(0.0, y + bh / 2 - sh / 2)
    x1, y1 = min(float(w), x + bw / 2 + sw / 2), min(float(h), y + bh / 2 + sh / 2)
    return x0, y0, x1 - x0, y1 - y0


def boxes_svg(c: CompareResult | None) -> str:
    """An SVG overlay outlining the blobs that failed the compactness test ('' when none)."""
    if c is None or c.size_mismatch or not c.blob_boxes():
        return ""
    h, w = c.expected.shape[:2]
    rects = []
    for box in c.blob_boxes():
        x, y, bw, bh = _padded_box(box, w, h)
        rects.append(f'<rect data-blob="{box[0]} {box[1]} {box[2]} {box[3]}" x="{x:.1f}" '
                     f'y="{y:.1f}" width="{bw:.1f}" height="{bh:.1f}"><title>blob {box[2]}x{box[3]} px '
                     f'at x={box[0]}, y={box[1]}</title></rect>')
    return (f'<svg class="boxes" viewBox="0 0 {w} {h}" preserveAspectRatio="none">'
            f'{"".join(rects)}</svg>')


def _figure(caption: str, image: np.ndarray | None, placeholder: str = "", overlay: str = "",
            below: str = "") -> str:
    cap = html.escape(caption)
    if image is None:
        body = f'<span class="placeholder">{html.escape(placeholder or "none")}</span>'
    else:
        body = f'<div class="stack">{_img(image, caption)}{overlay}</div>{below}'
    return f'<figure class="fig">{body}<figcaption>{cap}</figcaption></figure>'


def _aspect(image: np.ndarray) -> str:
    h, w = image.shape[:2]
    return f"{w / h:.4f}"


def _flicker(c: CompareResult, overlay: str, uid: str) -> str:
    box = f"flip-{uid}"
    return ('<figure class="view flicker">'
            f'<input type="checkbox" class="flip" id="{box}" title="show the golden">'
            f'<label for="{box}" class="stack" style="--ar: {_aspect(c.expected)}" '
            'title="hover or click to swap new and golden">'
            f'{_img(c.actual, "new", "a")}{_img(c.expected, "golden", "b")}{overlay}'
            '<span class="tag tag-a">new</span><span class="tag tag-b">golden</span></label>'
            f'<figcaption><label for="{box}">flicker: hover to swap new and golden; click, or '
            'Space on the checkbox, to keep them swapped</label></figcaption></figure>')


def _swipe(c: CompareResult, overlay: str) -> str:
    zones = "".join(f'<i class="z" style="left: {k * 100 / SWIPE_STEPS:.2f}%"></i>'
                    for k in range(SWIPE_STEPS))
    return ('<figure class="view swipe">'
            f'<div class="stack" style="--ar: {_aspect(c.expected)}">'
            f'{_img(c.expected, "golden, swipe", "a")}{zones}'
            f'<div class="cut">{_img(c.actual, "new, swipe")}</div>'
            f'<span class="divider"></span>{overlay}'
            '<span class="tag">new</span><span class="tag tag-r">golden</span></div>'
            '<figcaption>swipe: move the pointer across; new left of the line, golden right of '
            'it</figcaption></figure>')


def heat_legend(t: Tolerance) -> str:
    """The heat map's colour scale: a gradient bar, labelled differences, the thresholds."""
    ts = np.linspace(0.0, 1.0, LEGEND_STOPS)
    stops = ", ".join(f"rgb({r}, {g}, {b}) {p * 100:.1f}%"
                      for p, (r, g, b) in zip(ts, heat_ramp(ts).tolist()))
    ticks = "".join(f'<span class="tick" style="left: {heat_position(v) * 100:.2f}%">{v}</span>'
                    for v in HEAT_TICKS)
    marks = [(t.pixel_threshold, "pixel threshold")]
    if t.blob_enabled:
        marks.append((t.blob_limit, "blob threshold"))
    bars = "".join(f'<span class="mark" style="left: {heat_position(v) * 100:.2f}%" '
                   f'title="{what}: {v}/255"></span>' for v, what in marks)
    note = " · ".join(f"{what} {v}" for v, what in marks)
    return (f'<div class="legend"><div class="bar" style="background: linear-gradient(to right, '
            f'{stops})">{bars}</div><div class="ticks">{ticks}</div>'
            f'<div class="note">largest channel difference, 0–255 (square-root scale); '
            f'marks: {note}</div></div>')


# -- metrics ------------------------------------------------------------------------------

def _verdict(ok: bool) -> str:
    return f'<span class="verdict verdict-{"pass" if ok else "fail"}">{"pass" if ok else "fail"}</span>'


def _blob_item(c: CompareResult) -> str:
    t = c.tolerance
    if not t.blob_enabled:
        return "blob test: off"
    k = t.blob_erode
    text = (f"blob: {c.blob_pixels} px left after a {k}×{k} erosion of {c.strong_pixels} px "
            f"&gt;{t.blob_limit}/255")
    if c.blob_boxes():
        x, y, w, h = c.blob_boxes()[0]
        text += f", largest {w}×{h} at ({x}, {y})"
    return f"{text} {_verdict(c.blob_passed)}"


def _compare_items(c: CompareResult) -> list[str]:
    if c.size_mismatch:
        return ["size mismatch: new {}x{}, golden {}x{}".format(*c.actual_size, *c.expected_size)]
    items = [f"failed: {percent(c.failed_fraction)} ({c.failed_pixels} / {c.total_pixels} px) "
             f"{_verdict(c.fraction_passed)}", _blob_item(c),
             f"max diff: {c.max_channel_diff} / 255"]
    if c.mean_abs_diff is not None:
        items.append(f"mean abs diff: {c.mean_abs_diff:.3f}")
    if c.psnr is not None:
        items.append("PSNR: " + ("∞" if math.isinf(c.psnr) else f"{c.psnr:.2f} dB"))
    return items


def _metrics_html(r: SceneResult) -> str:
    items: list[str] = []
    c = r.compare
    if c is not None:
        items += _compare_items(c)
        items.append(f"tolerance: {html.escape(c.tolerance.describe())}")
    if r.flip_mean is not None:
        items.append(f"FLIP mean: {r.flip_mean:.4f}")
    if r.duration_s is not None:
        items.append(f"time: {r.duration_s:.2f} s")
    # items hold numbers and fixed text only (with deliberate markup), no user text
    return '<ul class="metrics">' + "".join(f"<li>{i}</li>" for i in items) + "</ul>"


# -- scenes -------------------------------------------------------------------------------

def blob_zoom(c: CompareResult, least: int = 24) -> np.ndarray | None:
    """The largest failing blob up close: the same crop of the new image and of the
    golden side by side (a 1 px white line between), at least ``least`` pixels a side
    where the image allows; None when no blob failed."""
    if not c.blob_boxes():
        return None
    h, w = c.expected.shape[:2]
    x, y, bw, bh = c.blob_boxes()[0]
    side_w, side_h = min(w, max(least, 2 * bw)), min(h, max(least, 2 * bh))
    x0 = min(max(0, x + bw // 2 - side_w // 2), w - side_w)
    y0 = min(max(0, y + bh // 2 - side_h // 2), h - side_h)
    crop = (slice(y0, y0 + side_h), slice(x0, x0 + side_w), slice(0, 3))
    line = np.full((side_h, 1, 3), 255, np.uint8)
    return np.concatenate([c.actual[crop], line, c.expected[crop]], axis=1)


def _comparison_figures(c: CompareResult, overlay: str, flip_map: np.ndarray | None,
                        failed: bool) -> list[str]:
    figs = [_figure("heat map", c.heat_image(), overlay=overlay, below=heat_legend(c.tolerance)),
            _figure("difference ×10", c.diff_image(), overlay=overlay),
            _figure("failing pixels", c.mask_image(), overlay=overlay)]
    if not c.blob_passed:
        figs.append(_figure("blob (orange: >blob threshold, yellow: left after erosion)",
                            c.blob_image(), overlay=overlay))
        figs.append(_figure("largest blob up close: new | golden", blob_zoom(c)))
    if failed:
        figs.append(_figure("FLIP error", flip_map, "FLIP unavailable", overlay=overlay))
    return figs


def _card_body(r: SceneResult, uid: str) -> tuple[str, str]:
    """``(views, figures)`` of a scene that did not pass."""
    c = r.compare
    if c is None or c.identical or c.size_mismatch:
        figs = [_figure("new", r.actual, "not rendered"),
                _figure("golden", r.expected, "no golden")]
        if c is not None and c.size_mismatch:
            figs += [_figure("difference ×10", c.diff_image()),
                     _figure("failing pixels", c.mask_image())]
        return "", "".join(figs)
    overlay = boxes_svg(c)
    views = f'<div class="views">{_flicker(c, overlay, uid)}{_swipe(c, overlay)}</div>'
    figs = _comparison_figures(c, overlay, r.flip_map, r.status == "fail")
    return views, "".join(figs)


def _head(r: SceneResult) -> str:
    status = html.escape(r.status)
    return (f'<span class="status status-{status}">{status}</span>'
            f'<strong class="name">{html.escape(r.name)}</strong>'
            f'<code>{html.escape(r.scene.as_posix())}</code>')


def _warning(r: SceneResult) -> str:
    return (f'<div class="warning">warning: {html.escape(r.renderer_warning)}</div>'
            if r.renderer_warning else "")


def _attrs(r: SceneResult) -> str:
    status = html.escape(r.status)
    return f'class="scene row row-{status}" data-status="{status}" data-name="{html.escape(r.name)}"'


def card_html(r: SceneResult, uid: str = "0") -> str:
    """A scene that did not pass (or was updated): a card with everything shown; ``uid``
    tells its form controls apart from other cards' (any text unique on the page)."""
    views, figs = _card_body(r, uid)
    return (f'<section {_attrs(r)}><header>{_head(r)}</header>'
            f'<p class="message">{html.escape(r.summary())}</p>{_warning(r)}{_metrics_html(r)}'
            f'{views}<div class="figs">{figs}</div></section>')


def pass_line_html(r: SceneResult) -> str:
    """A passing scene: one summary line; its metrics and images folded away."""
    c = r.compare
    if c is not None and c.identical:
        figs = _figure("new = golden", r.actual, "not rendered")
    else:
        figs = _figure("new", r.actual, "not rendered") + _figure("golden", r.expected, "no golden")
        if c is not None and not c.size_mismatch:
            figs += _figure("heat map", c.heat_image(), below=heat_legend(c.tolerance))
    note = '<span class="warning">⚠ renderer</span>' if r.renderer_warning else ""
    time = f"<span>{r.duration_s:.2f} s</span>" if r.duration_s is not None else ""
    return (f'<details {_attrs(r)}><summary>{_head(r)}'
            f'<span class="message">{html.escape(r.summary())}</span>{note}{time}</summary>'
            f'<div class="body">{_warning(r)}{_metrics_html(r)}<div class="figs">{figs}</div>'
            f'</div></details>')


def render_report_html(results: Sequence[SceneResult], title: str = "ggl golden test report") -> str:
    """The HTML text of the report (scenes in the order given; see
    :func:`ggl_cli.golden.results.sort_results`)."""
    counts = count_statuses(results)
    parts = [f'<span class="status-{s}">{counts[s]} {s}</span>'
             for s in ("fail", "error", "missing", "updated", "pass") if counts[s]]
    cards = "\n".join(card_html(r, str(i)) for i, r in enumerate(results) if r.status != "pass")
    passes = "\n".join(pass_line_html(r) for r in results if r.status == "pass")
    if passes:
        passes = f'<h2>{counts["pass"]} passing (click a line to see its images)</h2>\n{passes}'
    t = html.escape(title)
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{t}</title><style>{page_css()}</style></head>\n<body>"
        f"<h1>{t}</h1>"
        f'<p class="summary"><span>{counts["total"]} scene{"" if counts["total"] == 1 else "s"}</span>'
        f'{"".join(parts)}</p>\n'
        f'<div id="results">\n{cards}\n{passes}\n</div></body></html>\n'
    )


__all__ = ["BOX_COLOR", "SWIPE_STEPS", "blob_zoom", "boxes_svg", "card_html", "heat_legend", "page_css",
           "pass_line_html", "render_report_html"]
