"""shading: pbr, environment light and tone mapping (CONTRACT.md "Physically based shading,
environment light, tone mapping") against independent numpy evaluations of the contract's
formulas (``contract_pbr.py``): the BRDF per pixel, the white furnace (and that it catches a
renderer without the multiple-scattering term), the BRDF LUT, tone mapping with exposure, an
HDR environment's orientation in a mirror sphere, and normal maps."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from contract_pbr import brdf_lut, equirect_uv, pbr_direct, tonemap
from PIL import Image

from ggl_cli.assets.hdr import write_hdr

W, H = 96, 72
TOL = 2          # out of 255, linear output


def linear_out(width=W, height=H, **extra) -> dict:
    return {"width": width, "height": height, "samples": 1, "color_space": "linear", **extra}


def pixel_rays(eye, target, fov, width=W, height=H) -> tuple[np.ndarray, np.ndarray]:
    """(eye, unit ray direction per pixel centre) of a perspective camera with up +Y."""
    eye = np.asarray(eye, float)
    f = np.asarray(target, float) - eye
    f /= np.linalg.norm(f)
    r = np.cross(f, [0.0, 1.0, 0.0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    t = math.tan(math.radians(fov) / 2)
    x = ((np.arange(width) + 0.5) / width * 2 - 1) * t * width / height
    y = (1 - (np.arange(height) + 0.5) / height * 2) * t
    X, Y = np.meshgrid(x, y)
    d = f + X[..., None] * r + Y[..., None] * u
    return eye, d / np.linalg.norm(d, axis=-1, keepdims=True)


def ground_points(eye, target, fov, width=W, height=H) -> np.ndarray:
    """World position on y = 0 seen at each pixel centre (NaN where the ray misses it)."""
    eye, d = pixel_rays(eye, target, fov, width, height)
    t = -eye[1] / d[..., 1]
    P = eye + t[..., None] * d
    P[(t <= 0) | (np.abs(P[..., 0]) > 19.5) | (np.abs(P[..., 2]) > 19.5)] = np.nan    # off the 40 x 40 ground
    return P


def to_bytes(linear: np.ndarray) -> np.ndarray:
    return np.round(np.clip(linear, 0, 1) * 255)


def assert_close(actual, want, mask=None, tol=TOL):
    actual = np.asarray(actual, float)
    diff = np.abs(actual - want).max(-1)
    if mask is not None:
        diff = np.where(mask, diff, 0)
    worst = np.unravel_index(np.argmax(diff), diff.shape)
    assert diff.max() <= tol, f"max diff {diff.max()} at {worst}: got {actual[worst]}, want {want[worst]}"


# ------------------------------------------------------------------ the BRDF per pixel

EYE, TARGET, FOV = (0.0, 2.2, 3.2), (0.0, 0.0, -0.4), 55
LIGHTS = [{"type": "point", "position": [0.4, 0.7, -0.2], "color": [1.0, 0.9, 0.8], "intensity": 1.2,
           "attenuation": {"constant": 0.3, "linear": 0.4, "quadratic": 0.8}},
          {"type": "directional", "direction": [-0.6, -1.0, -0.3], "color": [0.5, 0.6, 0.9]},
          {"type": "spot", "position": [-1.2, 1.5, 0.4], "direction": [0.6, -1.0, -0.5], "intensity": 2.5,
           "inner_cone": 30, "outer_cone": 60, "exponent": 1.5}]


@pytest.mark.parametrize("metallic,roughness", [(0.0, 0.3), (0.0, 0.8), (1.0, 0.25), (1.0, 0.7), (0.5, 0.5),
                                                (0.0, 1.0), (0.3, 0.045)])
def test_brdf_per_pixel(render_dict, metallic, roughness):
    mat = {"base_color": [0.9, 0.55, 0.3], "metallic": metallic, "roughness": roughness}
    scene = {"ggl": 1, "output": linear_out(), "camera": {"position": list(EYE), "target": list(TARGET), "fov": FOV},
             "lights": LIGHTS, "materials": {"m": mat}, "ground": {"size": 40, "material": "m", "shading": "pbr"}}
    img = render_dict(scene)
    P = ground_points(EYE, TARGET, FOV)
    want = to_bytes(pbr_direct(P, np.array([0.0, 1.0, 0.0]), EYE, LIGHTS, mat, ambient=False))
    mask = np.isfinite(P[..., 0])
    if roughness < 0.1:      # a needle highlight: the rasteriser's interpolated position is off by ~1e-6
        mask &= np.abs(np.gradient(want, axis=1)).max(-1) < 8
    assert_close(img, want, mask)
    assert want[mask].max() - want[mask].min() > 40          # the test sees the lights' shapes


def test_pbr_emissive_and_ambient_light(render_dict):
    """An ambient light is a uniform environment: what contract_pbr's split sum gives (with the
    LUT integrated by quadrature), plus emissive * emissive_strength, unshaded."""
    mat = {"base_color": [0.6, 0.3, 0.2], "metallic": 0.4, "roughness": 0.6, "emissive": [0.1, 0.05, 0.0],
           "emissive_strength": 2.0}
    lights = [{"type": "ambient", "color": [0.3, 0.35, 0.4], "intensity": 1.5}]
    scene = {"ggl": 1, "output": linear_out(), "camera": {"position": list(EYE), "target": list(TARGET), "fov": FOV},
             "lights": lights, "materials": {"m": mat}, "ground": {"size": 40, "material": "m", "shading": "pbr"}}
    img = render_dict(scene)
    P = ground_points(EYE, TARGET, FOV)
    want = to_bytes(pbr_direct(P, np.array([0.0, 1.0, 0.0]), EYE, lights, mat, samples=48))
    assert_close(img, want, np.isfinite(P[..., 0]))


def test_blinn_is_unchanged_by_pbr_keys(render_dict):
    """pbr keys on a material do not touch a blinn surface."""
    base = {"diffuse": [0.5, 0.4, 0.3], "specular": [0.5, 0.5, 0.5], "shininess": 20}
    scene = {"ggl": 1, "output": linear_out(), "camera": {"position": list(EYE), "target": list(TARGET), "fov": FOV},
             "lights": LIGHTS, "materials": {"m": base}, "ground": {"size": 40, "material": "m"}}
    a = render_dict(scene)
    scene["materials"]["m"] = {**base, "metallic": 1.0, "roughness": 0.1, "base_color": [1, 0, 0]}
    assert np.array_equal(a, render_dict(scene))


# ------------------------------------------------------------------ the white furnace

def constant_hdr(path: Path, value: float) -> Path:
    write_hdr(path, np.full((32, 64, 3), value, np.float32))
    return path


def furnace_scene(env_path: Path | None, radiance: float) -> dict:
    mats, objs = {}, []
    for j, metallic in enumerate((0.0, 1.0)):
        for i, roughness in enumerate((0.1, 0.4, 0.7, 1.0)):
            name = f"m{j}{i}"
            mats[name] = {"base_color": [1, 1, 1], "metallic": metallic, "roughness": roughness}
            objs.append({"name": name, "mesh": "sphere", "material": name, "shading": "pbr",
                         "position": [(i - 1.5) * 1.2, (j - 0.5) * 1.2, 0]})
    scene = {"ggl": 1, "output": linear_out(160, 96, background=[radiance] * 3),
             "camera": {"type": "orthographic", "position": [0, 0, 5], "ortho_height": 2.6},
             "materials": mats, "objects": objs}
    if env_path is not None:
        scene["environment"] = {"source": str(env_path), "background": True}
    else:
        scene["lights"] = [{"type": "ambient", "color": [radiance] * 3}]
    return scene


def sphere_interiors(width=160, height=96, inner=0.45) -> np.ndarray:
    """Pixels well inside the eight furnace spheres (radius 0.5 at x = (i - 1.5) * 1.2, y = +-0.6)."""
    half_w = 2.6 * width / height / 2
    x = -half_w + (np.arange(width) + 0.5) / width * 2 * half_w
    y = 1.3 - (np.arange(height) + 0.5) / height * 2.6
    X, Y = np.meshgrid(x, y)
    inside = np.zeros(X.shape, bool)
    for i in range(4):
        for j in range(2):
            inside |= np.hypot(X - (i - 1.5) * 1.2, Y - (j - 0.5) * 1.2) < inner
    return inside


@pytest.mark.parametrize("radiance", [0.5, 0.8])
@pytest.mark.parametrize("source", ["environment", "ambient"])
def test_white_furnace(render_dict, tmp_path, radiance, source):
    env = constant_hdr(tmp_path / "uniform.hdr", radiance) if source == "environment" else None
    img = render_dict(furnace_scene(env, radiance))
    inside = sphere_interiors()
    bg = round(radiance * 255)
    assert np.abs(img[~sphere_interiors(inner=0.55)].astype(int) - bg).max() <= 1     # the background
    assert np.abs(img[inside].astype(int) - bg).max() <= TOL, "spheres of base colour 1 must vanish"


def test_white_furnace_fails_without_multiple_scattering(tmp_path, monkeypatch):
    """The furnace test discriminates: the same spheres drawn with the single-scattering split
    sum (the shader's test-only PBR_SINGLE_SCATTERING) show the rough metal ones darker."""
    from ggl_cli.compile import batching, materials, objects
    from ggl_cli.pipeline import Renderer
    plain = materials.surface_program

    def single(*args, **kw):
        key = plain(*args, **kw)
        if ("PBR", "1") in key.defines:
            key = type(key)(key.shader, tuple(sorted(key.defines + (("PBR_SINGLE_SCATTERING", "1"),))))
        return key
    monkeypatch.setattr(objects, "surface_program", single)
    assert batching                                          # batching reads the kind's program as it is
    path = tmp_path / "furnace.yaml"
    path.write_text(yaml.safe_dump(furnace_scene(constant_hdr(tmp_path / "u.hdr", 0.8), 0.8)), encoding="utf-8")
    with Renderer() as r:
        img = r.render(path).pixels
    inside = sphere_interiors()
    low = round(0.8 * 255) - img[inside].astype(int)
    assert low.max() > 20, "without energy compensation a rough white metal is visibly dark"


# ------------------------------------------------------------------ the BRDF LUT

def test_brdf_lut_values(renderer):
    lut = renderer.executor._brdf_lut(128)

    def at(nov, rough):
        n = lut.shape[0]
        x = np.clip(nov * n - 0.5, 0, n - 1)
        y = np.clip(rough * n - 0.5, 0, n - 1)
        x0, y0 = int(x), int(y)
        x1, y1 = min(x0 + 1, n - 1), min(y0 + 1, n - 1)
        fx, fy = x - x0, y - y0
        top = lut[y0, x0] * (1 - fx) + lut[y0, x1] * fx
        bot = lut[y1, x0] * (1 - fx) + lut[y1, x1] * fx
        return top * (1 - fy) + bot * fy
    a, b = at(0.5, 0.5)
    assert abs(a - 0.8349) < 2e-3 and abs(b - 0.0223) < 1e-3
    a, b = at(0.1, 1.0)
    assert abs(a - 0.7363) < 3e-3 and abs(b - 0.0239) < 1e-3
    a, b = at(1.0, 1.0)          # A + B = 1 - ln 2 (the 0.3069); the corner texel's centre is 0.996
    assert abs(a + b - (1 - math.log(2))) < 6e-3
    # texel centres against the quadrature: GGX importance sampling (4096 Hammersley samples,
    # the Sample Viewer's estimator) converges slowest at grazing N.V
    n = lut.shape[0]
    idx = np.arange(0, n, 6)
    nov, rough = np.meshgrid((idx + 0.5) / n, (idx + 0.5) / n)
    want_a, want_b = brdf_lut(nov, rough)
    got = lut[np.ix_(idx, idx)]
    err_a, err_b = np.abs(got[..., 0] - want_a), np.abs(got[..., 1] - want_b)
    assert err_a[:, nov[0] >= 0.1].max() < 5e-3 and err_b[:, nov[0] >= 0.1].max() < 1e-3
    assert err_a.max() < 1e-2 and err_b.max() < 3e-3


# ------------------------------------------------------------------ tone mapping

VALUES = [(0.18, 0.18, 0.18), (1.0, 1.0, 1.0), (4.0, 4.0, 4.0), (4.0, 0.5, 0.01), (0.05, 0.3, 2.0), (12, 12, 12)]


@pytest.mark.parametrize("mode", ["none", "pbr_neutral", "aces", "agx"])
@pytest.mark.parametrize("exposure", [0.0, 1.5, -1.0])
@pytest.mark.parametrize("color_space", ["linear", "srgb"])
def test_tone_mapping(render_dict, mode, exposure, color_space):
    """Unlit quads of known radiance through each operator: the output bytes are the reference
    code's values (contract_pbr.py) encoded, to within one level."""
    objs = [{"name": f"q{i}", "mesh": "quad", "material": f"c{i}", "shading": "unlit",
             "position": [i * 1.0 - (len(VALUES) - 1) / 2, 0, 0]} for i in range(len(VALUES))]
    scene = {"ggl": 1, "output": {"width": 8 * len(VALUES), "height": 8, "samples": 1, "color_space": color_space,
                                  "tone_mapping": mode, "exposure": exposure},
             "camera": {"type": "orthographic", "position": [0, 0, 5], "ortho_height": 1.0},
             "materials": {f"c{i}": {"diffuse": list(v)} for i, v in enumerate(VALUES)}, "objects": objs}
    img = render_dict(scene)
    got = img[4, 4::8][: len(VALUES)].astype(int)
    ref = np.clip(tonemap(np.array(VALUES), mode, exposure), 0, 1)
    if color_space == "srgb":
        ref = np.where(ref <= 0.0031308, ref * 12.92, 1.055 * ref ** (1 / 2.4) - 0.055)
    want = np.round(ref * 255).astype(int)
    assert np.abs(got - want).max() <= 1, f"{mode} exposure {exposure}: got {got.tolist()}, want {want.tolist()}"


def test_tone_mapping_reference_numbers():
    """The issue's reference values (grey inputs) through contract_pbr's operators."""
    g = np.array([[0.18] * 3, [1.0] * 3, [4.0] * 3])
    assert np.allclose(tonemap(g, "pbr_neutral")[:, 0], [0.14, 0.86909, 0.98326], atol=2e-5)
    assert np.allclose(tonemap(g, "aces")[:, 0], [0.10559, 0.61912, 0.90901], atol=2e-5)


def test_default_output_is_unchanged():
    """Without tone_mapping / exposure the output pass has the program it always had."""
    from ggl_cli.compile.output import encode_program
    assert encode_program(4, "srgb") == encode_program(4, "srgb", "none", 0.0)
    assert dict(encode_program(4, "srgb").defines) == {"SAMPLES": "4", "SRGB": "1"}


# ------------------------------------------------------------------ HDR environment orientation

def pattern_equirect(width=256) -> np.ndarray:
    """An 8 x 4 grid of distinct colours (cells of 32 x 32 pixels), linear radiance."""
    h = width // 2
    cell = width // 8
    v, u = np.mgrid[0:h, 0:width]
    ci, cj = u // cell, v // cell
    rgb = np.stack([0.1 + 0.8 * ci / 7, 0.1 + 0.8 * cj / 3, 0.2 + 0.6 * ((ci + cj) % 2)], -1)
    return rgb.astype(np.float32)


@pytest.mark.parametrize("rotation", [0, 90, -135])
def test_mirror_sphere_reflects_the_equirect(render_dict, tmp_path, rotation):
    img_path = tmp_path / "pattern.hdr"
    pattern = pattern_equirect()
    write_hdr(img_path, pattern)
    size = 128
    scene = {"ggl": 1, "output": linear_out(size, size),
             "camera": {"type": "orthographic", "position": [0, 0, 5], "ortho_height": 1.0},
             "environment": {"source": str(img_path), "rotation": rotation},
             "materials": {"mirror": {"base_color": [1, 1, 1], "metallic": 1, "roughness": 0}},
             "objects": [{"mesh": "sphere", "material": "mirror", "shading": "pbr"}]}
    img = render_dict(scene).astype(int)
    c = (np.arange(size) + 0.5) / size - 0.5
    X, Y = np.meshgrid(c, -c)
    r2 = (X ** 2 + Y ** 2) / 0.25
    inside = r2 < 0.8 ** 2
    Z = np.sqrt(np.clip(1 - r2, 0, 1))
    N = np.stack([X / 0.5, Y / 0.5, Z], -1)
    V = np.array([0.0, 0.0, 1.0])
    R = 2 * (N @ V)[..., None] * N - V                       # reflect(-V, N)
    a = math.radians(rotation)                               # into the image's frame: R_y(-rotation)
    Rimg = np.stack([R[..., 0] * math.cos(a) - R[..., 2] * math.sin(a), R[..., 1],
                     R[..., 0] * math.sin(a) + R[..., 2] * math.cos(a)], -1)
    uv = equirect_uv(Rimg)
    px = uv[..., 0] * 256
    py = uv[..., 1] * 128
    # away from the cells' edges (the cube resampling blurs them) and the poles (where every
    # column meets within a few texels of the 64-texel cube)
    far = (np.abs((px % 32) - 16) < 7) & (np.abs((py % 32) - 16) < 7) & inside & (np.abs(R[..., 1]) < 0.7)
    want = pattern[np.clip(py.astype(int), 0, 127), np.clip(px.astype(int) % 256, 0, 255)]
    want = np.round(want * 255)
    assert far.sum() > 400
    # roughness is clamped to 0.045, i.e. 22 % of the specular cube's roughness-0.2 level: a
    # faint bleed of the neighbouring cells (a wrong orientation is off by 100 levels and more)
    assert_close(img, want, far, tol=5)


# ------------------------------------------------------------------ normal maps

def normal_png(path: Path, n) -> np.ndarray:
    """A 4x4 PNG holding the tangent-space normal ``n`` (linear 8-bit); returns it as decoded."""
    n = np.asarray(n, float) / np.linalg.norm(n)
    rgb = np.round((n * 0.5 + 0.5) * 255).astype(np.uint8)
    Image.fromarray(np.tile(rgb, (4, 4, 1))).save(path)
    decoded = rgb / 255.0 * 2 - 1
    return decoded


@pytest.mark.parametrize("tangent_space", [(0.5, 0.0, 0.866), (0.0, 0.5, 0.866), (-0.3, -0.4, 0.866)])
def test_normal_map_tilts_like_geometry(render_dict, tmp_path, tangent_space):
    """A flat ground with a constant normal map shades like the contract's BRDF with the normal
    tilted that way: the builtin plane's u runs along +X (the tangent), v along -Z (the image's
    up, the bitangent)."""
    tn = normal_png(tmp_path / "n.png", tangent_space)
    T, B, Ng = np.array([1.0, 0, 0]), np.array([0, 0, -1.0]), np.array([0, 1.0, 0])
    N = tn[0] * T + tn[1] * B + tn[2] * Ng
    N /= np.linalg.norm(N)
    mat = {"base_color": [0.8, 0.7, 0.6], "metallic": 0.2, "roughness": 0.5, "normal_texture": "n.png"}
    lights = [{"type": "directional", "direction": [0.5, -1.0, 0.4], "intensity": 1.5},
              {"type": "point", "position": [0.5, 0.8, -0.5], "attenuation": {"quadratic": 1.0}}]
    scene = {"ggl": 1, "output": linear_out(), "camera": {"position": list(EYE), "target": list(TARGET), "fov": FOV},
             "lights": lights, "materials": {"m": mat}, "ground": {"size": 40, "material": "m", "shading": "pbr"}}
    img = render_dict(scene)
    P = ground_points(EYE, TARGET, FOV)
    want = to_bytes(pbr_direct(P, N, EYE, lights, mat, ambient=False))
    flat = to_bytes(pbr_direct(P, Ng, EYE, lights, mat, ambient=False))
    mask = np.isfinite(P[..., 0])
    assert_close(img, want, mask)
    assert np.abs(want - flat)[mask].max() > 20            # the tilt is visible


def texel_png(path: Path, rgb) -> np.ndarray:
    """A 4x4 PNG of one colour (8-bit); returns the colour as the GPU reads it (linear /255)."""
    rgb = np.asarray(rgb, np.uint8)
    Image.fromarray(np.tile(rgb, (4, 4, 1))).save(path)
    return rgb / 255.0


def srgb_decode(c):
    c = np.asarray(c, float)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


@pytest.mark.parametrize("maps", ["metallic_roughness", "emissive", "occlusion", "base"])
def test_pbr_texture_maps(render_dict, tmp_path, maps):
    """metallic_roughness_texture (linear: G times roughness, B times metallic), emissive_texture
    (sRGB, times emissive * strength), occlusion_texture (R, on the ambient light only, by
    occlusion_strength) and the base colour texture (sRGB), each against the contract's formula
    with the map's value put into the material by hand."""
    mat = {"base_color": [0.9, 0.6, 0.4], "metallic": 0.8, "roughness": 0.9}
    want_mat = dict(mat)
    occlusion = 1.0
    if maps == "metallic_roughness":
        t = texel_png(tmp_path / "mr.png", [0, 128, 64])
        mat["metallic_roughness_texture"] = "mr.png"
        want_mat.update(roughness=0.9 * t[1], metallic=0.8 * t[2])
    elif maps == "emissive":
        t = texel_png(tmp_path / "e.png", [200, 100, 30])
        mat.update(emissive=[0.5, 0.5, 1.0], emissive_strength=1.5, emissive_texture="e.png")
        want_mat.update(emissive=list(np.array([0.5, 0.5, 1.0]) * srgb_decode(t)), emissive_strength=1.5)
    elif maps == "occlusion":
        t = texel_png(tmp_path / "ao.png", [64, 255, 255])
        mat.update(occlusion_texture="ao.png", occlusion_strength=0.75)
        occlusion = 1 + 0.75 * (t[0] - 1)
    else:
        t = texel_png(tmp_path / "b.png", [180, 90, 240])
        mat["texture"] = "b.png"
        want_mat["base_color"] = list(np.array(mat["base_color"]) * srgb_decode(t))
    lights = [LIGHTS[0], {"type": "ambient", "color": [0.3, 0.3, 0.3]}]
    scene = {"ggl": 1, "output": linear_out(), "camera": {"position": list(EYE), "target": list(TARGET), "fov": FOV},
             "lights": lights, "materials": {"m": mat}, "ground": {"size": 40, "material": "m", "shading": "pbr"}}
    img = render_dict(scene)
    P = ground_points(EYE, TARGET, FOV)
    want = to_bytes(pbr_direct(P, np.array([0.0, 1.0, 0.0]), EYE, lights, want_mat, occlusion=occlusion, samples=48))
    assert_close(img, want, np.isfinite(P[..., 0]))


def test_pbr_instanced_batch_equals_single_draws(render_dict):
    """Identical pbr spheres batch into one instanced draw and shade like each drawn alone."""
    from ggl_cli.compile import compile_frame
    from ggl_cli.schema.validate import validate_scene
    mat = {"base_color": [0.8, 0.3, 0.2], "metallic": 0.6, "roughness": 0.4}
    spheres = [{"name": f"s{i}", "mesh": "sphere", "material": "m", "shading": "pbr", "position": [(i - 1) * 1.3, 0, 0]}
               for i in range(3)]
    base = {"ggl": 1, "output": linear_out(96, 48), "camera": {"position": [0, 0.5, 4.5]},
            "lights": [LIGHTS[1], {"type": "ambient", "color": [0.2, 0.2, 0.2]}], "materials": {"m": mat}}
    together = render_dict({**base, "objects": spheres})
    from ggl_cli.assets.library import AssetLibrary
    from ggl_cli.io.yamlmarks import Marks
    parsed = validate_scene({**base, "objects": spheres}, Marks(), "s.yaml")
    rl = compile_frame(parsed, AssetLibrary())
    main = rl.pass_named("main")
    assert [it.instances for it in main.items if it.mesh is not None] == [3]
    alone = np.zeros_like(together)
    for s in spheres:
        alone = np.maximum(alone, render_dict({**base, "objects": [s]}))
    assert np.abs(together.astype(int) - alone.astype(int)).max() <= 1


def test_pbr_shadowed_light_adds_nothing(render_dict):
    """In the shadow of a light a pbr surface keeps only its other light (here the ambient one)."""
    mat = {"base_color": [0.7, 0.7, 0.7], "roughness": 0.6}
    lights = [{"type": "directional", "direction": [1, -1, 0], "intensity": 2, "shadow": True},
              {"type": "ambient", "color": [0.25, 0.25, 0.25]}]
    scene = {"ggl": 1, "output": linear_out(64, 64),
             "camera": {"type": "orthographic", "position": [0, 5, 0], "up": [0, 0, -1], "ortho_height": 4},
             "lights": lights, "materials": {"m": mat},
             "ground": {"size": 10, "material": "m", "shading": "pbr"},
             "objects": [{"mesh": "cube", "material": "m", "position": [-0.5, 1.5, 0], "scale": [1, 0.2, 4]}]}
    img = render_dict(scene).astype(int)
    eye = [0, 5, 0]
    lit = to_bytes(pbr_direct(np.array([-1.625, 0, 0]), np.array([0, 1.0, 0]), eye, lights, mat))
    dark = to_bytes(pbr_direct(np.array([1.0625, 0, 0]), np.array([0, 1.0, 0]), eye, lights[1:], mat))
    assert np.abs(img[32, 6] - lit).max() <= TOL                 # x = -1.6: in the light
    assert np.abs(img[32, 49] - dark).max() <= TOL               # x = 1.06: the slab's shadow, ambient only
    assert lit[0] - dark[0] > 50


def test_pbr_is_fogged(render_dict):
    """Fog blends a pbr surface like any other: f * C + (1 - f) * fog colour."""
    mat = {"base_color": [0.6, 0.4, 0.2], "roughness": 0.7}
    lights = [{"type": "ambient", "color": [0.5, 0.5, 0.5]}]
    scene = {"ggl": 1, "output": linear_out(16, 16),
             "camera": {"type": "orthographic", "position": [0, 4, 0], "up": [0, 0, -1], "ortho_height": 2},
             "lights": lights, "materials": {"m": mat}, "fog": {"mode": "linear", "start": 0, "end": 10,
                                                                "color": [0.1, 0.2, 0.9]},
             "ground": {"size": 10, "material": "m", "shading": "pbr"}}
    img = render_dict(scene).astype(int)
    c = pbr_direct(np.zeros(3), np.array([0, 1.0, 0]), [0, 4, 0], lights, mat)
    want = to_bytes(0.6 * c + 0.4 * np.array([0.1, 0.2, 0.9]))
    assert np.abs(img[8, 8] - want).max() <= TOL
