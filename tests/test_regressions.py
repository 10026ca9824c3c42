"""Seeded regressions: each small, plausible change to a scene or the renderer must FAIL the
default golden rule, and already its fraction test (a pixel fails above 5/255, a scene
fails above 0.1 % failing pixels), while re-rendering the unchanged base must pass by
equal bytes. (The rule's compactness test, for small strong differences that the fraction
test lets through, has its own real-render cases in ``tests/test_golden_blob.py``.)

Base: 160x120, 4x MSAA, a textured ground (assets/textures/checker.png, mipmaps on), a
sphere and a cube with specular highlights, one point light. Variants: shininess 64 -> 48,
two triangles dropped (through the Python API; also from an OBJ file when the OBJ loader is
wired in), mipmaps off (through the compiled RenderList: the scene schema has no switch),
the light moved by 0.1, MSAA off (4 -> 1 samples), the camera turned by 0.5 degrees.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from ggl_cli.golden.compare import Tolerance, compare_images

ROOT = Path(__file__).resolve().parents[1]
CHECKER = ROOT / "assets" / "textures" / "checker.png"
TEXTURES = importlib.util.find_spec("ggl_cli.assets.images") is not None
OBJ_FILES = importlib.util.find_spec("ggl_cli.assets.registry") is not None
NO_TEXTURES = "texture loading (ggl_cli.assets.images) is not available in this checkout yet"

CAMERA = (0.0, 1.6, 4.2)
TARGET = (0.0, 0.4, 0.0)


def base_scene(**over) -> dict:
    materials = {
        "glossy": {"diffuse": [0.15, 0.3, 0.75], "specular": [1, 1, 1], "shininess": 64},
        "box": {"diffuse": [0.75, 0.35, 0.15], "specular": [0.6, 0.6, 0.6], "shininess": 24},
        "floor": {"diffuse": [0.8, 0.8, 0.8]},
    }
    if TEXTURES:
        materials["floor"]["texture"] = str(CHECKER)
    d = {
        "ggl": 1,
        "output": {"width": 160, "height": 120, "samples": 4, "background": [0.02, 0.02, 0.04]},
        "camera": {"position": list(CAMERA), "target": list(TARGET), "fov": 50},
        "lights": [{"type": "ambient", "color": [0.08, 0.08, 0.1]},
                   {"type": "point", "position": [1.2, 1.8, 1.5], "intensity": 1.4,
                    "attenuation": {"constant": 1.0, "linear": 0.05, "quadratic": 0.02}}],
        "materials": materials,
        "ground": {"size": 12, "material": "floor", "texture_repeat": 6},
        "objects": [
            {"name": "ball", "mesh": "sphere", "material": "glossy", "position": [-0.7, 0.6, 0]},
            {"name": "crate", "mesh": "cube", "material": "box", "position": [0.8, 0.45, 0.2],
             "rotation": [0, 25, 0], "scale": 0.9},
        ],
    }
    for path, value in over.items():
        node = d
        keys = path.split(".")
        for k in keys[:-1]:
            node = node[int(k)] if isinstance(node, list) else node[k]
        last = keys[-1]
        if isinstance(node, list):
            node[int(last)] = value
        else:
            node[last] = value
    return d


def write(tmp_path: Path, name: str, scene: dict) -> Path:
    p = tmp_path / f"{name}.yaml"
    p.write_text(yaml.safe_dump(scene, sort_keys=False), encoding="utf-8")
    return p


@pytest.fixture
def base(renderer, tmp_path):
    """(scene path, golden path, golden pixels) of the base scene, the golden written by
    ``ggl test --update``'s code path."""
    from ggl_cli.golden.compare import load_png
    from ggl_cli.golden.runner import GoldenRunner, TestOptions
    path = write(tmp_path, "base", base_scene())
    goldens = tmp_path / "goldens"
    with GoldenRunner(TestOptions(goldens=goldens, update=True), renderer=renderer) as runner:
        run = runner.run([path])
    assert [r.status for r in run.results] == ["updated"], run.results[0].summary()
    return path, goldens / "base.png", load_png(goldens / "base.png")


def assert_caught(pixels: np.ndarray, golden: np.ndarray, what: str) -> None:
    assert pixels.shape == golden.shape
    cmp = compare_images(pixels, golden, Tolerance())
    assert not cmp.passed, f"{what} was NOT caught by the default rule: {cmp.reason}"
    assert not cmp.fraction_passed, f"{what} was caught only by the blob test: {cmp.reason}"
    assert not cmp.size_mismatch


def render_api(renderer, scene_path: Path, edit=None) -> np.ndarray:
    """Compile the scene, let ``edit`` change the RenderList, execute it."""
    from ggl_cli.compile import compile_frame
    from ggl_cli.pipeline import load_scene
    parsed = load_scene(scene_path)
    rl = compile_frame(parsed, renderer.library)
    for key in rl.textures:
        renderer.library.image(key)
    if edit is not None:
        rl = edit(rl)
    return renderer.executor.execute(rl).pixels


def map_items(rl, fn):
    passes = tuple(dataclasses.replace(p, items=tuple(fn(it) for it in p.items)) for p in rl.passes)
    return dataclasses.replace(rl, passes=passes)


# -- the base passes by hash ----------------------------------------------------------------

def test_rerendered_base_passes_by_equal_bytes(renderer, base, tmp_path):
    from ggl_cli.golden.runner import GoldenRunner, TestOptions
    path, golden, golden_px = base
    for r in (renderer, None):   # the warm renderer, then a fresh one (a new GL context)
        with GoldenRunner(TestOptions(goldens=golden.parent), renderer=r) as runner:
            run = runner.run([path])
        res = run.results[0]
        assert res.status == "pass" and "same bytes" in res.summary(), res.summary()
        assert res.compare is not None and res.compare.identical
        assert run.exit_code == 0
    # the API path renders the same pixels as Renderer.render
    assert np.array_equal(render_api(renderer, path), golden_px)


# -- scene-level variants --------------------------------------------------------------------

def _yawed_camera(degrees: float) -> list[float]:
    a = math.radians(degrees)
    x, z = CAMERA[0] - TARGET[0], CAMERA[2] - TARGET[2]
    return [TARGET[0] + x * math.cos(a) + z * math.sin(a), CAMERA[1],
            TARGET[2] - x * math.sin(a) + z * math.cos(a)]


VARIANTS = {
    "shininess_64_to_48": {"materials.glossy.shininess": 48},
    "light_moved_0.1": {"lights.1.position": [1.2, 1.9, 1.5]},
    "msaa_off": {"output.samples": 1},
    "camera_yaw_0.5deg": {"camera.position": _yawed_camera(0.5)},
}


@pytest.mark.parametrize("name", list(VARIANTS))
def test_scene_variant_is_caught(renderer, base, tmp_path, name):
    from ggl_cli.golden.runner import GoldenRunner, TestOptions
    _, golden, golden_px = base
    variants = tmp_path / "variant"
    variants.mkdir()
    path = write(variants, "base", base_scene(**VARIANTS[name]))   # same stem: same golden
    before = golden.read_bytes()
    with GoldenRunner(TestOptions(goldens=golden.parent), renderer=renderer) as runner:
        run = runner.run([path])
    res = run.results[0]
    assert res.status == "fail", f"{name} was not caught: {res.summary()}"
    assert run.exit_code == 1
    assert_caught(res.actual, golden_px, name)
    assert golden.read_bytes() == before     # never rewritten without --update


# -- renderer-level variants (through the Python API) --------------------------------------

def test_mipmaps_off_is_caught(renderer, base):
    from ggl_cli.renderlist import TextureRef
    if not TEXTURES:
        pytest.skip(NO_TEXTURES)
    path, _, golden_px = base

    def no_mipmaps(rl):
        def fix(item):
            def off(b):
                if not isinstance(b.source, TextureRef):
                    return b
                return dataclasses.replace(b, source=dataclasses.replace(b.source, mipmaps=False))
            return dataclasses.replace(item, textures=tuple(off(b) for b in item.textures))
        edited = map_items(rl, fix)
        assert any(isinstance(b.source, TextureRef) and not b.source.mipmaps
                   for p in edited.passes for it in p.items for b in it.textures)
        return edited

    assert_caught(render_api(renderer, path, no_mipmaps), golden_px, "mipmaps off")


def _front_triangles(mesh, model: np.ndarray, eye, count: int) -> list[int]:
    """Indices of the ``count`` triangles that face the eye most directly."""
    p = mesh.positions.astype(np.float64)
    tri = p[mesh.indices.astype(np.int64)]                        # (T, 3, 3)
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    m = model.astype(np.float64)
    n_world = n @ np.linalg.inv(m[:3, :3])                        # normals by the inverse-transpose
    centre = tri.mean(axis=1) @ m[:3, :3].T + m[:3, 3]
    to_eye = np.asarray(eye, np.float64) - centre
    facing = (n_world * to_eye).sum(axis=1) / (np.linalg.norm(n_world, axis=1)
                                                * np.linalg.norm(to_eye, axis=1))
    return [int(i) for i in np.argsort(-facing)[:count]]


def test_two_triangles_dropped_is_caught(renderer, base):
    """The cube drawn from a copy of its mesh without the two triangles that face the camera."""
    from ggl_cli.assets.meshdata import MeshData, MeshGroup
    from ggl_cli.renderlist import MeshRef
    path, _, golden_px = base
    new_key = "test:crate-minus-two-triangles"

    def drop_two(rl):
        out_items = []

        def fix(item):
            if "crate" not in item.names:
                return item
            mesh = renderer.library.mesh(item.mesh.key)
            gone = _front_triangles(mesh, item.transforms[0], rl.passes[0].camera.eye, 2)
            idx = np.delete(mesh.indices, gone, axis=0)
            assert idx.shape[0] == mesh.triangle_count - 2
            renderer.library._meshes[new_key] = MeshData(
                positions=mesh.positions, normals=mesh.normals, uvs=mesh.uvs, indices=idx,
                colors=mesh.colors, groups=(MeshGroup(None, 0, int(idx.shape[0])),),
                source="cube minus two triangles")
            out_items.append(item)
            return dataclasses.replace(item, mesh=MeshRef(new_key))

        edited = map_items(rl, fix)
        assert out_items, "the crate was not drawn"
        return dataclasses.replace(edited, meshes=tuple(edited.meshes) + (new_key,))

    assert_caught(render_api(renderer, path, drop_two), golden_px, "two triangles dropped")


def _cube_obj(drop: tuple[int, ...] = ()) -> str:
    v = [(-1, -1, -1), (1, -1, -1), (1, 1, -1), (-1, 1, -1),
         (-1, -1, 1), (1, -1, 1), (1, 1, 1), (-1, 1, 1)]
    faces = [(5, 6, 7), (5, 7, 8),        # +z (towards the camera): triangles 0 and 1
             (2, 1, 4), (2, 4, 3), (1, 5, 8), (1, 8, 4),
             (6, 2, 3), (6, 3, 7), (4, 8, 7), (4, 7, 3), (1, 2, 6), (1, 6, 5)]
    lines = [f"v {x * 0.5} {y * 0.5} {z * 0.5}" for x, y, z in v]
    lines += [f"f {a} {b} {c}" for i, (a, b, c) in enumerate(faces) if i not in drop]
    return "\n".join(lines) + "\n"


def test_two_triangles_dropped_from_an_obj_is_caught(renderer, tmp_path):
    if not OBJ_FILES:
        pytest.skip("OBJ meshes in scenes (ggl_cli.assets.registry) are not wired in yet; "
                    "the same regression is covered through the Python API above")
    if importlib.util.find_spec("ggl_cli.assets.obj") is None:
        pytest.skip("the OBJ loader is not available")
    full = tmp_path / "full.obj"
    holed = tmp_path / "holed.obj"
    full.write_text(_cube_obj(), encoding="utf-8")
    holed.write_text(_cube_obj(drop=(0, 1)), encoding="utf-8")

    def with_mesh(mesh: str) -> dict:
        d = base_scene()
        d["objects"][1] = {**d["objects"][1], "mesh": mesh, "rotation": [0, 0, 0]}
        return d

    a = renderer.render(write(tmp_path, "a", with_mesh(str(full)))).pixels
    b = renderer.render(write(tmp_path, "b", with_mesh(str(holed)))).pixels
    again = renderer.render(write(tmp_path, "c", with_mesh(str(full)))).pixels
    assert np.array_equal(a, again)
    assert_caught(b, a, "two OBJ triangles dropped")
