"""The environment (CONTRACT.md "Physically based shading"): its diffuse term on blinn/phong
surfaces against E(N) computed in numpy, HDR skyboxes (linear, not sRGB-decoded), the
background, how prefiltered environments are cached (memory, GPU, disk), MTL PBR keys, and bad
input (exit 2 at file:line, nothing written)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from contract_pbr import pbr_direct
from PIL import Image

from ggl_cli.assets.hdr import write_hdr
from ggl_cli.errors import GglError
from ggl_cli.pipeline import Renderer

W, H = 64, 48


def two_tone(path: Path, top: float, bottom: float, width: int = 64) -> Path:
    """An equirect of radiance ``top`` above the horizon and ``bottom`` below."""
    img = np.empty((width // 2, width, 3), np.float32)
    img[: width // 4] = top
    img[width // 4:] = bottom
    write_hdr(path, img)
    return path


def flat_scene(env: dict, shading: str = "blinn", normal_up: bool = True, mat: dict | None = None) -> dict:
    """A plane filling the view, facing +Y (seen from above) or +Z (seen from the front)."""
    cam = ({"type": "orthographic", "position": [0, 5, 0], "up": [0, 0, -1], "ortho_height": 1}
           if normal_up else {"type": "orthographic", "position": [0, 0, 5], "ortho_height": 1})
    rot = [0, 0, 0] if normal_up else [90, 0, 0]
    return {"ggl": 1, "output": {"width": W, "height": H, "samples": 1, "color_space": "linear"},
            "camera": cam, "environment": env,
            "materials": {"m": mat or {"diffuse": [0.6, 0.5, 0.4]}},
            "objects": [{"mesh": "plane", "material": "m", "shading": shading, "scale": 10, "rotation": rot}]}


@pytest.mark.parametrize("shading", ["blinn", "phong", "blinn_vertex", "phong_vertex"])
def test_blinn_gets_md_times_e_of_n(render_dict, tmp_path, shading):
    """E(N) of a sky of radiance 0.8 over a ground of 0.2: 0.8 straight up (the whole upper
    hemisphere), (0.8 + 0.2) / 2 for a wall (half of each); Md * E(N), times 2 for intensity 2."""
    env = {"source": str(two_tone(tmp_path / "sky.hdr", 0.8, 0.2)), "intensity": 2.0}
    md = np.array([0.6, 0.5, 0.4])
    up = render_dict(flat_scene(env, shading, True))
    wall = render_dict(flat_scene(env, shading, False))
    assert np.abs(up[H // 2, W // 2] - np.round(np.clip(md * 0.8 * 2, 0, 1) * 255)).max() <= 2
    assert np.abs(wall[H // 2, W // 2] - np.round(md * 0.5 * 2 * 255)).max() <= 2


def test_pbr_under_a_uniform_environment_equals_an_ambient_light(render_dict, tmp_path):
    """An ambient light of colour A is exactly a constant environment of radiance A."""
    mat = {"base_color": [0.7, 0.4, 0.2], "metallic": 0.3, "roughness": 0.6}
    path = tmp_path / "c.hdr"
    write_hdr(path, np.full((16, 32, 3), 0.375, np.float32))
    env = render_dict(flat_scene({"source": str(path)}, "pbr", False, mat))
    scene = flat_scene({"source": str(path)}, "pbr", False, mat)
    del scene["environment"]
    scene["lights"] = [{"type": "ambient", "color": [0.375] * 3}]
    amb = render_dict(scene)
    assert np.abs(env.astype(int) - amb.astype(int)).max() <= 1
    want = np.round(pbr_direct(np.zeros(3), np.array([0, 0, 1.0]), [0, 0, 5], scene["lights"], mat) * 255)
    assert np.abs(amb[H // 2, W // 2] - want).max() <= 2


def test_hdr_skybox_is_linear_and_background_scales(render_dict, tmp_path):
    """An HDR equirect skybox shows its radiance as it is (not sRGB-decoded); an environment
    image drawn as the background shows radiance times intensity."""
    path = tmp_path / "sky.hdr"
    write_hdr(path, np.full((16, 32, 3), 0.25, np.float32))
    base = {"ggl": 1, "output": {"width": 16, "height": 12, "samples": 1, "color_space": "linear"},
            "camera": {"position": [0, 0, 0], "target": [0, 0, -1]}}
    sky = render_dict({**base, "skybox": {"equirect": str(path)}})
    assert np.all(sky == 64)
    bg = render_dict({**base, "environment": {"source": str(path), "background": True, "intensity": 2}})
    assert np.all(bg == 128)
    hidden = render_dict({**base, "environment": {"source": str(path)}})
    assert np.all(hidden == 0)                                # background: false: output.background


def test_environment_from_the_skybox(render_dict, tmp_path):
    """source: skybox lights with the sky's own images (8-bit faces decoded from sRGB)."""
    faces = {}
    for f in ("px", "nx", "py", "ny", "pz", "nz"):
        Image.fromarray(np.full((8, 8, 3), 188, np.uint8)).save(tmp_path / f"{f}.png")
        faces[f] = f"{f}.png"
    linear = ((188 / 255 + 0.055) / 1.055) ** 2.4
    scene = flat_scene({"source": "skybox"}, "blinn", False)
    scene["skybox"] = {"faces": faces}
    img = render_dict(scene)
    assert np.abs(img[H // 2, W // 2] - np.round(np.array([0.6, 0.5, 0.4]) * linear * 255)).max() <= 2


def test_prefiltered_environment_is_cached(tmp_path):
    """Memory, GPU and disk: the first render prefilters on the GPU and stores the result; the
    same renderer reuses its textures; a new renderer (a new process) reads the disk cache and
    draws the same bytes; another version of the image is prefiltered again."""
    path = two_tone(tmp_path / "sky.hdr", 1.0, 0.1, width=256)
    scene = tmp_path / "s.yaml"
    scene.write_text(yaml.safe_dump(flat_scene({"source": str(path)}, "pbr", False,
                                               {"base_color": [0.9, 0.9, 0.9], "metallic": 1, "roughness": 0.3})))
    cache = tmp_path / "cache"
    import os
    old = os.environ.get("XDG_CACHE_HOME")
    os.environ["XDG_CACHE_HOME"] = str(cache)
    try:
        with Renderer() as r:
            a = r.render(scene).pixels
            stats = dict(r.executor.environment_stats)
            assert stats["prefiltered"] == 1 and stats["disk_hits"] == 0
            b = r.render(scene)
            assert r.executor.environment_stats["prefiltered"] == 1
            assert b.stats.uploads["textures"] == 0                   # resident on the GPU
        entries = list(cache.rglob("*.gglenv"))
        assert len(entries) == 2                                      # the environment and the LUT
        with Renderer() as r:
            c = r.render(scene).pixels
            assert r.executor.environment_stats["prefiltered"] == 0
            assert r.executor.environment_stats["disk_hits"] == 1
            assert r.library.stats.image_loads == 0                   # the HDR is not even decoded
        assert np.array_equal(a, c)
        two_tone(path, 0.5, 0.1, width=256)                            # edited: a new version
        os.utime(path, ns=(1, 1))
        with Renderer() as r:
            r.render(scene)
            assert r.executor.environment_stats["prefiltered"] == 1
        from ggl_cli.assets.diskcache import cache_info
        assert cache_info(cache / "ggl" / "meshes")["entries"] >= 3    # ggl cache info counts them
    finally:
        if old is None:
            os.environ.pop("XDG_CACHE_HOME", None)
        else:
            os.environ["XDG_CACHE_HOME"] = old


@pytest.mark.parametrize("form", ["cross", "equirect_hdr"])
def test_skybox_levels_are_cached_on_disk(tmp_path, monkeypatch, form):
    """A sky's decoded, filtered texture levels go to the disk cache: a fresh renderer (a new
    process) neither decodes nor filters its images, and draws the same bytes; ggl check still
    decodes them."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    if form == "cross":
        rng = np.random.default_rng(3)
        Image.fromarray(rng.integers(0, 255, (96, 128, 3), dtype=np.uint8)).save(tmp_path / "sky.png")
        sky = {"cross": "sky.png"}
    else:
        write_hdr(tmp_path / "sky.hdr", np.random.default_rng(4).uniform(0, 3, (32, 64, 3)).astype(np.float32))
        sky = {"equirect": "sky.hdr"}
    scene = tmp_path / "s.yaml"
    scene.write_text(yaml.safe_dump({"ggl": 1, "output": {"width": 48, "height": 32},
                                     "camera": {"position": [0, 0, 0], "target": [0.3, 0.2, -1]}, "skybox": sky}))
    with Renderer() as r:
        a = r.render(scene).pixels
        assert r.library.stats.image_loads == 1
    assert len(list((tmp_path / "cache").rglob("*.gglenv"))) == 1
    with Renderer() as r:
        b = r.render(scene).pixels
        assert r.library.stats.image_loads == 0
    assert np.array_equal(a, b)
    from ggl_cli.pipeline import check_scene
    check_scene(scene)                                       # decodes (no error: the file is fine)


def test_damaged_disk_entry_is_rebuilt(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    path = two_tone(tmp_path / "sky.hdr", 1.0, 0.1)
    scene = tmp_path / "s.yaml"
    scene.write_text(yaml.safe_dump(flat_scene({"source": str(path)}, "pbr", False)))
    with Renderer() as r:
        a = r.render(scene).pixels
    for entry in (tmp_path / "cache").rglob("*.gglenv"):
        entry.write_bytes(entry.read_bytes()[:200])
    with Renderer() as r:
        b = r.render(scene).pixels
        assert r.executor.environment_stats["prefiltered"] == 1
    assert np.array_equal(a, b)


def test_mtl_pbr_keys(render_dict, tmp_path):
    """Pr, Pm and Kd of an MTL drive a pbr surface as roughness, metallic and base colour."""
    (tmp_path / "quad.obj").write_text("mtllib quad.mtl\nv -5 0 -5\nv 5 0 -5\nv 5 0 5\nv -5 0 5\nvn 0 1 0\n"
                                       "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl gold\nf 4/1/1 3/2/1 2/3/1 1/4/1\n")
    (tmp_path / "quad.mtl").write_text("newmtl gold\nKd 0.9 0.6 0.2\nPr 0.4\nPm 1\n")
    lights = [{"type": "point", "position": [0.3, 0.6, 0.2]}]
    eye = [0, 3, 0.01]
    scene = {"ggl": 1, "output": {"width": W, "height": H, "samples": 1, "color_space": "linear"},
             "camera": {"type": "orthographic", "position": eye, "ortho_height": 2}, "lights": lights,
             "objects": [{"mesh": str(tmp_path / "quad.obj"), "shading": "pbr"}]}
    img = render_dict(scene)
    mat = {"base_color": [0.9, 0.6, 0.2], "roughness": 0.4, "metallic": 1.0}
    # the pixel at the image centre sees the point (0, 0, 0.01)... orthographic: straight down
    P = np.array([0.0, 0.0, 0.0])
    want = np.round(np.clip(pbr_direct(P, np.array([0, 1.0, 0]), [0, 3, 0], lights, mat, ambient=False), 0, 1) * 255)
    got = (img[H // 2 - 1, W // 2 - 1].astype(int) + img[H // 2, W // 2].astype(int)) / 2
    assert np.abs(got - want).max() <= 6


def test_mtl_pbr_key_out_of_range(tmp_path):
    from ggl_cli.assets.mtl import parse_mtl
    from ggl_cli.errors import AssetError, Warnings
    with pytest.raises(AssetError, match=r"m\.mtl:2.*Pr: 2 is outside 0\.\.1"):
        parse_mtl(tmp_path / "m.mtl", b"newmtl a\nPr 2\n", Warnings())
    mats = parse_mtl(tmp_path / "m.mtl", b"newmtl a\nPr 0.25\nPm 0.5\nnorm n.png\n", Warnings())
    assert mats["a"].roughness == 0.25 and mats["a"].metallic == 0.5


# ------------------------------------------------------------------ bad input

SCENE = """ggl: 1
output: {{width: 16, height: 12, samples: 1}}
camera: {{position: [0, 0, 3]}}
environment: {{source: {source}}}
materials:
  m: {{{material}}}
objects:
  - {{mesh: sphere, material: m, shading: pbr}}
"""


def _hdr_header(w: int, h: int) -> bytes:
    return f"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {h} +X {w}\n".encode()


def _exr_with(path: Path, value: float) -> None:
    import OpenEXR
    px = np.full((8, 16), value, np.float32)
    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                 {"R": px.copy(), "G": px.copy(), "B": px.copy()}).write(str(path))


BAD = {
    "truncated hdr": (lambda p: p.write_bytes(_hdr_header(64, 32) + b"\x02\x02\x00\x40" + b"\x01" * 10),
                      "sky.hdr", "", r"environment\.source: .*sky\.hdr.*(truncated|scanline)"),
    "unreadable hdr": (lambda p: p.write_bytes(b"not an image at all"), "sky.hdr", "", r"environment\.source"),
    "1x1 hdr": (lambda p: write_hdr(p, np.ones((1, 1, 3), np.float32)), "sky.hdr", "",
                r"environment\.source: .*(too small|2:1|1x1)"),
    "huge header": (lambda p: p.write_bytes(_hdr_header(100000, 50000)), "sky.hdr", "", r"100000x50000.*too large"),
    "nan exr": (lambda p: _exr_with(p, float("nan")), "sky.exr", "", r"environment\.source: .*NaN"),
    "negative exr": (lambda p: _exr_with(p, -1.0), "sky.exr", "", r"environment\.source: .*negative"),
    "truncated exr": (lambda p: (_exr_with(p, 1.0), p.write_bytes(p.read_bytes()[:300])), "sky.exr", "",
                      r"environment\.source"),
    "roughness 2": (None, "", "roughness: 2", r":6:\d+: materials\.m\.roughness: .*less than or equal to 1"),
    "metallic -1": (None, "", "metallic: -1", r":6:\d+: materials\.m\.metallic: .*greater than or equal to 0"),
    "normal map not an image": (lambda p: p.write_text("hello"), "", "normal_texture: n.png",
                                r":6:\d+: materials\.m\.normal_texture: .*n\.png"),
    "missing environment": (None, "nothere.hdr", "", r":4:\d+: environment\.source: environment file not found"),
    "skybox without sky": (None, "skybox", "", r":4:\d+: environment\.source: .*needs a skybox"),
    "text file as environment": (None, "scene.yaml", "", r":4:\d+: environment\.source: unsupported environment"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_is_a_scene_error(tmp_path, case):
    make, name, material, pattern = BAD[case]
    if make is not None:
        make(tmp_path / (name or "n.png"))
    source = name or "studio.hdr"
    if not name:
        write_hdr(tmp_path / "studio.hdr", np.ones((8, 16, 3), np.float32))
    scene = tmp_path / "scene.yaml"
    scene.write_text(SCENE.format(source=source, material=material), encoding="utf-8")
    with Renderer() as r, pytest.raises(GglError) as info:
        r.render(scene)
    message = info.value.format()
    assert "\n" not in message.strip() or message.count("scene.yaml") >= 1
    import re
    assert re.search(pattern, message), message


@pytest.mark.slow
def test_bad_input_through_the_cli(tmp_path):
    """Exit 2, one line naming the file and line, no traceback, nothing written."""
    (tmp_path / "sky.hdr").write_bytes(_hdr_header(100000, 50000))
    scene = tmp_path / "scene.yaml"
    scene.write_text(SCENE.format(source="sky.hdr", material=""), encoding="utf-8")
    out = tmp_path / "out.png"
    proc = subprocess.run([sys.executable, "-m", "ggl_cli.cli.main", "render", str(scene), "-o", str(out)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr and f"{scene}:4:" in proc.stderr and "too large" in proc.stderr
    assert not out.exists() and not list(tmp_path.glob("*.tmp"))


def _irradiance_of(img: np.ndarray, n: np.ndarray) -> np.ndarray:
    """E(N): the cosine-weighted mean radiance of an equirect about N, summed over its texels
    with their solid angles (the contract's equirect mapping), independently of ggl."""
    h, w = img.shape[:2]
    lat = (0.5 - (np.arange(h) + 0.5) / h) * np.pi
    lon = ((np.arange(w) + 0.5) / w - 0.5) * 2 * np.pi
    LON, LAT = np.meshgrid(lon, lat)
    d = np.stack([np.cos(LAT) * np.sin(LON), np.sin(LAT), -np.cos(LAT) * np.cos(LON)], -1)
    omega = np.cos(LAT) * (np.pi / h) * (2 * np.pi / w)
    wgt = np.maximum(d @ n, 0) * omega
    return (img * wgt[..., None]).sum((0, 1)) / wgt.sum()


@pytest.mark.parametrize("name", ["venice_sunset_1k.hdr", "studio_small_03_1k.hdr"])
def test_real_hdr_irradiance(render_dict, name):
    """A Poly Haven HDR (shared assets, read in place) lights white blinn walls facing +Y, +X
    and -Z with E(N) as integrated here from the image, within 3 %."""
    from conftest import shared_assets

    from ggl_cli.assets.hdr import load_hdr
    path = shared_assets() / "hdr-polyhaven" / name
    img = load_hdr(path).pixels.astype(np.float64)
    for normal, rotation, cam in (((0, 1, 0), [0, 0, 0], {"position": [0, 5, 0], "up": [0, 0, -1]}),
                                  ((1, 0, 0), [0, 0, -90], {"position": [5, 0, 0]}),
                                  ((0, 0, -1), [-90, 0, 0], {"position": [0, 0, -5]})):
        e = _irradiance_of(img, np.array(normal, float))
        scale = 0.7 / e.max()
        scene = {"ggl": 1, "output": {"width": 8, "height": 8, "samples": 1, "color_space": "linear"},
                 "camera": {"type": "orthographic", "ortho_height": 1, "target": [0, 0, 0], **cam},
                 "environment": {"source": str(path), "intensity": float(scale)},
                 "materials": {"white": {"diffuse": [1, 1, 1]}},
                 "objects": [{"mesh": "plane", "material": "white", "scale": 10, "rotation": rotation}]}
        got = render_dict(scene)[4, 4] / 255.0
        want = e * scale
        assert np.abs(got - want).max() <= 0.03 * 0.7 + 1 / 255, f"{name} N={normal}: {got} vs {want}"
