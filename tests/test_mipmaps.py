"""CPU mipmap chains: GL level sizes, averaging in linear light, agreement with the GPU."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ggl_cli.gpu.mipmaps import mip_chain


@pytest.mark.parametrize("shape", [(256, 256), (125, 124), (1, 7), (5, 1), (3, 3), (640, 10)])
def test_level_sizes_follow_gl(shape):
    img = np.zeros((*shape, 4), np.uint8)
    levels = mip_chain(img, srgb=True)
    h, w = shape
    want = []
    while h > 1 or w > 1:
        h, w = max(1, h // 2), max(1, w // 2)
        want.append((h, w))
    assert [lv.shape[:2] for lv in levels] == want
    assert len(levels) == math.floor(math.log2(max(shape)))


def test_srgb_levels_average_in_linear_light():
    checker = np.zeros((2, 2, 4), np.uint8)
    checker[0, 0] = checker[1, 1] = 255
    checker[..., 3] = 255
    (one,) = mip_chain(checker, srgb=True)
    # mean linear 0.5 -> sRGB 0.7354 -> 188; a naive average of the bytes would give 128
    assert tuple(one[0, 0]) == (188, 188, 188, 255)
    (raw,) = mip_chain(checker, srgb=False)
    assert tuple(raw[0, 0]) == (128, 128, 128, 255)


def test_constant_image_stays_constant():
    img = np.full((37, 20, 4), (10, 100, 200, 77), np.uint8)
    for lv in mip_chain(img, srgb=True):
        assert (lv == (10, 100, 200, 77)).all()


def test_cpu_mipmaps_render_like_the_gpus(tmp_path, monkeypatch):
    """A textured ground seen at a grazing angle (deep mip levels): CPU-built levels against
    glGenerateMipmap's, same pixels within the golden tolerance."""
    from pathlib import Path

    import yaml

    from ggl_cli.golden.compare import Tolerance, compare_images
    from ggl_cli.gpu import mipmaps
    from ggl_cli.pipeline import Renderer
    root = Path(__file__).resolve().parents[1]
    scene = {"ggl": 1, "output": {"width": 160, "height": 120, "samples": 1},
             "camera": {"position": [0, 0.6, 6], "target": [0, 0, -10]},
             "lights": [{"type": "ambient", "color": [1, 1, 1]}],
             "materials": {"m": {"diffuse": [1, 1, 1], "texture": str(root / "assets/textures/checker.png")}},
             "ground": {"size": 60, "material": "m", "texture_repeat": 30}}
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(scene))
    with Renderer() as r:
        cpu = r.render(path).pixels
    monkeypatch.setattr(mipmaps, "upload_mipmaps", lambda *a, **k: False)
    with Renderer() as r:
        gpu = r.render(path).pixels
    cmp = compare_images(cpu, gpu, Tolerance())
    assert cmp.passed, (cmp.failed_pixels, cmp.max_channel_diff)
