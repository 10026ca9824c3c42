"""Pixels of small linear-colour-space scenes against the contract's lighting formulas,
evaluated independently in numpy (no ggl code is used to compute the expectations)."""

from __future__ import annotations

import numpy as np
import pytest
from contract_lighting import contract_lighting

W, H = 64, 48
ORTHO_H = 6.0
EYE = np.array([0.0, 10.0, 0.0])
TOL = 2  # out of 255: float rounding differences between GPU and numpy


def ground_scene(lights, material, shading="blinn", eye=EYE):
    return {
        "ggl": 1,
        "output": {"width": W, "height": H, "samples": 1, "color_space": "linear"},
        "camera": {"type": "orthographic", "position": [float(c) for c in eye], "target": [0, 0, 0],
                   "up": [0, 0, -1], "ortho_height": ORTHO_H},
        "lights": lights,
        "materials": {"m": material},
        "ground": {"size": 40, "material": "m", "shading": shading},
    }


def pixel_world_positions() -> np.ndarray:
    """World position (y = 0) seen at each pixel centre of the top-down orthographic camera."""
    width = ORTHO_H * W / H
    j = (np.arange(W) + 0.5) / W
    i = (np.arange(H) + 0.5) / H
    x = -width / 2 + j * width                 # image right = +X
    z = -ORTHO_H / 2 + i * ORTHO_H             # image top = -Z (up vector is -Z)
    X, Z = np.meshgrid(x, z)
    return np.stack([X, np.zeros_like(X), Z], -1)


def expected(lights, mat, specular_model="blinn", eye=EYE) -> np.ndarray:
    total = contract_lighting(pixel_world_positions(), np.array([0.0, 1.0, 0.0]), eye, lights, mat, specular_model)
    return np.round(np.clip(total, 0, 1) * 255)


def assert_close(actual: np.ndarray, want: np.ndarray, tol: int = TOL) -> None:
    diff = np.abs(actual.astype(int) - want.astype(int))
    worst = np.unravel_index(np.argmax(diff.max(-1)), diff.shape[:2])
    assert diff.max() <= tol, (f"max diff {diff.max()} at pixel {worst}: got {actual[worst]}, "
                               f"want {want[worst]}")


def test_ambient_term(render_dict):
    lights = [{"type": "ambient", "color": [0.2, 0.3, 0.4], "intensity": 1.5}]
    mat = {"ambient": [0.5, 0.8, 1.0], "diffuse": [0.1, 0.1, 0.1]}
    img = render_dict(ground_scene(lights, mat))
    assert_close(img, expected(lights, mat))
    assert tuple(img[10, 10]) == (round(0.3 * 0.5 * 255), round(0.45 * 0.8 * 255), round(0.6 * 255))


@pytest.mark.parametrize("direction", [[0, -1, 0], [-1, -1, -1], [0.3, -0.5, 0.8], [1, 0.2, 0]])
def test_directional(render_dict, direction):
    lights = [{"type": "directional", "direction": direction, "color": [1, 0.9, 0.7], "intensity": 0.9,
               "ambient": [0.05, 0.05, 0.05]}]
    mat = {"diffuse": [0.7, 0.6, 0.5], "specular": [0.2, 0.2, 0.2], "shininess": 8}
    img = render_dict(ground_scene(lights, mat))
    assert_close(img, expected(lights, mat))


def test_point_with_attenuation(render_dict):
    lights = [{"type": "point", "position": [0.5, 1.5, -0.5], "color": [1, 1, 1], "intensity": 2.0,
               "attenuation": {"constant": 1.0, "linear": 0.35, "quadratic": 0.44}}]
    mat = {"diffuse": [0.9, 0.9, 0.9], "specular": [0.5, 0.5, 0.5], "shininess": 16}
    img = render_dict(ground_scene(lights, mat))
    want = expected(lights, mat)
    assert_close(img, want)
    # attenuation visibly matters: the corner is much darker than under the light
    assert want[0, 0].sum() < want[H // 2 - 8, W // 2 + 5].sum() - 100


@pytest.mark.parametrize("shading", ["blinn", "phong"])
def test_spot_inside_between_outside(render_dict, shading):
    lights = [{"type": "spot", "position": [0, 2, 0], "direction": [0, -1, 0], "inner_cone": 50,
               "outer_cone": 90, "exponent": 2.0, "color": [1, 1, 1]}]
    mat = {"diffuse": [0.8, 0.8, 0.8]}
    img = render_dict(ground_scene(lights, mat, shading=shading))
    want = expected(lights, mat, shading)
    assert_close(img, want)
    P = pixel_world_positions()
    r = np.hypot(P[..., 0], P[..., 2])
    theta = np.degrees(np.arctan2(r, 2.0))
    inside, outside = theta < 24, theta > 46
    between = (theta > 26) & (theta < 44)
    assert inside.any() and between.any() and outside.any()
    assert (img[outside] == 0).all()                       # dark zone
    cos_t = 2.0 / np.sqrt(4 + r[inside] ** 2)              # N.L for a light straight above
    assert np.allclose(img[inside][:, 0], np.round(0.8 * cos_t * 255), atol=TOL)   # full zone
    b = between
    t = (np.cos(np.radians(theta[b])) - np.cos(np.radians(45))) / (np.cos(np.radians(25)) - np.cos(np.radians(45)))
    assert np.allclose(img[b][:, 0], np.round(0.8 * np.cos(np.radians(theta[b])) * t ** 2 * 255), atol=TOL)


def test_blinn_versus_phong_highlight(render_dict):
    eye = np.array([0.0, 10.0, 0.0])
    lights = [{"type": "point", "position": [1.0, 3.0, 0.5], "color": [1, 1, 1]}]
    mat = {"diffuse": [0.0, 0.0, 0.0], "ambient": [0, 0, 0], "specular": [1, 1, 1], "shininess": 60}
    blinn = render_dict(ground_scene(lights, mat, "blinn"), "b.yaml")
    phong = render_dict(ground_scene(lights, mat, "phong"), "p.yaml")
    assert_close(blinn, expected(lights, mat, "blinn", eye))
    assert_close(phong, expected(lights, mat, "phong", eye))
    # same exponent: Phong's lobe is much tighter than Blinn's
    assert (phong[..., 0] > 128).sum() < (blinn[..., 0] > 128).sum() / 2
    # and both peak at the mirror point of the light towards the eye
    P = pixel_world_positions()
    for img in (blinn, phong):
        peak = np.unravel_index(np.argmax(img[..., 0]), img.shape[:2])
        px, pz = P[peak][0], P[peak][2]
        # mirror point on y=0 between light (1, 3, 0.5) and eye (0, 10, 0): t = 3 / 13
        assert abs(px - 1.0 * 10 / 13) < 0.2 and abs(pz - 0.5 * 10 / 13) < 0.2


def test_emissive_and_several_lights_sum(render_dict):
    lights = [{"type": "ambient", "color": [0.1, 0.1, 0.1]},
              {"type": "directional", "direction": [0, -1, -1], "color": [0.3, 0.2, 0.1]},
              {"type": "point", "position": [-1, 2, 1], "color": [0.2, 0.4, 0.6],
               "attenuation": {"constant": 0.5, "linear": 0.2, "quadratic": 0.1}}]
    mat = {"diffuse": [0.5, 0.6, 0.7], "emissive": [0.1, 0.0, 0.05], "specular": [0.3, 0.3, 0.3]}
    img = render_dict(ground_scene(lights, mat))
    assert_close(img, expected(lights, mat))


def test_srgb_output_curve(render_dict):
    lights = [{"type": "ambient", "color": [1, 1, 1]}]
    scene = ground_scene(lights, {"ambient": [0.2, 0.5, 0.02], "diffuse": [0, 0, 0]})
    scene["output"]["color_space"] = "srgb"
    img = render_dict(scene)

    def srgb(c):
        return 12.92 * c if c <= 0.0031308 else 1.055 * c ** (1 / 2.4) - 0.055
    assert np.abs(img[5, 5].astype(int) - [round(srgb(c) * 255) for c in (0.2, 0.5, 0.02)]).max() <= 1


def test_background_is_encoded_like_shaded_colours(render_dict):
    scene = ground_scene([], {"diffuse": [0, 0, 0]})
    del scene["ground"]
    scene["output"]["background"] = [0.5, 0.25, 1.0]
    img = render_dict(scene)
    assert tuple(img[0, 0]) == (128, 64, 255)     # linear: round(v * 255)
    scene["output"]["color_space"] = "srgb"
    scene["output"]["background"] = "#336699"
    img = render_dict(scene, "s.yaml")
    assert tuple(img[0, 0]) == (0x33, 0x66, 0x99)  # hex is sRGB: decoded, then encoded again


def test_sixteen_lights_all_contribute(render_dict):
    rng = np.random.default_rng(3)
    lights = [{"type": "point", "position": [float(x), float(y), float(z)], "color": [0.06, 0.05, 0.04],
               "attenuation": {"constant": 1.0, "linear": 0.1, "quadratic": 0.05}}
              for x, y, z in zip(rng.uniform(-3, 3, 16), rng.uniform(0.5, 3, 16), rng.uniform(-2, 2, 16))]
    lights += [{"type": "directional", "direction": [0.1 * i - 0.8, -1, 0.05 * i], "color": [0.02, 0.02, 0.03]}
               for i in range(16)]
    mat = {"diffuse": [0.9, 0.9, 0.9], "specular": [0.2, 0.2, 0.2], "shininess": 10}
    img = render_dict(ground_scene(lights, mat))
    assert_close(img, expected(lights, mat))
    fewer = render_dict(ground_scene(lights[:31], mat), "fewer.yaml")
    assert not np.array_equal(img, fewer)          # the 32nd light is not dropped
