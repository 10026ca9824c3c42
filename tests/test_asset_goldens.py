"""Golden renders of real models from ../shared/assets (spot with its texture, fuze, the
spider, the Cornell box, the crate and Kenney tiles): scenes in tests/asset_scenes/, goldens
in tests/goldens/assets/, checked like the scene goldens (conftest's assert_matches_golden)."""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import assert_matches_golden, shared_assets

HERE = Path(__file__).resolve().parent
SCENES = sorted((HERE / "asset_scenes").glob("*.yaml"))


@pytest.mark.parametrize("scene", SCENES, ids=lambda p: p.stem)
def test_real_asset_render_matches_golden(scene, renderer, request):
    shared_assets()
    result = renderer.render(scene)
    assert not result.warnings, [w.format() for w in result.warnings]
    # golden tests/goldens/assets/<stem>.png; failure files tests/_failures/assets/<stem>.*.png
    assert_matches_golden(request.config, renderer, scene, result.pixels, f"assets/{scene.stem}")
