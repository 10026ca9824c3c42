"""Every scene in scenes/ rendered and compared with its committed golden (tests/goldens/).

Equal bytes pass at once; otherwise a pixel fails when a channel differs by more than 5/255
and the test fails when more than 0.1% of pixels fail (the golden module's default rule).
A failure writes actual, expected and diff images to tests/_failures/. `pytest
--update-goldens` rewrites the goldens (look at them before committing).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ggl_cli.golden.compare import Tolerance, compare_images, load_png

ROOT = Path(__file__).resolve().parents[1]
SCENES = sorted((ROOT / "scenes").glob("*.yaml"))
GOLDENS = Path(__file__).resolve().parent / "goldens"
FAILURES = Path(__file__).resolve().parent / "_failures"


@pytest.mark.parametrize("scene", SCENES, ids=lambda p: p.stem)
def test_scene_matches_golden(scene, renderer, request):
    from ggl_cli.golden.metadata import encode_png_with_metadata, write_png_with_metadata
    from ggl_cli.pipeline import output_metadata
    result = renderer.render(scene)
    golden = GOLDENS / f"{scene.stem}.png"
    if request.config.getoption("--update-goldens"):
        GOLDENS.mkdir(exist_ok=True)
        write_png_with_metadata(golden, result.pixels, output_metadata(renderer, scene))
        pytest.skip(f"golden written: {golden}")
    assert golden.exists(), f"no golden for {scene.name}: run pytest --update-goldens"
    if encode_png_with_metadata(result.pixels, output_metadata(renderer, scene)) == golden.read_bytes():
        return                                            # equal bytes: pass at once
    expected = load_png(golden)[..., :3]
    cmp = compare_images(result.pixels, expected, Tolerance())
    if not cmp.passed:
        FAILURES.mkdir(exist_ok=True)
        from PIL import Image
        Image.fromarray(result.pixels).save(FAILURES / f"{scene.stem}.actual.png")
        Image.fromarray(expected).save(FAILURES / f"{scene.stem}.expected.png")
        Image.fromarray(cmp.diff_image()).save(FAILURES / f"{scene.stem}.diff.png")
    assert cmp.passed, (f"{scene.name}: {cmp.failed_pixels} of {cmp.total_pixels} pixels differ by more than 5/255 "
                        f"(max {cmp.max_channel_diff}); see {FAILURES}")


def test_golden_rule_catches_a_small_change(renderer, tmp_path):
    """The comparison above can fail: a slightly moved light is caught."""
    src = ROOT / "scenes" / "fig_point_highlight.yaml"
    moved = tmp_path / "moved.yaml"
    moved.write_text(src.read_text().replace("position: [1.2, 1.4, 1.6]", "position: [1.3, 1.4, 1.6]"))
    a = renderer.render(src).pixels
    b = renderer.render(moved).pixels
    assert not np.array_equal(a, b)
    assert not compare_images(b, a, Tolerance()).passed
