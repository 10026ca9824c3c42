"""Draw the pictures of the golden rule's compactness (blob) test for the docs, and print
the numbers of every case it is tested on.

    .venv/bin/python docs/golden/make_pictures.py            # writes docs/golden/*.png

Renders the cases of ``tests/test_golden_blob.py`` (its scene and helpers are imported
from there) with one warm renderer: the hole of two triangles dropped from a sphere, a
missing small object, a wrong texture on it, and the anti-aliasing noise cases (fewer
MSAA samples, a sub-pixel camera shift or turn). Prints, per case, the largest channel
difference, the failing pixels (over 5/255), the strong pixels (over 32/255), the pixels
left after the 3x3 erosion and both verdicts. Writes, into ``docs/golden/``:

- ``hole_where.png``: the new render (half size) with the blob's region boxed in cyan;
- ``hole_new.png``, ``hole_golden.png``: that region of the new render and of the golden, x4;
- ``hole_heat.png``: the region of the difference heat map (the report's scale), x4;
- ``hole_blob.png``: the region of the compactness test's picture, x4: pixels over
  32/255 in orange, the survivors of the 3x3 erosion (what failed the image) in yellow;
- ``msaa_blob.png``: the same picture for MSAA 2x against 4x (the middle of the frame,
  x2): orange edges, nothing yellow, nothing left after the erosion;
- ``report.png``: the report page of the hole (when Playwright and Chromium are there).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
OUT = Path(__file__).resolve().parent
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

from test_golden_blob import (  # noqa: E402  (the tests folder is on the path only now)
    blob_scene,
    drop_sphere_triangles,
    render,
    shifted_camera,
    turned_camera,
)
from test_regressions import render_api  # noqa: E402

from ggl_cli.golden.compare import CompareResult, compare_images, png_bytes  # noqa: E402

ZOOM = 4
CROP = (64, 48)             # width, height of the region shown up close
MSAA_BOX = (120, 110, 240, 180)   # the sphere, the crate and the small cube, shown x2


def crop_box(c: CompareResult) -> tuple[int, int, int, int]:
    """``(x0, y0, w, h)``: a CROP-sized region centred on the largest blob."""
    x, y, w, h = c.blob_boxes()[0]
    cw, ch = CROP
    height, width = c.expected.shape[:2]
    x0 = min(max(0, x + w // 2 - cw // 2), width - cw)
    y0 = min(max(0, y + h // 2 - ch // 2), height - ch)
    return x0, y0, cw, ch


def up_close(image: np.ndarray, box: tuple[int, int, int, int], zoom: int = ZOOM) -> np.ndarray:
    x0, y0, w, h = box
    part = image[y0:y0 + h, x0:x0 + w, :3]
    return np.repeat(np.repeat(part, zoom, axis=0), zoom, axis=1)


def boxed_half(image: np.ndarray, box: tuple[int, int, int, int]) -> np.ndarray:
    """The image at half size with ``box`` outlined in cyan (2 px)."""
    half = image[::2, ::2, :3].copy()
    x0, y0, w, h = (v // 2 for v in box)
    cyan = (0, 229, 255)
    half[y0:y0 + h, x0:x0 + 2] = half[y0:y0 + h, x0 + w - 2:x0 + w] = cyan
    half[y0:y0 + 2, x0:x0 + w] = half[y0 + h - 2:y0 + h, x0:x0 + w] = cyan
    return half


def save(name: str, image: np.ndarray) -> None:
    (OUT / name).write_bytes(png_bytes(image))
    print(f"wrote {OUT / name} ({image.shape[1]}x{image.shape[0]})")


def row(what: str, c: CompareResult) -> str:
    verdict = lambda ok: "pass" if ok else "FAIL"  # noqa: E731
    return (f"| {what} | {c.max_channel_diff} | {c.failed_pixels} ({c.failed_fraction:.3%}) | "
            f"{verdict(c.fraction_passed)} | {c.strong_pixels} | {c.blob_pixels} | "
            f"{verdict(c.blob_passed)} | {verdict(c.passed)} |")


def cases(renderer, folder: Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """``{case: (new, golden)}``, every case of the tests."""
    gold = render(renderer, folder, "base", blob_scene())
    holed = render_api(renderer, folder / "base.yaml", drop_sphere_triangles(renderer))
    out = {"two triangles dropped from the sphere": (holed, gold),
           "small object missing": (render(renderer, folder, "gone", blob_scene(pebble=False)), gold),
           "small object, wrong texture": (
               render(renderer, folder, "bricks", blob_scene(pebble_texture="bricks.png")), gold)}
    for samples in (2, 1):
        out[f"MSAA {samples}x vs 4x"] = (render(renderer, folder, f"s{samples}",
                                                blob_scene(samples=samples)), gold)
    for kind, move in (("moved", shifted_camera), ("turned", turned_camera)):
        for px in (0.25, 0.5, 0.75):
            out[f"camera {kind} {px} px"] = (render(renderer, folder, "cam", blob_scene(**move(px))),
                                             gold)
    return out


def report_screenshot(c: CompareResult, folder: Path) -> None:
    """A screenshot of the report of the hole, its failing card, at 1280 px wide."""
    try:
        from conftest import CHROMIUM, CHROMIUM_ARGS
        from playwright.sync_api import sync_playwright
    except ImportError:
        print("no Playwright: report.png skipped")
        return
    from ggl_cli.golden.report import SceneResult, write_report
    page_path = write_report([SceneResult(scene=Path("scenes/spheres.yaml"), name="spheres",
                                          status="fail", compare=c, duration_s=0.3)],
                             folder / "report")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            page.goto(page_path.as_uri(), wait_until="load")
            box = page.locator(".swipe .stack").bounding_box()
            page.mouse.move(box["x"] + 0.36 * box["width"], box["y"] + box["height"] / 2)
            page.screenshot(path=str(OUT / "report.png"), full_page=True)
        finally:
            browser.close()
    print(f"wrote {OUT / 'report.png'}")


def main() -> None:
    import tempfile

    from ggl_cli.pipeline import Renderer
    renderer = Renderer()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        results = {what: compare_images(new, gold) for what, (new, gold) in cases(renderer, folder).items()}
        print("| case | max diff | failing px (>5) | fraction test | strong px (>32) | "
              "left after 3x3 erosion | blob test | verdict |")
        print("|---|---:|---:|---|---:|---:|---|---|")
        for what, c in results.items():
            print(row(what, c))
        hole = results["two triangles dropped from the sphere"]
        box = crop_box(hole)
        save("hole_where.png", boxed_half(hole.actual, box))
        save("hole_new.png", up_close(hole.actual, box))
        save("hole_golden.png", up_close(hole.expected, box))
        save("hole_heat.png", up_close(hole.heat_image(), box))
        save("hole_blob.png", up_close(hole.blob_image(), box))
        msaa = results["MSAA 2x vs 4x"]
        save("msaa_blob.png", up_close(msaa.blob_image(), MSAA_BOX, zoom=2))
        report_screenshot(hole, folder)
    renderer.release()


if __name__ == "__main__":
    main()
