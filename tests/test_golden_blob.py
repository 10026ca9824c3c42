"""The compactness (blob) test of the golden rule, on real renders.

The rule's fraction test (a pixel fails above 5/255, an image above 0.1 % failing
pixels) lets a small, strong difference through: the issue's case was two triangles
dropped from a sphere, a hole of a few dozen pixels with channel differences up to
143/255, under 0.1 % of a 480x360 image. The blob test (pixels differing by more than
32/255, eroded with a 3x3 square; any survivor fails) catches it.

Base scene: 480x360, 4x MSAA, a checker-textured ground, a glossy sphere, a crate and a
small textured cube, the "pebble" (about 11 px across). Each case below is rendered for
real through the session renderer (or ``ggl render`` in a subprocess):

- caught: two triangles dropped from the sphere (through the Python API, like
  ``tests/test_regressions.py`` does for the cube), the pebble missing, the pebble with
  the wrong texture (bricks instead of checker). The fraction test alone passes each of
  them: only the blob test fails them.
- not caught (anti-aliasing noise, nothing to see): the same scene at a lower MSAA
  sample count, a sub-pixel camera shift (0.25 and 0.5 px, moved and turned), and
  llvmpipe with ``LP_NUM_THREADS=1`` against its default thread count.

``docs/golden/make_pictures.py`` renders the same cases, prints their numbers (max diff,
failing and strong pixels, pixels left after the erosion) and draws the docs pictures.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from test_regressions import _front_triangles, map_items, render_api

from ggl_cli.golden.compare import CompareResult, Tolerance, compare_images, load_png

ROOT = Path(__file__).resolve().parents[1]
TEXTURES = ROOT / "assets" / "textures"
W, H = 480, 360
CAMERA = (0.0, 1.4, 4.0)
TARGET = (0.0, 0.45, 0.0)
FOV = 50.0


def blob_scene(*, samples: int = 4, pebble: bool = True, pebble_texture: str = "checker.png",
               camera: tuple[float, float, float] = CAMERA,
               target: tuple[float, float, float] = TARGET) -> dict:
    """The base scene (module docs) with one thing changed."""
    objects = [
        {"name": "ball", "mesh": "sphere", "material": "glossy", "position": [-0.7, 0.6, 0]},
        {"name": "crate", "mesh": "cube", "material": "box", "position": [0.8, 0.45, 0.2],
         "rotation": [0, 25, 0], "scale": 0.9},
    ]
    if pebble:
        objects.append({"name": "pebble", "mesh": "cube", "material": "pebble",
                        "position": [0.1, 0.08, 1.2], "rotation": [0, 30, 0], "scale": 0.06})
    return {
        "ggl": 1,
        "output": {"width": W, "height": H, "samples": samples, "background": [0.02, 0.02, 0.04]},
        "camera": {"position": list(camera), "target": list(target), "fov": FOV},
        "lights": [{"type": "ambient", "color": [0.08, 0.08, 0.1]},
                   {"type": "point", "position": [1.2, 1.8, 1.5], "intensity": 1.4,
                    "attenuation": {"constant": 1.0, "linear": 0.05, "quadratic": 0.02}}],
        "materials": {
            "glossy": {"diffuse": [0.15, 0.3, 0.75], "specular": [1, 1, 1], "shininess": 64},
            "box": {"diffuse": [0.75, 0.35, 0.15], "specular": [0.6, 0.6, 0.6], "shininess": 24},
            "pebble": {"diffuse": [1, 1, 1], "texture": str(TEXTURES / pebble_texture)},
            "floor": {"diffuse": [0.8, 0.8, 0.8], "texture": str(TEXTURES / "checker.png")},
        },
        "ground": {"size": 12, "material": "floor", "texture_repeat": 6},
        "objects": objects,
    }


def write_scene(folder: Path, name: str, scene: dict) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(scene, sort_keys=False), encoding="utf-8")
    return path


def render(renderer, folder: Path, name: str, scene: dict) -> np.ndarray:
    return renderer.render(write_scene(folder, name, scene)).pixels


def pixel_size() -> float:
    """World units one pixel spans at the camera's target."""
    distance = math.dist(CAMERA, TARGET)
    return 2 * distance * math.tan(math.radians(FOV / 2)) / H


def shifted_camera(pixels: float) -> dict:
    """The camera and its target moved sideways by ``pixels`` (at the target's distance)."""
    dx = pixels * pixel_size()
    return {"camera": (CAMERA[0] + dx, CAMERA[1], CAMERA[2]),
            "target": (TARGET[0] + dx, TARGET[1], TARGET[2])}


def turned_camera(pixels: float) -> dict:
    """The camera turned about the vertical (its target moved) by ``pixels``."""
    a = math.radians(pixels * FOV / H)
    x, z = TARGET[0] - CAMERA[0], TARGET[2] - CAMERA[2]
    return {"target": (CAMERA[0] + x * math.cos(a) + z * math.sin(a), TARGET[1],
                       CAMERA[2] - x * math.sin(a) + z * math.cos(a))}


def drop_sphere_triangles(renderer, count: int = 2):
    """A RenderList edit: the sphere drawn without the ``count`` triangles that face the
    camera most directly (a copy of its mesh, registered under a new key)."""
    from ggl_cli.assets.meshdata import MeshData, MeshGroup
    from ggl_cli.renderlist import MeshRef
    key = f"test:ball-minus-{count}-triangles"

    def edit(rl):
        def fix(item):
            if "ball" not in item.names:
                return item
            mesh = renderer.library.mesh(item.mesh.key)
            gone = _front_triangles(mesh, item.transforms[0], rl.passes[0].camera.eye, count)
            idx = np.delete(mesh.indices, gone, axis=0)
            assert idx.shape[0] == mesh.triangle_count - count
            renderer.library._meshes[key] = MeshData(
                positions=mesh.positions, normals=mesh.normals, uvs=mesh.uvs, indices=idx,
                colors=mesh.colors, groups=(MeshGroup(None, 0, int(idx.shape[0])),),
                source=f"sphere minus {count} triangles")
            return dataclasses.replace(item, mesh=MeshRef(key))

        edited = map_items(rl, fix)
        return dataclasses.replace(edited, meshes=tuple(edited.meshes) + (key,))
    return edit


@pytest.fixture(scope="module")
def golden(renderer, tmp_path_factory) -> tuple[Path, np.ndarray]:
    """(scene folder, pixels) of the base scene."""
    folder = tmp_path_factory.mktemp("blob")
    return folder, render(renderer, folder, "base", blob_scene())


def assert_only_the_blob_test_catches(c: CompareResult, what: str) -> None:
    assert c.fraction_passed, f"{what}: the fraction test alone already fails it: {c.reason}"
    assert not c.passed and not c.blob_passed, f"{what} was NOT caught: {c.reason}"
    assert "a compact blob differs" in c.reason
    assert c.failed_fraction < 0.001 and c.max_channel_diff > 64


def assert_not_a_blob(c: CompareResult, what: str) -> None:
    assert c.blob_passed, f"{what}: anti-aliasing noise tripped the blob test: {c.reason}"
    assert c.blob_pixels == 0 and c.blob_boxes() == []


# -- caught -------------------------------------------------------------------------------

def test_two_triangles_dropped_from_a_sphere_is_caught(renderer, golden):
    folder, gold = golden
    path = folder / "base.yaml"
    assert np.array_equal(render_api(renderer, path), gold)        # the API path is the same
    holed = render_api(renderer, path, drop_sphere_triangles(renderer))
    c = compare_images(holed, gold)
    assert_only_the_blob_test_catches(c, "a hole of two triangles")
    assert c.failed_pixels < 100                                   # a few dozen pixels
    (x, y, w, h), = c.blob_boxes()                                 # one blob, on the sphere
    assert 120 < x < 240 and 110 < y < 230 and w * h < 100
    # it takes the erosion to tell the hole from noise: off, the rule lets it pass
    assert compare_images(holed, gold, Tolerance(blob_erode=0)).passed


def test_a_missing_small_object_is_caught(renderer, golden):
    folder, gold = golden
    c = compare_images(render(renderer, folder, "no_pebble", blob_scene(pebble=False)), gold)
    assert_only_the_blob_test_catches(c, "the missing pebble")
    assert c.blob_pixels >= 20


def test_a_wrong_texture_on_a_small_object_is_caught(renderer, golden):
    folder, gold = golden
    c = compare_images(render(renderer, folder, "bricks", blob_scene(pebble_texture="bricks.png")),
                       gold)
    assert_only_the_blob_test_catches(c, "the pebble with bricks instead of checker")
    assert c.blob_pixels >= 20


# -- not caught: anti-aliasing noise ------------------------------------------------------

def test_fewer_msaa_samples_is_not_a_blob(renderer, golden):
    """Ideally 4x against 8x; llvmpipe caps samples at 4 (``gpu_info().max_samples``), so
    there the same scene at 2x and 1x is compared with the 4x golden instead."""
    folder, gold = golden
    top = renderer.gpu_info().max_samples
    if top >= 8:
        folder, gold = folder, render(renderer, folder, "msaa8", blob_scene(samples=8))
        lower = (4,)
    else:
        lower = (2, 1)
    for samples in lower:
        c = compare_images(render(renderer, folder, f"msaa{samples}", blob_scene(samples=samples)),
                           gold)
        assert_not_a_blob(c, f"MSAA {samples}x against {max(top, 4)}x")
        # there is strong noise along the edges, and the erosion is what removes it
        assert c.strong_pixels > 100
        assert not compare_images(c.actual, gold, Tolerance(blob_erode=1)).blob_passed


@pytest.mark.parametrize("move", ["shift 0.25 px", "shift 0.5 px", "turn 0.25 px", "turn 0.5 px"])
def test_a_sub_pixel_camera_move_is_not_a_blob(renderer, golden, move):
    folder, gold = golden
    kind, amount, _ = move.split()
    camera = (shifted_camera if kind == "shift" else turned_camera)(float(amount))
    c = compare_images(render(renderer, folder, "moved", blob_scene(**camera)), gold)
    assert not c.identical and c.strong_pixels > 0
    assert_not_a_blob(c, f"camera {move}")


@pytest.mark.slow
def test_llvmpipe_thread_counts_are_not_a_blob(golden, tmp_path):
    """``LP_NUM_THREADS=1`` against llvmpipe's default, each in its own ``ggl render``."""
    folder, gold = golden
    outs = {}
    for threads in ("1", None):
        env = {k: v for k, v in os.environ.items() if k != "LP_NUM_THREADS"}
        if threads is not None:
            env["LP_NUM_THREADS"] = threads
        out = tmp_path / f"threads_{threads or 'default'}.png"
        proc = subprocess.run([sys.executable, "-m", "ggl_cli.cli.main", "render",
                               str(folder / "base.yaml"), "-o", str(out)],
                              env=env, capture_output=True, text=True, timeout=120)
        assert proc.returncode == 0, proc.stderr
        outs[threads] = load_png(out)
    c = compare_images(outs["1"], outs[None])
    assert c.passed and c.blob_passed, c.reason
    assert compare_images(outs[None], gold).passed     # and both match the in-process render


# -- the knobs: scene test: block, ggl test and ggl diff flags, the pytest plugin ------------

def test_scene_block_and_cli_flags_set_the_blob_test(renderer, golden, tmp_path, monkeypatch):
    from typer.testing import CliRunner

    from ggl_cli.cli.main import app
    monkeypatch.delenv("GITHUB_STEP_SUMMARY", raising=False)
    monkeypatch.chdir(tmp_path)
    scenes, goldens = tmp_path / "scenes", tmp_path / "goldens"
    write_scene(scenes, "pebble", blob_scene())

    def ggl(*args):
        return CliRunner().invoke(app, [str(a) for a in args])

    assert ggl("test", scenes, "--goldens", goldens, "--update", "--no-report").exit_code == 0
    write_scene(scenes, "pebble", blob_scene(pebble=False))       # the pebble goes missing
    base = ("test", scenes, "--goldens", goldens)
    res = ggl(*base, "--report", tmp_path / "rep", "--junit", tmp_path / "j.xml")
    assert res.exit_code == 1 and "a compact blob differs" in res.stdout, res.stdout
    doc = json.loads((tmp_path / "rep" / "results.json").read_text("utf-8"))
    m = doc["scenes"][0]["metrics"]
    assert (m["fraction_passed"], m["blob_passed"]) == (True, False) and m["blob_pixels"] > 0
    assert doc["scenes"][0]["paths"]["report_blob"] == "images/pebble.blob.png"
    assert "blob_pixels: " in (tmp_path / "j.xml").read_text("utf-8")
    # CLI flags turn it off or loosen it
    assert ggl(*base, "--no-report", "--blob-erode", "0").exit_code == 0
    assert ggl(*base, "--no-report", "--blob-threshold", "0").exit_code == 0
    assert ggl(*base, "--no-report", "--blob-threshold", "250").exit_code == 0
    assert ggl(*base, "--no-report", "--blob-erode", "65").exit_code == 2
    # so does the scene's test: block, and a flag beats the block
    write_scene(scenes, "pebble", {**blob_scene(pebble=False), "test": {"blob_erode": 0}})
    assert ggl(*base, "--no-report").exit_code == 0
    assert ggl(*base, "--no-report", "--blob-erode", "3").exit_code == 1
    write_scene(scenes, "pebble", {**blob_scene(pebble=False),
                                   "test": {"blob_threshold": 200, "blob_erode": 3}})
    assert ggl(*base, "--no-report").exit_code == 0
    write_scene(scenes, "pebble", {**blob_scene(pebble=False), "test": {"blob_erode": 65}})
    res = ggl(*base, "--no-report")
    assert res.exit_code == 2 and "test.blob_erode" in res.stdout + str(res.stderr or ""), res.stdout


def test_tolerance_for_takes_each_field_from_flag_block_or_default():
    from ggl_cli.golden.runner import tolerance_for
    from ggl_cli.schema.models import TestSettings
    assert tolerance_for(None) == Tolerance(5, 0.001, 32, 3)
    block = TestSettings(blob_threshold=48)
    assert tolerance_for(block) == Tolerance(5, 0.001, 48, 3)
    assert tolerance_for(block, blob_erode=5) == Tolerance(5, 0.001, 48, 5)
    assert tolerance_for(block, blob_threshold=0) == Tolerance(5, 0.001, 0, 3)
    assert tolerance_for(TestSettings(pixel_threshold=9), 2, 0.5, 7, 1) == Tolerance(2, 0.5, 7, 1)


def test_pytest_plugin_fixture_uses_the_blob_test(renderer, golden, tmp_path):
    """``ggl_scene_golden``: the scene's test: block, else the default rule with the blob
    test; a ``tolerance=`` argument wins."""
    from ggl_cli.golden.pytest_plugin import GoldenChecker, SceneGoldenChecker
    checker = GoldenChecker(tmp_path / "goldens", tmp_path / "_failures", update=True)
    fixture = SceneGoldenChecker(checker, lambda: renderer, tmp_path, "test_pebble")
    fixture(blob_scene(), name="pebble")                       # writes the golden
    checker.update = False
    with pytest.raises(pytest.fail.Exception, match="a compact blob differs"):
        fixture(blob_scene(pebble=False), name="pebble")
    assert (tmp_path / "_failures" / "pebble.blob.png").is_file()
    assert fixture(blob_scene(pebble=False), name="pebble",
                   tolerance=Tolerance(blob_erode=0)).compare.passed
    loose = {**blob_scene(pebble=False), "test": {"blob_threshold": 0}}
    assert fixture(loose, name="pebble").compare.blob_passed
