"""Every scene in scenes/ rendered and compared with its committed golden (tests/goldens/).

The check is the one ``ggl test`` and the pytest fixtures use (conftest's
``assert_matches_golden``): equal bytes pass at once; otherwise a pixel fails when a channel
differs by more than 5/255 and the test fails when more than 0.1% of pixels fail (the golden
module's default rule). A failure writes tests/_failures/<stem>.new.png, .diff.png and
.mask.png. `pytest --update-goldens` rewrites the goldens (look at them before committing).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import assert_matches_golden

from ggl_cli.golden.compare import Tolerance, compare_images

ROOT = Path(__file__).resolve().parents[1]
SCENES = sorted((ROOT / "scenes").glob("*.yaml"))


def _cases() -> list:
    """Each still scene once; each frame an animated scene's ``test.frames`` lists (default
    [0]), named like ``ggl test`` names them (``<stem>.frame_0012``)."""
    out = []
    for path in SCENES:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
        if "animation" not in data and "shots" not in data:
            out.append(pytest.param(path, None, id=path.stem))
        else:
            out.extend(pytest.param(path, k, id=f"{path.stem}.frame{k}")
                       for k in (data.get("test") or {}).get("frames", [0]))
    return out


@pytest.mark.parametrize("scene, frame", _cases())
def test_scene_matches_golden(scene, frame, renderer, request):
    from ggl_cli.golden.check import sequence_frame_name
    result = renderer.render(scene, frame=frame or 0)
    name = scene.stem if frame is None else sequence_frame_name(scene.stem, frame)
    assert_matches_golden(request.config, renderer, scene, result.pixels, name)


def test_golden_rule_catches_a_small_change(renderer, tmp_path):
    """The comparison above can fail: a slightly moved light is caught."""
    src = ROOT / "scenes" / "fig_point_highlight.yaml"
    moved = tmp_path / "moved.yaml"
    moved.write_text(src.read_text().replace("position: [1.2, 1.4, 1.6]", "position: [1.3, 1.4, 1.6]"))
    a = renderer.render(src).pixels
    b = renderer.render(moved).pixels
    assert not np.array_equal(a, b)
    assert not compare_images(b, a, Tolerance()).passed
