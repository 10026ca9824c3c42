"""Shared fixtures: one warm Renderer per test session, scene-dict rendering, asset paths."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
SHARED_ASSETS = ROOT.parent / "shared" / "assets"


def shared_assets() -> Path:
    """The real-world assets beside the checkout: fail under CI when missing, else skip."""
    if not SHARED_ASSETS.is_dir():
        if os.environ.get("CI") == "true":
            pytest.fail(f"{SHARED_ASSETS} is missing (CI=true)")
        pytest.skip(f"{SHARED_ASSETS} not found")
    return SHARED_ASSETS


@pytest.fixture(scope="session")
def renderer(ggl_renderer):
    """The session's warm Renderer: the one the ggl pytest plugin offers users (ggl_renderer)."""
    return ggl_renderer


@pytest.fixture
def render_dict(renderer, tmp_path):
    """Render a scene given as a dict (written to tmp_path/scene.yaml); returns float RGB in 0..255."""
    def run(scene: dict, name: str = "scene.yaml") -> np.ndarray:
        path = tmp_path / name
        path.write_text(yaml.safe_dump(scene, sort_keys=False), encoding="utf-8")
        return renderer.render(path).pixels
    return run
