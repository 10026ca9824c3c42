"""Golden renders of real models from ../shared/assets (spot with its texture, fuze, the
spider, the Cornell box, the crate and Kenney tiles): scenes in tests/asset_scenes/."""

from __future__ import annotations

from pathlib import Path

import pytest

from ggl_cli.golden.compare import Tolerance, compare_images, load_png

from conftest import shared_assets

HERE = Path(__file__).resolve().parent
SCENES = sorted((HERE / "asset_scenes").glob("*.yaml"))
GOLDENS = HERE / "goldens" / "assets"


@pytest.mark.parametrize("scene", SCENES, ids=lambda p: p.stem)
def test_real_asset_render_matches_golden(scene, renderer, request):
    shared_assets()
    from ggl_cli.golden.metadata import encode_png_with_metadata, write_png_with_metadata
    from ggl_cli.pipeline import output_metadata
    result = renderer.render(scene)
    assert not result.warnings, [w.format() for w in result.warnings]
    golden = GOLDENS / f"{scene.stem}.png"
    if request.config.getoption("--update-goldens"):
        GOLDENS.mkdir(parents=True, exist_ok=True)
        write_png_with_metadata(golden, result.pixels, output_metadata(renderer, scene))
        pytest.skip(f"golden written: {golden}")
    assert golden.exists(), f"no golden for {scene.name}: run pytest --update-goldens"
    if encode_png_with_metadata(result.pixels, output_metadata(renderer, scene)) == golden.read_bytes():
        return                                            # equal bytes: pass at once
    cmp = compare_images(result.pixels, load_png(golden)[..., :3], Tolerance())
    assert cmp.passed, f"{scene.name}: {cmp.failed_pixels} pixels differ (max {cmp.max_channel_diff})"
