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

def test_report_html_failures_first_self_contained(tmp_path, results):
    path = write_report(results, tmp_path / "report")
    assert path == tmp_path / "report" / "report.html"
    text = path.read_text("utf-8")
    rows = re.findall(r'<tr class="row row-(\w+)" data-status="\w+" data-name="([^"]*)"', text)
    assert [n for _, n in rows] == ["zeta", "sub/bad", "new", "upd", "alpha", "near"]
    assert [s for s, _ in rows] == ["fail", "error", "missing", "updated", "pass", "pass"]
    # nothing external: no URLs, scripts, stylesheets or CSS url()
    bare = re.sub(r"data:image/png;base64,[A-Za-z0-9+/=]+", "data:", text)
    assert "http" not in bare and "//" not in bare
    assert "<script" not in bare and "<link" not in bare and "url(" not in bare
    assert "@import" not in bare and "<iframe" not in bare
    srcs = re.findall(r'src="([^"]*)"', text)
    assert srcs and all(s.startswith("data:image/png;base64,") for s in srcs)
    # user text is escaped
    assert "&lt;bad&gt; &amp; &quot;quoted&quot;" in text
    assert "<bad>" not in text


def test_report_embeds_the_real_images(tmp_path, results):
    text = write_report(results, tmp_path).read_text("utf-8")
    fail_row = text[text.index('data-name="zeta"'):text.index('data-name="sub/bad"')]
    imgs = dict(re.findall(r'<img alt="([^"]*)" width="\d+" height="\d+" src="([^"]*)"', fail_row))
    zeta = results[2]
    np.testing.assert_array_equal(decode_data_uri(imgs["new"]), zeta.actual)
    np.testing.assert_array_equal(decode_data_uri(imgs["golden"]), zeta.expected)
    np.testing.assert_array_equal(decode_data_uri(imgs["difference ×10"]), zeta.compare.diff_image())
    mask = decode_data_uri(imgs["failing pixels"])
    red = np.all(mask == MASK_COLOR, axis=2)
    assert red[4:12, 6:14].all() and red.sum() == 8 * 8
    if flip_available():
        assert "FLIP error" in imgs
        flip = decode_data_uri(imgs["FLIP error"])
        assert flip.shape == (24, 32, 3)
        assert flip[4:12, 6:14].mean() > flip[16:, 20:].mean()
        assert "FLIP mean:" in fail_row
    assert "failed: 8.33 %" in fail_row and "max diff: 255 / 255" in fail_row
    # identical scene: no diff images embedded, but marked identical
    alpha_row = text[text.index('data-name="alpha"'):text.index('data-name="near"')]
    assert alpha_row.count("<img") == 2 and "identical" in alpha_row
    near_row = text[text.index('data-name="near"'):]
    assert "golden made with llvmpipe, now NVIDIA" in near_row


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
    assert "8.33 %" in table[0] and "| 255 |" in table[0]
    assert all(ln.count("|") - ln.count("\\|") == 7 for ln in table)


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

@pytest.mark.browser
def test_report_in_headless_chromium(tmp_path, results):
    executable = chromium()
    from playwright.sync_api import sync_playwright

    html_path = write_report(results, tmp_path / "report")
    requests: list[str] = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=executable, headless=True, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page()
            page.on("request", lambda req: requests.append(req.url))
            page.goto(html_path.as_uri(), wait_until="load")
            rows = page.locator("#results tbody tr")
            assert rows.count() == 6
            first = rows.first
            assert first.get_attribute("data-status") == "fail"
            assert first.get_attribute("data-name") == "zeta"
            assert first.locator(".status").inner_text().strip().lower() == "fail"
            assert first.is_visible()
            imgs = first.locator("img").evaluate_all(
                "els => els.map(e => [e.alt, e.complete, e.naturalWidth, e.naturalHeight])")
            want = {"new", "golden", "difference ×10", "failing pixels"}
            if flip_available():
                want.add("FLIP error")
            assert {alt for alt, *_ in imgs} == want
            for alt, complete, nw, nh in imgs:
                assert complete and (nw, nh) == (32, 24), alt
            # every image on the page decoded
            broken = page.evaluate(
                "Array.from(document.images).filter(i => !(i.complete && i.naturalWidth > 0))"
                ".map(i => i.alt)")
            assert broken == []
            # the first row is the first thing in the table on screen
            box_first = first.bounding_box()
            box_pass = page.locator('tr[data-name="alpha"]').bounding_box()
            assert box_first["y"] < box_pass["y"]
        finally:
            browser.close()
    external = [u for u in requests if not u.startswith(("file:", "data:"))]
    assert external == []
