"""Golden reports: report.html (also in headless Chromium), results.json, JUnit, GitHub summary."""

from __future__ import annotations

import base64
import io
import json
import os
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from conftest import CHROMIUM_ARGS, chromium
from PIL import Image

from ggl_cli.golden.compare import MASK_COLOR, Tolerance, compare_images, flip_available, load_png
from ggl_cli.golden.junit import junit_bytes, write_junit
from ggl_cli.golden.report import (
    SceneResult,
    append_github_step_summary,
    github_summary_markdown,
    sort_results,
    write_report,
)


def gradient(h: int = 24, w: int = 32) -> np.ndarray:
    y, x = np.mgrid[0:h, 0:w]
    return np.stack([x * 255 // (w - 1), y * 255 // (h - 1), np.full_like(x, 128)],
                    axis=2).astype(np.uint8)


@pytest.fixture
def results() -> list[SceneResult]:
    """Passes listed first on purpose: the report must put failures first anyway."""
    golden = gradient()
    golden[4:12, 6:14] = 0
    broken = golden.copy()
    broken[4:12, 6:14] = (255, 0, 0)
    ok = golden.copy()
    ok[0, 0, 0] += 3                      # within tolerance
    return [
        SceneResult(scene=Path("scenes/alpha.yaml"), name="alpha", status="pass",
                    compare=compare_images(golden.copy(), golden),
                    golden_path=Path("goldens/alpha.png"), duration_s=0.25),
        SceneResult(scene=Path("scenes/near.yaml"), name="near", status="pass",
                    compare=compare_images(ok, golden), golden_path=Path("goldens/near.png"),
                    renderer_warning="golden made with llvmpipe, now NVIDIA"),
        SceneResult(scene=Path("scenes/zeta.yaml"), name="zeta", status="fail",
                    compare=compare_images(broken, golden, Tolerance()),
                    golden_path=Path("goldens/zeta.png"), duration_s=0.5),
        SceneResult(scene=Path("scenes/new.yaml"), name="new", status="missing",
                    actual=gradient(8, 8), message="no golden goldens/new.png"),
        SceneResult(scene=Path("scenes/sub/bad.yaml"), name="sub/bad", status="error",
                    message="scenes/sub/bad.yaml:3:5: camera.fov: <bad> & \"quoted\" \x07"),
        SceneResult(scene=Path("scenes/upd.yaml"), name="upd", status="updated",
                    actual=gradient(), message="golden rewritten"),
    ]


def decode_data_uri(uri: str) -> np.ndarray:
    assert uri.startswith("data:image/png;base64,")
    return np.array(Image.open(io.BytesIO(base64.b64decode(uri.split(",", 1)[1]))))


# -- SceneResult --------------------------------------------------------------------------

def test_scene_result_rejects_unknown_status():
    with pytest.raises(ValueError, match="status"):
        SceneResult(scene=Path("a.yaml"), name="a", status="passed")


def test_sort_results_failures_first_stable(results):
    order = [r.name for r in sort_results(results)]
    assert order == ["zeta", "sub/bad", "new", "upd", "alpha", "near"]


# -- report.html --------------------------------------------------------------------------

SCENE_RE = re.compile(r'<(section|details) class="scene row row-(\w+)" data-status="\w+" '
                      r'data-name="([^"]*)"')


def scene_html(text: str, name: str) -> str:
    """The HTML of one scene's card or line."""
    starts = [(m.start(), m.group(3)) for m in SCENE_RE.finditer(text)]
    for i, (at, n) in enumerate(starts):
        if n == name:
            return text[at:starts[i + 1][0] if i + 1 < len(starts) else len(text)]
    raise AssertionError(f"no scene {name!r} in the report")


def images_of(fragment: str) -> dict[str, str]:
    """``{alt: data URI}`` of the images in an HTML fragment."""
    return dict(re.findall(r'<img alt="([^"]*)" width="\d+" height="\d+"(?: class="\w+")? '
                           r'src="([^"]*)"', fragment))


def test_report_html_failures_first_self_contained(tmp_path, results):
    path = write_report(results, tmp_path / "report")
    assert path == tmp_path / "report" / "report.html"
    text = path.read_text("utf-8")
    rows = [(m.group(1), m.group(2), m.group(3)) for m in SCENE_RE.finditer(text)]
    assert [n for *_, n in rows] == ["zeta", "sub/bad", "new", "upd", "alpha", "near"]
    assert [s for _, s, _ in rows] == ["fail", "error", "missing", "updated", "pass", "pass"]
    # passing scenes are folded into one <details> line each; the others are cards
    assert [tag for tag, *_ in rows] == ["section"] * 4 + ["details"] * 2
    # nothing external: no URLs, scripts, stylesheets or CSS url()
    bare = re.sub(r"data:image/png;base64,[A-Za-z0-9+/=]+", "data:", text)
    assert "http" not in bare and "//" not in bare
    assert "<script" not in bare and "<link" not in bare and "url(" not in bare
    assert "@import" not in bare and "<iframe" not in bare and " on" + "load=" not in bare
    srcs = re.findall(r'src="([^"]*)"', text)
    assert srcs and all(s.startswith("data:image/png;base64,") for s in srcs)
    # user text is escaped
    assert "&lt;bad&gt; &amp; &quot;quoted&quot;" in text
    assert "<bad>" not in text


def test_report_embeds_the_real_images(tmp_path, results):
    text = write_report(results, tmp_path).read_text("utf-8")
    fail_row = scene_html(text, "zeta")
    imgs = images_of(fail_row)
    zeta = results[2]
    for alt in ("new", "new, swipe"):
        np.testing.assert_array_equal(decode_data_uri(imgs[alt]), zeta.actual)
    for alt in ("golden", "golden, swipe"):
        np.testing.assert_array_equal(decode_data_uri(imgs[alt]), zeta.expected)
    np.testing.assert_array_equal(decode_data_uri(imgs["difference ×10"]), zeta.compare.diff_image())
    np.testing.assert_array_equal(decode_data_uri(imgs["heat map"]), zeta.compare.heat_image())
    mask = decode_data_uri(imgs["failing pixels"])
    red = np.all(mask == MASK_COLOR, axis=2)
    assert red[4:12, 6:14].all() and red.sum() == 8 * 8
    blob_alt = next(a for a in imgs if a.startswith("blob"))
    np.testing.assert_array_equal(decode_data_uri(imgs[blob_alt]), zeta.compare.blob_image())
    zoom = decode_data_uri(imgs["largest blob up close: new | golden"])
    assert zoom.shape == (24, 2 * 24 + 1, 3)          # the whole 24-row image, two crops wide
    if flip_available():
        assert "FLIP error" in imgs
        flip = decode_data_uri(imgs["FLIP error"])
        assert flip.shape == (24, 32, 3)
        assert flip[4:12, 6:14].mean() > flip[16:, 20:].mean()
        assert "FLIP mean:" in fail_row
    assert "failed: 8.33 % (64 / 768 px)" in fail_row and "max diff: 255 / 255" in fail_row
    # both tests of the rule, with their verdicts, and the rule itself
    assert "blob: 36 px left after a 3×3 erosion of 64 px &gt;32/255, largest 8×8 at (6, 4)" in fail_row
    assert fail_row.count('class="verdict verdict-fail"') == 2
    assert "tolerance: &gt;5/255 on &lt;=0.1000% of pixels; no 3x3 blob &gt;32/255" in fail_row
    # the blob is outlined on the images: one SVG box per image that shows it
    assert fail_row.count('data-blob="6 4 8 8"') == fail_row.count('<svg class="boxes"') >= 6
    # the heat map's scale: a gradient bar with labelled differences and the thresholds
    legend = fail_row[fail_row.index('<div class="legend">'):]
    assert "linear-gradient(to right, rgb(0, 0, 4) 0.0%" in legend
    ticks = re.findall(r'<span class="tick" style="left: ([\d.]+)%">(\d+)</span>', legend)
    assert [int(v) for _, v in ticks] == [0, 5, 32, 64, 128, 255]
    assert [float(p) for p, _ in ticks] == pytest.approx(
        [100 * (v / 255) ** 0.5 for v in (0, 5, 32, 64, 128, 255)], abs=0.01)
    assert 'title="pixel threshold: 5/255"' in legend and 'title="blob threshold: 32/255"' in legend
    # identical pass: one line, one image (new = golden), no comparison images
    alpha_row = scene_html(text, "alpha")
    assert alpha_row.startswith("<details") and "<summary>" in alpha_row
    assert list(images_of(alpha_row)) == ["new = golden"]
    near_row = scene_html(text, "near")
    assert "golden made with llvmpipe, now NVIDIA" in near_row and "⚠ renderer" in near_row
    assert set(images_of(near_row)) == {"new", "golden", "heat map"}


def test_report_of_a_size_mismatch_and_of_a_blob_free_failure(tmp_path):
    big, small = gradient(24, 32), gradient(20, 32)
    noisy = gradient()
    noisy[::2, ::2, 0] ^= 64                    # a sparse pattern: fails the fraction, no blob
    rs = [SceneResult(scene=Path("s.yaml"), name="s", status="fail", compare=compare_images(small, big)),
          SceneResult(scene=Path("n.yaml"), name="n", status="fail", compare=compare_images(noisy, gradient()))]
    assert rs[1].compare.blob_passed and not rs[1].compare.fraction_passed
    text = write_report(rs, tmp_path, compute_flip=False).read_text("utf-8")
    s_row, n_row = scene_html(text, "s"), scene_html(text, "n")
    assert "size mismatch: new 32x20, golden 32x24" in s_row
    assert set(images_of(s_row)) == {"new", "golden", "difference ×10", "failing pixels"}
    assert 'class="views"' not in s_row
    assert 'class="views"' in n_row and '<svg class="boxes"' not in n_row
    assert "blob: 0 px left" in n_row and not any(a.startswith("blob") for a in images_of(n_row))


def test_results_json(tmp_path, results):
    write_report(results, tmp_path)
    doc = json.loads((tmp_path / "results.json").read_text("utf-8"))
    assert doc["version"] == 1
    assert doc["summary"] == {"total": 6, "pass": 2, "fail": 1, "missing": 1, "updated": 1,
                              "error": 1}
    by_name = {s["name"]: s for s in doc["scenes"]}
    assert [s["name"] for s in doc["scenes"]] == [r.name for r in results]
    assert {n: s["status"] for n, s in by_name.items()} == {
        "alpha": "pass", "near": "pass", "zeta": "fail", "new": "missing", "sub/bad": "error",
        "upd": "updated"}
    z = by_name["zeta"]
    assert z["metrics"]["failed_pixels"] == 64
    assert z["metrics"]["total_pixels"] == 24 * 32
    assert z["metrics"]["max_channel_diff"] == 255
    assert z["metrics"]["passed"] is False
    # the rule and both of its tests (keys added to version 1; the old ones are unchanged)
    assert z["metrics"]["tolerance"] == {"pixel_threshold": 5, "max_failed_fraction": 0.001,
                                         "blob_threshold": 32, "blob_erode": 3}
    assert (z["metrics"]["fraction_passed"], z["metrics"]["blob_passed"]) == (False, False)
    assert (z["metrics"]["strong_pixels"], z["metrics"]["blob_pixels"]) == (64, 36)
    assert z["metrics"]["blob_boxes"] == [[6, 4, 8, 8]]
    assert z["paths"]["report_blob"] == "images/zeta.blob.png"
    assert (tmp_path / z["paths"]["report_blob"]).is_file()
    assert z["paths"]["scene"] == "scenes/zeta.yaml" and z["paths"]["golden"] == "goldens/zeta.png"
    assert z["duration_s"] == 0.5
    if flip_available():
        assert 0 < z["metrics"]["flip_mean"] < 1
    # images of non-passing scenes saved next to the report, pixels intact
    np.testing.assert_array_equal(load_png(tmp_path / z["paths"]["report_new"]), results[2].actual)
    np.testing.assert_array_equal(load_png(tmp_path / z["paths"]["report_diff"]),
                                  results[2].compare.diff_image())
    assert by_name["alpha"]["metrics"]["identical"] is True
    assert by_name["alpha"]["metrics"]["psnr"] is None      # inf is not JSON
    assert "report_new" not in by_name["alpha"]["paths"]
    assert by_name["sub/bad"]["metrics"] is None
    assert by_name["sub/bad"]["message"].startswith("scenes/sub/bad.yaml:3:5:")
    assert by_name["near"]["renderer_warning"] == "golden made with llvmpipe, now NVIDIA"
    assert (tmp_path / by_name["new"]["paths"]["report_new"]).exists()


def test_write_report_without_flip_and_images(tmp_path, results):
    write_report(results, tmp_path, compute_flip=False, write_images=False)
    assert not (tmp_path / "images").exists()
    doc = json.loads((tmp_path / "results.json").read_text("utf-8"))
    assert "flip_mean" not in doc["scenes"][2]["metrics"]


# -- JUnit --------------------------------------------------------------------------------

def test_junit_counts_and_cases(tmp_path, results):
    path = write_junit(results, tmp_path / "out" / "junit.xml")
    root = ET.parse(path).getroot()
    assert root.tag == "testsuites"
    suites = root.findall("testsuite")
    assert len(suites) == 1
    suite = suites[0]
    for el in (root, suite):
        assert el.get("tests") == "6"
        assert el.get("failures") == "2"     # fail + missing
        assert el.get("errors") == "1"
        assert el.get("skipped") == "0"
    cases = {c.get("name"): c for c in suite.findall("testcase")}
    assert list(cases) == [r.name for r in results]
    z = cases["zeta"].find("failure")
    assert z is not None and z.get("type") == "GoldenMismatch"
    assert "64 of 768 pixels" in z.get("message")
    assert "max_channel_diff: 255" in z.text
    assert "a compact blob differs" in z.get("message")
    for line in ("fraction_passed: False", "strong_pixels: 64", "blob_pixels: 36",
                 "blob_passed: False", "blob_boxes: [[6, 4, 8, 8]]",
                 "tolerance: pixel_threshold=5 max_failed_fraction=0.001 blob_threshold=32 "
                 "blob_erode=3"):
        assert line in z.text.splitlines(), line
    assert cases["new"].find("failure").get("type") == "MissingGolden"
    err = cases["sub/bad"].find("error")
    assert err is not None and "<bad>" in err.get("message")    # escaped on disk, intact here
    assert cases["sub/bad"].get("classname") == "ggl.scenes.sub"
    for ok in ("alpha", "near", "upd"):
        assert cases[ok].find("failure") is None and cases[ok].find("error") is None
    assert "golden updated" in cases["upd"].find("system-out").text
    assert cases["alpha"].get("time") == "0.250"
    assert sorted(os.listdir(path.parent)) == ["junit.xml"]


def test_junit_is_deterministic(results):
    assert junit_bytes(results) == junit_bytes(results)
    assert junit_bytes(results).startswith(b'<?xml version="1.0" encoding="UTF-8"?>')


def test_junit_all_pass(tmp_path):
    img = gradient()
    rs = [SceneResult(scene=Path(f"s{i}.yaml"), name=f"s{i}", status="pass",
                      compare=compare_images(img, img)) for i in range(3)]
    suite = ET.parse(write_junit(rs, tmp_path / "j.xml")).getroot().find("testsuite")
    assert (suite.get("tests"), suite.get("failures"), suite.get("errors")) == ("3", "0", "0")


# -- GitHub step summary ------------------------------------------------------------------

def test_github_summary_markdown(results):
    md = github_summary_markdown(results)
    lines = md.splitlines()
    table = [ln for ln in lines if ln.startswith("| `")]
    assert [re.match(r"\| `([^`]*)`", ln).group(1) for ln in table] == [
        "zeta", "sub/bad", "new", "upd", "alpha", "near"]
    assert "6 scenes" in md and "1 fail" in md and "2 pass" in md
    assert "8.33 %" in table[0] and "| 255 | 36 |" in table[0]      # max diff, blob pixels
    assert "| blob px |" in md
    assert all(ln.count("|") - ln.count("\\|") == 8 for ln in table)


def test_append_github_step_summary(tmp_path, monkeypatch, results):
    summary = tmp_path / "summary.md"
    summary.write_text("# earlier step\n", "utf-8")
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", str(summary))
    assert append_github_step_summary(results) == summary
    text = summary.read_text("utf-8")
    assert text.startswith("# earlier step\n")
    assert text.index("`zeta`") < text.index("`alpha`")
    append_github_step_summary(results)
    assert summary.read_text("utf-8").count("### ggl golden tests") == 2


def test_step_summary_unset_writes_nothing(tmp_path, monkeypatch, results):
    monkeypatch.delenv("GITHUB_STEP_SUMMARY", raising=False)
    monkeypatch.chdir(tmp_path)
    assert append_github_step_summary(results) is None
    assert os.listdir(tmp_path) == []


# -- the report in a real browser ---------------------------------------------------------

def disc_scene(w: int = 480, h: int = 360, hole: bool = False) -> np.ndarray:
    """A blue disc (a sphere seen from afar) on a dark gradient; with ``hole``, a 6x6 hole
    in it (a compact blob that the fraction test alone lets through)."""
    y, x = np.mgrid[0:h, 0:w]
    img = np.zeros((h, w, 3), np.uint8)
    img[..., 2] = 30 + 40 * y // h
    disc = (x - w / 2) ** 2 + (y - h / 2) ** 2 <= (min(w, h) * 0.3) ** 2
    img[disc] = (60, 110, 220)
    if hole:
        img[h // 2 - 3:h // 2 + 3, w // 2 - 3:w // 2 + 3] = (5, 5, 30)
    return img


@pytest.fixture
def browser_results() -> list[SceneResult]:
    """A 480x360 failure by a blob only, a 240x360 (portrait) failure, and passes."""
    gold = disc_scene()
    tall = disc_scene(240, 360)
    tall_new = tall.copy()
    tall_new[40:80, 40:80] = 255
    c = compare_images(disc_scene(hole=True), gold)
    assert c.fraction_passed and not c.blob_passed       # the rule's blob test caught it
    return [SceneResult(scene=Path(f"scenes/p{i}.yaml"), name=f"p{i}", status="pass",
                        compare=compare_images(gold, gold), duration_s=0.1,
                        message="identical to goldens/p.png (same bytes) " + "and more " * 40)
            for i in range(3)] + [
        SceneResult(scene=Path("scenes/hole.yaml"), name="hole", status="fail", compare=c),
        SceneResult(scene=Path("scenes/tall.yaml"), name="tall", status="fail",
                    compare=compare_images(tall_new, tall))]


def _launch(p, executable):
    browser = p.chromium.launch(executable_path=executable, headless=True, args=CHROMIUM_ARGS)
    return browser, browser.new_page(viewport={"width": 1280, "height": 900})


def _png(data: bytes) -> np.ndarray:
    return np.array(Image.open(io.BytesIO(data)).convert("RGB")).astype(int)


@pytest.mark.browser
def test_report_in_headless_chromium(tmp_path, results):
    executable = chromium()
    from playwright.sync_api import sync_playwright

    html_path = write_report(results, tmp_path / "report")
    requests: list[str] = []
    with sync_playwright() as p:
        browser, page = _launch(p, executable)
        try:
            page.on("request", lambda req: requests.append(req.url))
            page.goto(html_path.as_uri(), wait_until="load")
            rows = page.locator("#results .scene")
            assert rows.count() == 6
            first = rows.first
            assert first.get_attribute("data-status") == "fail"
            assert first.get_attribute("data-name") == "zeta"
            assert first.locator(".status").inner_text().strip().lower() == "fail"
            assert first.is_visible()
            imgs = first.locator("img").evaluate_all(
                "els => els.map(e => [e.alt, e.complete, e.naturalWidth, e.naturalHeight])")
            want = {"new", "golden", "new, swipe", "golden, swipe", "heat map", "difference ×10",
                    "failing pixels", "blob (orange: >blob threshold, yellow: left after erosion)",
                    "largest blob up close: new | golden"}
            if flip_available():
                want.add("FLIP error")
            assert {alt for alt, *_ in imgs} == want
            for alt, complete, nw, nh in imgs:
                assert complete and (nw, nh) == ((49, 24) if "close" in alt else (32, 24)), alt
            # every image on the page decoded
            broken = page.evaluate(
                "Array.from(document.images).filter(i => !(i.complete && i.naturalWidth > 0))"
                ".map(i => i.alt)")
            assert broken == []
            # the first card is the first thing in the list on screen
            box_first = first.bounding_box()
            box_pass = page.locator('[data-name="alpha"]').bounding_box()
            assert box_first["y"] < box_pass["y"]
        finally:
            browser.close()
    external = [u for u in requests if not u.startswith(("file:", "data:"))]
    assert external == []


@pytest.mark.browser
def test_report_layout_aspect_and_width_in_chromium(tmp_path, browser_results):
    """At a 1280 px wide window nothing runs off the page, and every image keeps its
    aspect ratio (a 480x360 disc stays round, a portrait image stays portrait)."""
    executable = chromium()
    from playwright.sync_api import sync_playwright

    html_path = write_report(browser_results, tmp_path / "report", compute_flip=False)
    with sync_playwright() as p:
        browser, page = _launch(p, executable)
        try:
            page.goto(html_path.as_uri(), wait_until="load")
            assert page.evaluate("document.documentElement.scrollWidth") <= 1280
            # no element shows past the right edge (clipping ancestors taken into account:
            # a passing line's long message is cut off with an ellipsis)
            wide = page.evaluate("""Array.from(document.querySelectorAll('body *')).filter(e => {
                let right = e.getBoundingClientRect().right;
                for (let a = e.parentElement; a; a = a.parentElement)
                    if (getComputedStyle(a).overflowX !== 'visible')
                        right = Math.min(right, a.getBoundingClientRect().right);
                return right > 1280.5; }).map(e => e.tagName + '.' + e.className)""")
            assert wide == []
            shown = page.locator("img").evaluate_all("""els => els
                .map(e => [e.alt, e.naturalWidth, e.naturalHeight,
                           e.getBoundingClientRect().width, e.getBoundingClientRect().height])
                .filter(x => x[3] > 0)""")
            assert len(shown) >= 14
            for alt, nw, nh, w, h in shown:
                assert abs(h - w * nh / nw) <= 1.0, (alt, nw, nh, w, h)
            # the views of the 480x360 failure are shown bigger than the image's thumbnails
            view = page.locator('[data-name="hole"] .flicker .stack').bounding_box()
            thumb = page.locator('[data-name="hole"] .figs .stack').first.bounding_box()
            assert view["width"] > 1.5 * thumb["width"] and view["width"] >= 480
            # the disc on screen is as wide as it is tall (within a pixel or two of rounding)
            shot = _png(page.locator('[data-name="hole"] .flicker .stack img.a').screenshot())
            blue = (shot[..., 2] > 180) & (shot[..., 0] < 120)
            ys, xs = np.nonzero(blue)
            assert abs((xs.max() - xs.min()) - (ys.max() - ys.min())) <= 2
            # passing scenes: one line each, their images folded away
            for line in page.locator("details.scene").all():
                summary = line.locator("summary").bounding_box()
                assert summary["height"] < 30 and summary["x"] + summary["width"] <= 1280
                assert not line.locator("img").first.is_visible()
            page.locator('details[data-name="p0"] summary').click()
            assert page.locator('details[data-name="p0"] img').first.is_visible()
        finally:
            browser.close()


@pytest.mark.browser
def test_report_flicker_swipe_and_blob_outline_in_chromium(tmp_path, browser_results):
    executable = chromium()
    from playwright.sync_api import sync_playwright

    html_path = write_report(browser_results, tmp_path / "report", compute_flip=False)
    hole = browser_results[3].compare
    with sync_playwright() as p:
        browser, page = _launch(p, executable)
        try:
            page.goto(html_path.as_uri(), wait_until="load")
            card = page.locator('[data-name="hole"]')
            stack = card.locator(".flicker .stack")
            golden_img = card.locator(".flicker img.b")

            def showing() -> str:
                vis = golden_img.evaluate("e => getComputedStyle(e).visibility")
                return "golden" if vis == "visible" else "new"

            def picture() -> np.ndarray:
                return _png(stack.screenshot())

            page.mouse.move(0, 0)
            assert showing() == "new" and card.locator(".flicker .tag-a").is_visible()
            before = picture()
            # hover: the golden (no hole) is shown, the tag says so
            stack.hover()
            assert showing() == "golden" and card.locator(".flicker .tag-b").is_visible()
            hovered = picture()
            box = stack.bounding_box()
            scale = box["width"] / 480
            cy, cx = int(180 * scale), int(240 * scale)
            assert np.abs(before[cy - 2:cy + 2, cx - 2:cx + 2] - hovered[cy - 2:cy + 2, cx - 2:cx + 2]).max() > 100
            page.mouse.move(0, 0)
            assert showing() == "new"
            # the key: Tab to the view's checkbox, Space swaps, Space again swaps back
            card.locator(".flicker .flip").focus()
            page.keyboard.press("Space")
            assert showing() == "golden"
            assert np.abs(picture() - hovered).max() <= 8
            page.keyboard.press("Space")
            assert showing() == "new"
            # swipe: the line follows the pointer; new on its left, golden on its right
            sw = card.locator(".swipe .stack")
            sbox = sw.bounding_box()
            for frac in (0.2, 0.8):
                page.mouse.move(sbox["x"] + frac * sbox["width"], sbox["y"] + sbox["height"] / 2)
                line = card.locator(".swipe .divider").bounding_box()
                assert abs(line["x"] + line["width"] / 2 - (sbox["x"] + frac * sbox["width"])) \
                    <= sbox["width"] / 40
            page.mouse.move(sbox["x"] + 0.8 * sbox["width"], sbox["y"] + sbox["height"] / 2)
            shot = _png(sw.screenshot())                 # the hole (left of the line) shows
            assert shot[cy - 2:cy + 2, cx - 2:cx + 2].max() < 60
            page.mouse.move(sbox["x"] + 0.2 * sbox["width"], sbox["y"] + sbox["height"] / 2)
            shot = _png(sw.screenshot())                 # now it is right of the line: golden
            assert shot[cy - 2:cy + 2, cx - 2:cx + 2, 2].min() > 180
            # the blob is outlined where it is, on every image of the card
            (bx, by, bw, bh), = hole.blob_boxes()
            rects = card.locator("svg.boxes rect")
            assert rects.count() >= 6
            for i in range(rects.count()):
                rect = rects.nth(i).bounding_box()
                img = rects.nth(i).locator("xpath=ancestor::*[contains(@class,'stack')][1]").bounding_box()
                s = img["width"] / 480
                assert rect["x"] <= img["x"] + bx * s and img["x"] + (bx + bw) * s <= rect["x"] + rect["width"]
                assert rect["y"] <= img["y"] + by * s and img["y"] + (by + bh) * s <= rect["y"] + rect["height"]
                assert rect["width"] < img["width"] / 4           # a box around it, not the image
            # the heat map's legend: a bar with labelled differences under the map
            ticks = card.locator(".legend .tick").all_inner_texts()
            assert ticks == ["0", "5", "32", "64", "128", "255"]
            legend = card.locator(".legend .bar").bounding_box()
            heat = card.locator('img[alt="heat map"]').bounding_box()
            assert abs(legend["width"] - heat["width"]) <= 2 and legend["y"] >= heat["y"] + heat["height"]
        finally:
            browser.close()
