"""``ggl test`` and ``ggl diff`` end to end (in-process CLI runs on small scenes).

Covers: pass by equal bytes, a failure (exit 1) with report.html, results.json and JUnit,
a missing golden, --update writing only missing and failing goldens, the per-scene
``test:`` block and the CLI overrides, scene errors (exit 2, the others still run),
per-renderer golden folders and the renderer warning, $GITHUB_STEP_SUMMARY, the report
in headless Chromium (failing scene first), and ``ggl diff``'s metrics and exit codes.
"""

from __future__ import annotations

import json
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import CHROMIUM_ARGS, chromium
from typer.testing import CliRunner

from ggl_cli.cli.main import app

W, H = 48, 36


@pytest.fixture(autouse=True)
def _isolated(tmp_path, monkeypatch, renderer):
    """Run in tmp_path (the default report folder is relative) and never touch a real
    GitHub job summary."""
    monkeypatch.delenv("GITHUB_STEP_SUMMARY", raising=False)
    monkeypatch.chdir(tmp_path)
    yield


def scene(color=(0.8, 0.3, 0.2), light=(1.0, 1.0, 2.0), test=None, size=(W, H)) -> dict:
    d = {
        "ggl": 1,
        "output": {"width": size[0], "height": size[1], "samples": 1, "background": [0.05, 0.05, 0.1]},
        "camera": {"position": [0, 0, 3], "fov": 45},
        "lights": [{"type": "ambient", "color": [0.1, 0.1, 0.1]},
                   {"type": "point", "position": list(light)}],
        "materials": {"m": {"diffuse": list(color), "specular": [1, 1, 1], "shininess": 32}},
        "objects": [{"mesh": "sphere", "material": "m"}],
    }
    if test is not None:
        d["test"] = test
    return d


def write_scene(folder: Path, name: str, data: dict | str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    p = folder / f"{name}.yaml"
    p.write_text(data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False),
                 encoding="utf-8")
    return p


def ggl(*args: str):
    return CliRunner().invoke(app, [str(a) for a in args])


def out_of(res) -> str:
    text = res.stdout
    try:
        text += res.stderr
    except (ValueError, AttributeError):
        pass
    return text


def make_goldens(scenes_dir: Path, goldens: Path) -> None:
    res = ggl("test", scenes_dir, "--goldens", goldens, "--update", "--no-report")
    assert res.exit_code == 0, out_of(res)


# -- ggl test -----------------------------------------------------------------------------

def test_update_then_pass_by_equal_bytes(tmp_path):
    scenes = tmp_path / "scenes"
    write_scene(scenes, "b_second", scene(color=(0.2, 0.7, 0.3)))
    write_scene(scenes, "a_first", scene())
    goldens = tmp_path / "goldens"
    res = ggl("test", scenes, "--goldens", goldens, "--update")
    assert res.exit_code == 0, out_of(res)
    assert sorted(p.name for p in goldens.iterdir()) == ["a_first.png", "b_second.png"]
    assert out_of(res).count("updated") >= 2
    assert not (tmp_path / "ggl-report").exists()        # nothing failed: no default report

    from PIL import Image
    with Image.open(goldens / "a_first.png") as im:
        im.load()
        meta = dict(im.text)
    assert set(meta) >= {"renderer", "gl_version", "ggl_version", "scene"}
    assert meta["scene"] == "a_first.yaml"

    before = {p.name: p.read_bytes() for p in goldens.iterdir()}
    res = ggl("test", scenes, "--goldens", goldens)
    assert res.exit_code == 0, out_of(res)
    text = out_of(res)
    assert text.count("same bytes") == 2
    assert text.index("a_first") < text.index("b_second")  # directory expansion is sorted
    assert {p.name: p.read_bytes() for p in goldens.iterdir()} == before


def test_failure_exit_1_writes_report_and_junit(tmp_path):
    scenes = tmp_path / "scenes"
    write_scene(scenes, "ball", scene())
    write_scene(scenes, "steady", scene(color=(0.3, 0.3, 0.9)))
    goldens = tmp_path / "goldens"
    make_goldens(scenes, goldens)
    write_scene(scenes, "ball", scene(light=(-1.0, 1.0, 2.0)))    # the regression
    res = ggl("test", scenes, "--goldens", goldens, "--report", tmp_path / "rep",
              "--junit", tmp_path / "junit.xml")
    assert res.exit_code == 1, out_of(res)
    assert "FAIL" in out_of(res) and "ball" in out_of(res)

    doc = json.loads((tmp_path / "rep" / "results.json").read_text())
    status = {s["name"]: s["status"] for s in doc["scenes"]}
    assert status == {"ball": "fail", "steady": "pass"}
    ball = next(s for s in doc["scenes"] if s["name"] == "ball")
    assert ball["metrics"]["failed_fraction"] > 0.001
    assert (tmp_path / "rep" / ball["paths"]["report_diff"]).is_file()
    html = (tmp_path / "rep" / "report.html").read_text()
    assert html.index('data-name="ball"') < html.index('data-name="steady"')

    root = ET.parse(tmp_path / "junit.xml").getroot()
    assert root.get("tests") == "2" and root.get("failures") == "1" and root.get("errors") == "0"
    failing = [c.get("name") for c in root.iter("testcase") if c.find("failure") is not None]
    assert failing == ["ball"]
    # a failing golden is never rewritten without --update
    assert ggl("test", scenes, "--goldens", goldens, "--no-report").exit_code == 1


def test_missing_golden_fails_and_writes_default_report(tmp_path):
    scenes = tmp_path / "scenes"
    write_scene(scenes, "lonely", scene())
    res = ggl("test", scenes / "lonely.yaml", "--goldens", tmp_path / "goldens")
    assert res.exit_code == 1, out_of(res)
    assert "MISSING" in out_of(res) and "--update" in out_of(res)
    assert not (tmp_path / "goldens").exists()
    doc = json.loads((tmp_path / "ggl-report" / "results.json").read_text())
    assert [s["status"] for s in doc["scenes"]] == ["missing"]
    # --no-report writes nothing
    shutil.rmtree(tmp_path / "ggl-report")
    assert ggl("test", scenes, "--goldens", tmp_path / "goldens", "--no-report").exit_code == 1
    assert not (tmp_path / "ggl-report").exists()


def test_update_writes_only_missing_and_failing(tmp_path):
    from ggl_cli.golden.compare import load_png
    from ggl_cli.golden.metadata import read_png_metadata, write_png_with_metadata

    scenes = tmp_path / "scenes"
    for n in ("near", "far", "new"):
        write_scene(scenes, n, scene())
    goldens = tmp_path / "goldens"
    make_goldens(scenes, goldens)
    (goldens / "new.png").unlink()
    # "near": within tolerance but not byte-equal (one pixel off by 3, older ggl_version)
    img = load_png(goldens / "near.png")
    meta = read_png_metadata(goldens / "near.png")
    img[0, 0] = np.clip(img[0, 0].astype(int) + 3, 0, 255)
    write_png_with_metadata(goldens / "near.png", img, {**meta, "ggl_version": "0.0.1"})
    # "far": fails (a quarter of the image inverted)
    img2 = load_png(goldens / "far.png")
    img2[: H // 2, : W // 2] = 255 - img2[: H // 2, : W // 2]
    write_png_with_metadata(goldens / "far.png", img2, meta)
    near_before = (goldens / "near.png").read_bytes()
    far_before = (goldens / "far.png").read_bytes()

    res = ggl("test", scenes, "--goldens", goldens, "--update", "--report", tmp_path / "rep")
    assert res.exit_code == 0, out_of(res)
    doc = json.loads((tmp_path / "rep" / "results.json").read_text())
    assert {s["name"]: s["status"] for s in doc["scenes"]} == {
        "far": "updated", "near": "pass", "new": "updated"}
    assert (goldens / "near.png").read_bytes() == near_before          # passing: untouched
    assert (goldens / "far.png").read_bytes() != far_before            # failing: rewritten
    assert (goldens / "new.png").is_file()                             # missing: created
    res = ggl("test", scenes, "--goldens", goldens, "--no-report")
    assert res.exit_code == 0 and out_of(res).count("same bytes") == 2, out_of(res)


def test_scene_test_block_and_cli_precedence(tmp_path):
    scenes = tmp_path / "scenes"
    goldens = tmp_path / "goldens"
    write_scene(scenes, "tol", scene())
    make_goldens(scenes, goldens)
    # a change: the light moves; fails the default rule
    write_scene(scenes, "tol", scene(light=(1.6, 1.0, 2.0)))
    base = ("test", scenes, "--goldens", goldens, "--no-report")
    assert ggl(*base).exit_code == 1
    # the scene's own test: block loosens the rule
    write_scene(scenes, "tol", scene(light=(1.6, 1.0, 2.0),
                                     test={"pixel_threshold": 255, "max_failed_fraction": 0.0}))
    res = ggl(*base)
    assert res.exit_code == 0, out_of(res)
    # a CLI flag overrides that field of the block (threshold back to exact; fraction 0 from block)
    assert ggl(*base, "--threshold", "0").exit_code == 1
    # ...and the other field too
    assert ggl(*base, "--threshold", "0", "--max-failed", "1").exit_code == 0
    # out-of-range flags are bad input
    assert ggl(*base, "--threshold", "256").exit_code == 2


def test_scene_errors_exit_2_and_others_still_run(tmp_path):
    scenes = tmp_path / "scenes"
    goldens = tmp_path / "goldens"
    write_scene(scenes, "good", scene())
    make_goldens(scenes, goldens)
    write_scene(scenes, "broken", "ggl: 1\ncamera: {position: [0, 0, 3]}\nobjects:\n  - {mesh: spher}\n")
    res = ggl("test", scenes, "--goldens", goldens, "--junit", tmp_path / "j.xml")
    assert res.exit_code == 2, out_of(res)
    text = out_of(res)
    assert "ERROR" in text and "broken.yaml:4" in text and "spher" in text
    assert "pass" in text and "good" in text
    root = ET.parse(tmp_path / "j.xml").getroot()
    assert root.get("errors") == "1" and root.get("failures") == "0"
    doc = json.loads((tmp_path / "ggl-report" / "results.json").read_text())
    assert {s["name"]: s["status"] for s in doc["scenes"]} == {"broken": "error", "good": "pass"}
    # a scene file that does not exist is a per-scene error too; an empty folder is bad input
    res = ggl("test", scenes / "good.yaml", tmp_path / "nope.yaml", "--goldens", goldens, "--no-report")
    assert res.exit_code == 2 and "not found" in out_of(res)
    (tmp_path / "empty").mkdir()
    assert ggl("test", tmp_path / "empty", "--goldens", goldens).exit_code == 2


def test_corrupt_golden_is_an_error_until_updated(tmp_path):
    scenes = tmp_path / "scenes"
    goldens = tmp_path / "goldens"
    write_scene(scenes, "c", scene())
    goldens.mkdir()
    (goldens / "c.png").write_bytes(b"not a png")
    assert ggl("test", scenes, "--goldens", goldens, "--no-report").exit_code == 2
    assert ggl("test", scenes, "--goldens", goldens, "--update", "--no-report").exit_code == 0
    assert ggl("test", scenes, "--goldens", goldens, "--no-report").exit_code == 0


def test_renderer_goldens_and_mismatch_warning(tmp_path):
    from ggl_cli.golden.compare import load_png
    from ggl_cli.golden.metadata import read_png_metadata, write_png_with_metadata
    from ggl_cli.golden.runner import renderer_slug

    scenes = tmp_path / "scenes"
    goldens = tmp_path / "goldens"
    write_scene(scenes, "r", scene())
    make_goldens(scenes, goldens)
    meta = read_png_metadata(goldens / "r.png")
    slug = renderer_slug(meta["renderer"])
    assert slug and "/" not in slug and " " not in slug

    # the base golden, made "elsewhere": same pixels but another renderer -> pass + warning
    img = load_png(goldens / "r.png")
    write_png_with_metadata(goldens / "r.png", img, {**meta, "renderer": "Other GPU 9000"})
    res = ggl("test", scenes, "--goldens", goldens, "--renderer-goldens", "--no-report")
    assert res.exit_code == 0, out_of(res)
    assert "different GL implementation" in out_of(res)

    # a failing base golden: --update writes into the renderer's folder, the base stays
    bad = img.copy()
    bad[:, : W // 2] = 0
    write_png_with_metadata(goldens / "r.png", bad, {**meta, "renderer": "Other GPU 9000"})
    base_bytes = (goldens / "r.png").read_bytes()
    assert ggl("test", scenes, "--goldens", goldens, "--renderer-goldens", "--no-report").exit_code == 1
    res = ggl("test", scenes, "--goldens", goldens, "--renderer-goldens", "--update", "--no-report")
    assert res.exit_code == 0, out_of(res)
    assert (goldens / slug / "r.png").is_file()
    assert (goldens / "r.png").read_bytes() == base_bytes
    # now the renderer's own golden wins; without the flag the base one still fails
    res = ggl("test", scenes, "--goldens", goldens, "--renderer-goldens", "--no-report")
    assert res.exit_code == 0 and "same bytes" in out_of(res), out_of(res)
    assert ggl("test", scenes, "--goldens", goldens, "--no-report").exit_code == 1


def test_renderer_slug():
    from ggl_cli.golden.runner import renderer_slug
    assert renderer_slug("llvmpipe (LLVM 15.0.6, 256 bits)") == "llvmpipe"
    assert renderer_slug("NVIDIA GeForce RTX 3080/PCIe/SSE2") == "nvidia-geforce-rtx-3080-pcie-sse2"
    assert renderer_slug("") == "unknown-renderer"


def test_github_step_summary(tmp_path, monkeypatch):
    scenes = tmp_path / "scenes"
    goldens = tmp_path / "goldens"
    write_scene(scenes, "ok", scene())
    write_scene(scenes, "gone", scene())
    make_goldens(scenes, goldens)
    (goldens / "gone.png").unlink()
    summary = tmp_path / "summary.md"
    summary.write_text("earlier step\n")
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", str(summary))
    res = ggl("test", scenes, "--goldens", goldens, "--no-report")
    assert res.exit_code == 1
    text = summary.read_text()
    assert text.startswith("earlier step\n")                     # appended, not replaced
    assert "### ggl golden tests" in text and "`gone`" in text and "`ok`" in text
    assert text.index("`gone`") < text.index("`ok`")             # failures first


def test_option_errors(tmp_path):
    scenes = tmp_path / "scenes"
    write_scene(scenes, "x", scene())
    (tmp_path / "file").write_text("x")
    assert ggl("test", scenes, "--goldens", tmp_path / "file").exit_code == 2
    assert ggl("test", scenes, "--goldens", tmp_path / "g", "--report", "r", "--no-report").exit_code == 2
    other = tmp_path / "other"
    write_scene(other, "x", scene())
    res = ggl("test", scenes, other, "--goldens", tmp_path / "g")
    assert res.exit_code == 2 and "same golden name" in out_of(res)


@pytest.mark.browser
def test_report_from_ggl_test_in_headless_chromium(tmp_path):
    executable = chromium()
    from playwright.sync_api import sync_playwright

    scenes = tmp_path / "scenes"
    goldens = tmp_path / "goldens"
    for n in ("aa_pass", "mm_pass", "zz_fail"):
        write_scene(scenes, n, scene())
    make_goldens(scenes, goldens)
    write_scene(scenes, "zz_fail", scene(color=(0.2, 0.9, 0.2)))
    res = ggl("test", scenes, "--goldens", goldens, "--report", tmp_path / "rep", "--no-flip")
    assert res.exit_code == 1
    html_path = tmp_path / "rep" / "report.html"
    requests: list[str] = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=executable, headless=True, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page()
            page.on("request", lambda req: requests.append(req.url))
            page.goto(html_path.as_uri(), wait_until="load")
            rows = page.locator("#results .scene")
            assert rows.count() == 3
            assert rows.first.get_attribute("data-name") == "zz_fail"
            assert rows.first.get_attribute("data-status") == "fail"
            sizes = rows.first.locator("img").evaluate_all(
                "els => els.map(e => [e.alt, e.complete, e.naturalWidth, e.naturalHeight])")
            assert {"new", "golden", "heat map", "difference ×10", "failing pixels"} \
                <= {s[0] for s in sizes}
            for alt, complete, nw, nh in sizes:
                if "close" not in alt:                   # the blob up close is a crop
                    assert complete and (nw, nh) == (W, H), alt
            assert rows.first.bounding_box()["y"] < rows.nth(1).bounding_box()["y"]
            # the two passes are one folded line each, below the failure
            assert [r.get_attribute("data-name") for r in page.locator("details.scene").all()] \
                == ["aa_pass", "mm_pass"]
        finally:
            browser.close()
    assert [u for u in requests if not u.startswith(("file:", "data:"))] == []


# -- ggl diff -----------------------------------------------------------------------------

@pytest.fixture
def two_images(tmp_path):
    from ggl_cli.golden.compare import png_bytes
    rng = np.random.default_rng(7)
    a = rng.integers(0, 256, (40, 50, 3), dtype=np.uint8)
    b = a.copy()
    b[:4, :5] = 255 - b[:4, :5]          # 20 of 2000 pixels = 1 %
    (tmp_path / "a.png").write_bytes(png_bytes(a))
    (tmp_path / "b.png").write_bytes(png_bytes(b))
    return tmp_path / "a.png", tmp_path / "b.png"


def test_diff_identical_and_different(tmp_path, two_images):
    a, b = two_images
    res = ggl("diff", a, a)
    assert res.exit_code == 0, out_of(res)
    assert "identical" in res.stdout and "PSNR" in res.stdout

    res = ggl("diff", a, b, "-o", tmp_path / "d.png", "--mask", tmp_path / "m.png")
    assert res.exit_code == 1, out_of(res)
    for word in ("failed pixels", "20 of 2000", "1.0000%", "max diff", "RMSE", "PSNR", "FLIP mean"):
        assert word in res.stdout, word
    from ggl_cli.golden.compare import load_png
    d = load_png(tmp_path / "d.png")
    assert d.shape == (40, 50, 3) and d[:4, :5].max() > 0 and d[10:, 10:].max() == 0
    assert load_png(tmp_path / "m.png").shape == (40, 50, 3)

    # both tests of the rule, each with its verdict (the 5x4 block at the corner: 3x2 of it
    # survive the 3x3 erosion, the image's edge counting as not differing)
    assert "failed pixels   FAIL: 20 of 2000" in res.stdout, res.stdout
    assert ("blob test       FAIL: 6 px left after a 3x3 erosion of the 20 px over 32/255; "
            "largest blob 5x4 at x=0, y=0") in res.stdout, res.stdout

    # loosened: 1 % allowed, but the 5x4 block is still a compact blob ...
    res = ggl("diff", a, b, "--max-failed", "0.01", "--blob", tmp_path / "blob.png")
    assert res.exit_code == 1 and "failed pixels   pass" in res.stdout, out_of(res)
    assert "a compact blob differs" in res.stdout
    assert load_png(tmp_path / "blob.png").shape == (40, 50, 3)
    # ... until the compactness test is loosened or turned off
    assert ggl("diff", a, b, "--max-failed", "0.01", "--blob-erode", "0").exit_code == 0
    assert ggl("diff", a, b, "--max-failed", "0.01", "--blob-erode", "5").exit_code == 0
    assert ggl("diff", a, b, "--max-failed", "0.01", "--blob-threshold", "0").exit_code == 0
    res = ggl("diff", a, b, "--max-failed", "0.01", "--blob-erode", "0")
    assert "blob test       off" in res.stdout
    res = ggl("diff", a, b, "--json", "--no-flip")
    m = json.loads(res.stdout)
    assert m["failed_pixels"] == 20 and m["passed"] is False and res.exit_code == 1
    assert m["fraction_passed"] is False and m["blob_passed"] is False
    assert m["blob_boxes"] == [[0, 0, 5, 4]] and m["blob_pixels"] > 0
    assert m["tolerance"]["blob_threshold"] == 32 and m["tolerance"]["blob_erode"] == 3
    assert ggl("diff", a, b, "--blob-erode", "65").exit_code == 2


def test_diff_bad_inputs(tmp_path, two_images):
    a, b = two_images
    assert ggl("diff", a, tmp_path / "missing.png").exit_code == 2
    (tmp_path / "junk.png").write_bytes(b"\x89PNG\r\n\x1a\n garbage")
    res = ggl("diff", tmp_path / "junk.png", a)
    assert res.exit_code == 2 and "junk.png" in out_of(res)
    assert ggl("diff", a, b, "-o", tmp_path / "nodir" / "d.png").exit_code == 2
    assert ggl("diff", a, b, "-o", tmp_path / "d.jpg").exit_code == 2
    # different sizes: a failure (1), not an input error
    from ggl_cli.golden.compare import png_bytes
    (tmp_path / "small.png").write_bytes(png_bytes(np.zeros((10, 10, 3), np.uint8)))
    res = ggl("diff", a, tmp_path / "small.png", "-o", tmp_path / "d.png")
    assert res.exit_code == 1 and "size" in res.stdout


def test_session_renderer_still_draws_after_an_in_process_run(renderer, tmp_path):
    """An in-process ``ggl test`` opens and releases its own GL context; the session's
    renderer makes its own context current again when it draws."""
    p = write_scene(tmp_path / "s", "x", scene())
    before = renderer.render(p).pixels.copy()
    assert ggl("test", p, "--goldens", tmp_path / "g", "--update", "--no-report").exit_code == 0
    assert np.array_equal(renderer.render(p).pixels, before)
