"""Fog (CONTRACT.md, "Fog"): every mode against the contract's formula computed here in numpy,
per pixel, from the distance to the camera *position* (not the depth), in linear output; every
shading mode and the ground; the background only with ``sky: true``; bad parameters exit 2."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

W, H = 96, 64
FOV = 60.0
D = 8.0                               # the wall's distance along the view axis
C = (0.8, 0.3, 0.1)                   # the wall's (unshaded or ambient-lit) linear colour
F = (0.2, 0.4, 0.9)                   # the fog colour

MODES = {
    "linear": {"mode": "linear", "start": 7.0, "end": 12.0},
    "exp": {"mode": "exp", "density": 0.11},
    "exp2": {"mode": "exp2", "density": 0.09},
    "power": {"mode": "power", "mul": 0.1, "power": 0.8, "min": 0.3, "max": 0.9},
}


def visibility(fog: dict, d: np.ndarray) -> np.ndarray:
    """The contract's visibility f, written out independently of ggl_cli."""
    mode = fog["mode"]
    if mode == "linear":
        return np.clip((fog["end"] - d) / (fog["end"] - fog["start"]), 0.0, 1.0)
    if mode == "exp":
        return np.exp(-fog["density"] * d)
    if mode == "exp2":
        return np.exp(-((fog["density"] * d) ** 2))
    return 1.0 - np.clip((d * fog["mul"]) ** (2 * fog["power"]), fog["min"], fog["max"])


def pixel_rays() -> np.ndarray:
    """(H, W, 3) view-space directions through the pixel centres (row 0 at the top), z = -1."""
    t = math.tan(math.radians(FOV) / 2)
    x = (2 * (np.arange(W) + 0.5) / W - 1) * t * W / H
    y = (1 - 2 * (np.arange(H) + 0.5) / H) * t
    xx, yy = np.meshgrid(x, y)
    return np.stack([xx, yy, -np.ones_like(xx)], -1)


def expected(fog: dict, d: np.ndarray, color=C) -> np.ndarray:
    f = visibility(fog, d)[..., None]
    lin = f * np.asarray(color) + (1 - f) * np.asarray(F)
    return np.round(np.clip(lin, 0, 1) * 255)


def wall_scene(fog: dict, shading: str) -> dict:
    """A wall facing the camera at distance D (the camera at the origin looking down -Z),
    lit only by an ambient light of 1 so every shading mode shows the colour C."""
    return {
        "ggl": 1,
        "output": {"width": W, "height": H, "samples": 1, "color_space": "linear", "background": [0, 0, 0]},
        "camera": {"position": [0, 0, 0], "target": [0, 0, -1], "fov": FOV},
        "lights": [{"type": "ambient", "color": [1, 1, 1]}],
        "materials": {"wall": {"diffuse": list(C), "ambient": list(C)}},
        "fog": {**fog, "color": list(F)},
        "objects": [{"mesh": "plane", "material": "wall", "shading": shading,
                     "position": [0, 0, -D], "rotation": [90, 0, 0], "scale": [40, 1, 40]}],
    }


@pytest.mark.parametrize("mode", sorted(MODES))
@pytest.mark.parametrize("shading", ["unlit", "blinn", "phong", "blinn_vertex", "phong_vertex"])
def test_fog_matches_the_formula_per_pixel(render_dict, mode, shading):
    px = render_dict(wall_scene(MODES[mode], shading)).astype(np.float64)
    d = D * np.linalg.norm(pixel_rays(), axis=-1)       # distance to the camera position, per pixel
    want = expected(MODES[mode], d)
    assert np.abs(px - want).max() <= 2, f"{mode}/{shading}: off by {np.abs(px - want).max()}"
    # the corners are further than the centre: distance, not depth (which is D everywhere)
    centre, corner = px[H // 2, W // 2], px[0, 0]
    assert np.abs(centre - corner).max() >= 3


def test_distance_not_depth(render_dict):
    """With depth instead of distance every pixel of the wall would be the same colour."""
    fog = MODES["linear"]
    px = render_dict(wall_scene(fog, "unlit")).astype(np.float64)
    flat = expected(fog, np.full((H, W), D))
    assert np.abs(px - flat).max() > 10


def test_no_fog_key_no_change(render_dict):
    scene = wall_scene(MODES["exp"], "unlit")
    del scene["fog"]
    px = render_dict(scene)
    assert (px == np.round(np.asarray(C) * 255)).all()


def test_ground_is_fogged(render_dict):
    """The ground plane (y = 0) seen from above: each pixel's distance along its ray."""
    fog = {"mode": "exp", "density": 0.15}
    h = 2.0
    scene = {
        "ggl": 1,
        "output": {"width": W, "height": H, "samples": 1, "color_space": "linear"},
        "camera": {"position": [0, h, 0], "target": [0, 0, -1e-3], "up": [0, 0, -1], "fov": FOV},
        "lights": [{"type": "ambient", "color": [1, 1, 1]}],
        "materials": {"g": {"diffuse": list(C)}},
        "ground": {"size": 200, "material": "g"},
        "fog": {**fog, "color": list(F)},
    }
    px = render_dict(scene).astype(np.float64)
    # looking straight down: the view axis is -Y, the image's up is -Z
    rays = pixel_rays()
    d = h * np.linalg.norm(rays, axis=-1)               # rays hit y = 0 at view-space depth h
    assert np.abs(px - expected(fog, d)).max() <= 2


@pytest.mark.parametrize("sky", [False, True])
def test_background_fogged_only_with_sky(render_dict, sky):
    fog = {"mode": "linear", "start": 1.0, "end": 30.0, "sky": sky}
    far = 20.0
    bg = (0.9, 0.1, 0.5)
    scene = {"ggl": 1, "output": {"width": 16, "height": 16, "samples": 1, "color_space": "linear",
                                  "background": list(bg)},
             "camera": {"position": [0, 0, 5], "far": far}, "fog": {**fog, "color": list(F)}}
    px = render_dict(scene).astype(np.float64)
    want = expected(fog, np.array(far), bg) if sky else np.round(np.asarray(bg) * 255)
    assert np.abs(px - want).max() <= 1


def test_fog_is_deterministic(render_dict):
    scene = wall_scene(MODES["power"], "blinn")
    assert np.array_equal(render_dict(scene), render_dict(scene))


BAD = {
    "end_before_start": ("fog: {mode: linear, start: 10, end: 5}\n", "fog.end", "greater than start"),
    "end_equals_start": ("fog: {start: 3, end: 3}\n", "fog.end", "greater than start"),
    "power_zero": ("fog: {mode: power, power: 0}\n", "fog.power", "greater than 0"),
    "negative_density": ("fog: {mode: exp, density: -0.1}\n", "fog.density", "greater than or equal to 0"),
    "unknown_mode": ("fog: {mode: fast}\n", "fog.mode", "linear"),
    "min_over_max": ("fog: {mode: power, min: 0.8, max: 0.5}\n", "fog.max", "min"),
    "unknown_key": ("fog: {mode: exp, dens1ty: 0.1}\n", "fog.dens1ty", "density"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_fog_is_exit_2_at_its_line(tmp_path, case):
    text, where, words = BAD[case]
    scene = tmp_path / "bad.yaml"
    scene.write_text("ggl: 1\ncamera: {position: [0, 2, 6]}\n" + text, encoding="utf-8")
    out = tmp_path / "out.png"
    r = subprocess.run([sys.executable, "-m", "ggl_cli", "render", str(scene), "-o", str(out)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr
    first = r.stderr.strip().splitlines()[0]
    assert first.startswith(f"{scene}:3:"), first
    assert where in first and words in first, first
    assert not out.exists()

