"""Shadows (CONTRACT.md "Shadows"), checked against an independent numpy ray caster.

Each scene is small (160 x 120, one sample, linear output) and simple enough that a numpy ray
per pixel says what it should show: which pixels see the ground, the box or the sky, which
ground points have a caster between them and the light, and the contract's lighting formula
there (in shadow of a light: that light's ambient term only). The renders must match: the
shadow's footprint (IoU in image space), every pixel inside the shadow and inside the lit
ground within 2/255 of its formula (no acne), the ground beside a resting box dark where the
box shades it and lit where it does not (no gap, no peter-panning).
"""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest
import yaml

from ggl_cli.renderlist import graph_problems

W, H = 160, 120
KA = 0.1                 # the ambient light
LIGHT_AMBIENT = 0.05     # the shadowing light's own ambient term
MD = 0.6                 # ground diffuse (and ambient: the default)
BOX_MD = 0.5


# -- the independent reference ----------------------------------------------------------------

def rays(pos, target, fov, up=(0.0, 1.0, 0.0)):
    """Per-pixel ray origins and unit directions (H, W, 3) of a perspective camera (pixel centres)."""
    pos, target, up = (np.asarray(v, np.float64) for v in (pos, target, up))
    f = target - pos
    f /= np.linalg.norm(f)
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    t = math.tan(math.radians(fov) / 2)
    x = ((np.arange(W) + 0.5) / W * 2 - 1) * t * W / H
    y = (1 - (np.arange(H) + 0.5) / H * 2) * t
    d = f + x[None, :, None] * s + y[:, None, None] * u
    d /= np.linalg.norm(d, axis=2, keepdims=True)
    return np.broadcast_to(pos, d.shape), d


def hit_box(o, d, lo, hi):
    """Ray parameter of the first hit of each ray with the box lo..hi (inf where it misses)."""
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (lo - o) / d, (hi - o) / d
    tn = np.nanmax(np.minimum(t1, t2), axis=-1)
    tf = np.nanmin(np.maximum(t1, t2), axis=-1)
    return np.where((tf >= np.maximum(tn, 0)) & (tf > 1e-9), np.maximum(tn, 0), np.inf)


def hit_ground(o, d, size):
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -o[..., 1] / d[..., 1]
    p = o + d * t[..., None]
    ok = (t > 0) & (np.abs(p[..., 0]) <= size / 2) & (np.abs(p[..., 2]) <= size / 2)
    return np.where(ok, t, np.inf)


def box_bounds(position, scale):
    p, s = np.asarray(position, np.float64), np.asarray(scale, np.float64) * np.ones(3)
    return p - s / 2, p + s / 2


def classify(cam, boxes, size):
    """Per pixel: 'ground' hit points (H, W, 3), ground mask, and per box its mask."""
    o, d = rays(cam["pos"], cam["target"], cam["fov"])
    tg = hit_ground(o, d, size)
    tb = [hit_box(o, d, *b) for b in boxes]
    nearest = np.minimum.reduce([tg, *tb]) if tb else tg
    ground = np.isfinite(tg) & (tg <= nearest)
    on_box = [np.isfinite(t) & (t <= nearest) & (t < tg) for t in tb]
    return o + d * np.where(np.isfinite(tg), tg, 0)[..., None], ground, on_box, o, d, tb


def in_shadow(points, boxes, light):
    """Whether a box lies between each point and the light."""
    pts = points + np.array([0, 1e-6, 0])
    if light["type"] == "directional":
        to = -np.asarray(light["direction"], np.float64)
        to = np.broadcast_to(to / np.linalg.norm(to), pts.shape)
        reach = np.inf
    else:
        v = np.asarray(light["position"], np.float64) - pts
        reach = np.linalg.norm(v, axis=-1)
        to = v / reach[..., None]
    out = np.zeros(pts.shape[:-1], bool)
    for lo, hi in boxes:
        out |= hit_box(pts, to, lo, hi) < reach
    return out


def ground_lit(points, light):
    """The contract's ground colour (N = +Y) lit by ``light`` and the ambient light, and in its shadow."""
    c = light.get("color", [1, 1, 1])[0] * light.get("intensity", 1)
    if light["type"] == "directional":
        L = -np.asarray(light["direction"], np.float64)
        ndl = np.full(points.shape[:-1], L[1] / np.linalg.norm(L))
        spot = 1.0
    else:
        v = np.asarray(light["position"], np.float64) - points
        dist = np.linalg.norm(v, axis=-1)
        ndl = v[..., 1] / dist
        spot = np.ones_like(ndl)
        if light["type"] == "spot":
            dirn = np.asarray(light["direction"], np.float64)
            cos_t = -(v / dist[..., None]) @ (dirn / np.linalg.norm(dirn))
            co, ci = (math.cos(math.radians(light[k]) / 2) for k in ("outer_cone", "inner_cone"))
            spot = np.clip((cos_t - co) / (ci - co), 0, 1)
    shadow = (KA + LIGHT_AMBIENT) * MD
    return (shadow + c * MD * np.maximum(ndl, 0) * spot) * 255, np.full(ndl.shape, shadow * 255)


def erode(mask, n=2):
    """``mask`` without the pixels within ``n`` pixels of its edge (edges, PCF and pixel coverage)."""
    m = mask.copy()
    for _ in range(n):
        p = np.pad(m, 1, constant_values=False)
        m = m & p[:-2, 1:-1] & p[2:, 1:-1] & p[1:-1, :-2] & p[1:-1, 2:]
    return m


def iou(a, b):
    return (a & b).sum() / max(1, (a | b).sum())


# -- scenes -----------------------------------------------------------------------------------

def scene(light, objects, cam, ground=8.0, ground_shading="blinn"):
    light = {"ambient": [LIGHT_AMBIENT] * 3, **light}
    return {"ggl": 1, "output": {"width": W, "height": H, "samples": 1, "color_space": "linear"},
            "camera": {"position": list(cam["pos"]), "target": list(cam["target"]), "fov": cam["fov"],
                       "near": cam.get("near", 0.1), "far": 100},
            "lights": [{"type": "ambient", "color": [KA] * 3}, light],
            "materials": {"floor": {"diffuse": [MD] * 3}, "box": {"diffuse": [BOX_MD] * 3}},
            "ground": {"size": ground, "material": "floor", "shading": ground_shading},
            "objects": objects}


def box(name, position, scale, **kw):
    return {"name": name, "mesh": "cube", "material": "box", "position": list(position),
            "scale": list(scale) if isinstance(scale, (list, tuple)) else scale, **kw}


def render(render_dict, data):
    return render_dict(data).astype(np.float64)[..., 0]


def check_shadow(img, data, boxes, cam, min_iou=0.95):
    """The render's ground against the reference: footprint IoU, shadow and lit values. Returns
    the reference (points, ground mask, expected shadow mask)."""
    light = data["lights"][1]
    pts, ground, _, *_ = classify(cam, boxes, data["ground"]["size"])
    shadow = in_shadow(pts, boxes, light) & ground
    lit_v, dark_v = ground_lit(pts, light)
    got = ground & (img < (lit_v + dark_v) / 2)
    assert shadow.sum() > 100, "the reference shadow should be visible"
    inner_dark = erode(shadow)
    inner_lit = erode(ground & ~shadow)
    err_dark = np.abs(img - dark_v)[inner_dark].max()
    err_lit = np.abs(img - lit_v)[inner_lit].max()
    print(f"IoU {iou(got, shadow):.4f}, shadow error {err_dark:.2f}, lit error {err_lit:.2f} (/255)")
    assert iou(got, shadow) >= min_iou, iou(got, shadow)
    assert err_dark <= 2, f"shadowed ground differs from the ambient-only formula by {err_dark}/255"
    assert err_lit <= 2, f"lit ground differs from the formula by {err_lit}/255 (acne?)"
    return pts, ground, shadow


CAM = {"pos": (2.5, 4.0, 5.0), "target": (0.0, 0.3, 0.0), "fov": 45}
FLOATING = ((0.0, 1.5, 0.0), 1.0)


@pytest.mark.parametrize("shading", ["blinn", "phong_vertex"])
def test_directional_from_above_footprint_and_values(render_dict, shading):
    light = {"type": "directional", "direction": [0, -1, 0], "color": [0.7] * 3, "shadow": True}
    data = scene(light, [box("b", *FLOATING)], CAM, ground_shading=shading)
    img = render(render_dict, data)
    _, ground, shadow = check_shadow(img, data, [box_bounds(*FLOATING)], CAM)
    # the footprint is the cube's base square projected straight down
    pts = classify(CAM, [box_bounds(*FLOATING)], 8.0)[0]
    square = (np.abs(pts[..., 0]) <= 0.5) & (np.abs(pts[..., 2]) <= 0.5) & ground
    assert iou(square, shadow) > 0.99


def test_resting_box_shadow_touches_its_base(render_dict):
    """A slanted light: the shadow starts at the base on the far side (no gap) and the ground
    beside the lit sides is lit right up to the box (no peter-panning, no acne)."""
    cam = {"pos": (3.0, 3.0, 2.5), "target": (0.0, 0.3, 0.0), "fov": 40}
    light = {"type": "directional", "direction": [0.3, -1, 0], "color": [0.7] * 3, "shadow": True}
    resting = ((0.0, 0.5, 0.0), 1.0)
    data = scene(light, [box("b", *resting)], cam)
    img = render(render_dict, data)
    pts, ground, _ = check_shadow(img, data, [box_bounds(*resting)], cam)
    lit_v, dark_v = ground_lit(pts, light)
    x, z = pts[..., 0], pts[..., 2]
    behind = ground & (x > 0.5) & (x < 0.5 + 0.04) & (np.abs(z) < 0.45)       # the light travels toward +x
    beside = ground & (z > 0.5 + 0.01) & (z < 0.5 + 0.05) & (np.abs(x) < 0.45)
    assert behind.sum() >= 8 and beside.sum() >= 8, (behind.sum(), beside.sum())
    assert np.abs(img - dark_v)[behind].max() <= 3, "a gap between the box and its shadow"
    assert np.abs(img - lit_v)[beside].max() <= 2, "shadow or acne beside a lit side"


def hit_sphere(o, d, c, r):
    oc = o - np.asarray(c, np.float64)
    bq = np.sum(oc * d, axis=-1)
    disc = bq * bq - (np.sum(oc * oc, axis=-1) - r * r)
    t = -bq - np.sqrt(np.maximum(disc, 0))
    return np.where((disc > 0) & (t > 0), t, np.inf)


@pytest.mark.parametrize("bias", [1.0, 0.0])
def test_lit_surfaces_show_no_acne(render_dict, bias):
    """Convex casters lit by a slanted light: where they face the light they look exactly as
    without shadows (no self-shadowing speckle); with the bias off, acne appears (the check bites)."""
    cam = {"pos": (3.0, 2.5, 3.0), "target": (0.0, 0.5, 0.0), "fov": 45}
    light = {"type": "directional", "direction": [-0.6, -1, 0], "color": [0.7] * 3,
             "shadow": {"bias": bias, "softness": 1}}
    ball, cube = ((0.0, 0.6, -0.9), 0.5), ((0.0, 0.5, 0.9), 1.0)
    objs = [{"name": "ball", "mesh": "sphere", "material": "box", "position": list(ball[0]), "scale": 1.0},
            box("cube", *cube)]
    with_shadows = render(render_dict, scene(light, objs, cam))
    without = render(render_dict, scene({**light, "shadow": False}, objs, cam))
    o, d = rays(cam["pos"], cam["target"], cam["fov"])
    t_ball, t_cube = hit_sphere(o, d, *ball), hit_box(o, d, *box_bounds(*cube))
    t_ground = hit_ground(o, d, 8.0)
    L = -np.asarray(light["direction"], np.float64)
    L /= np.linalg.norm(L)
    p_ball = o + d * np.where(np.isfinite(t_ball), t_ball, 0)[..., None]
    n_ball = (p_ball - ball[0]) / ball[1]
    p_cube = o + d * np.where(np.isfinite(t_cube), t_cube, 0)[..., None]
    lo, hi = box_bounds(*cube)
    n_cube = np.where(np.abs(p_cube - hi) < 1e-6, 1.0, 0.0) - np.where(np.abs(p_cube - lo) < 1e-6, 1.0, 0.0)
    facing = ((np.isfinite(t_ball) & (t_ball < t_ground) & (n_ball @ L > 0.15))
              | (np.isfinite(t_cube) & (t_cube < t_ground) & (n_cube @ L > 0.15)))
    facing = erode(facing, 1)
    assert facing.sum() > 500
    worst = np.abs(with_shadows - without)[facing].max()
    assert not np.array_equal(with_shadows, without)            # the shadows are there
    if bias:
        assert worst <= 1, f"self-shadowing on lit surfaces: {worst}/255"
    else:
        assert worst > 10, worst


def test_spot_footprint_is_scaled_by_the_perspective(render_dict):
    H_light, h = 4.0, 1.0
    plate = ((0.0, h + 0.025, 0.0), (1.0, 0.05, 1.0))
    light = {"type": "spot", "position": [0, H_light, 0], "direction": [0, -1, 0], "outer_cone": 110,
             "inner_cone": 100, "color": [0.7] * 3, "shadow": True}
    data = scene(light, [box("plate", *plate)], CAM)
    img = render(render_dict, data)
    pts, ground, _ = check_shadow(img, data, [box_bounds(*plate)], CAM)
    k = H_light / (H_light - (h + 0.05))        # the plate's top edge sets the outline
    scaled = ground & (np.abs(pts[..., 0]) <= 0.5 * k) & (np.abs(pts[..., 2]) <= 0.5 * k)
    unscaled = ground & (np.abs(pts[..., 0]) <= 0.5) & (np.abs(pts[..., 2]) <= 0.5)
    lit_v, dark_v = ground_lit(pts, light)
    got = ground & (img < (lit_v + dark_v) / 2)
    assert iou(got, scaled) >= 0.95 and iou(got, unscaled) < 0.85, (iou(got, scaled), iou(got, unscaled))


def test_point_light_casts(render_dict):
    resting = ((0.0, 0.5, 0.0), 1.0)
    light = {"type": "point", "position": [1.5, 2.5, 0.3], "color": [0.7] * 3, "shadow": True}
    data = scene(light, [box("b", *resting)], CAM)
    img = render(render_dict, data)
    check_shadow(img, data, [box_bounds(*resting)], CAM)


def test_point_light_shadows_in_every_face(render_dict):
    """Boxes around a point light near the ground: shadows in the +X, -X, +Z and -Z faces (and
    the -Y face under the light)."""
    light = {"type": "point", "position": [0, 0.8, 0], "color": [0.7] * 3, "shadow": {"resolution": 512}}
    spots = [(1.6, 0.25, 0.0), (-1.6, 0.25, 0.0), (0.0, 0.25, 1.6), (0.0, 0.25, -1.6), (0.0, 0.6, 0.0)]
    objs = [box(f"b{i}", p, 0.5 if i < 4 else 0.15) for i, p in enumerate(spots)]
    cam = {"pos": (0.0, 7.0, 3.0), "target": (0.0, 0.0, 0.0), "fov": 50}
    data = scene(light, objs, cam)
    img = render(render_dict, data)
    check_shadow(img, data, [box_bounds(p, 0.5 if i < 4 else 0.15) for i, p in enumerate(spots)], cam,
                 min_iou=0.93)


def test_cast_shadows_false_removes_the_shadow(render_dict):
    light = {"type": "directional", "direction": [0, -1, 0], "color": [0.7] * 3, "shadow": True}
    data = scene(light, [box("b", *FLOATING, cast_shadows=False)], CAM)
    img = render(render_dict, data)
    pts, ground, *_ = classify(CAM, [box_bounds(*FLOATING)], 8.0)
    lit_v, _ = ground_lit(pts, light)
    assert np.abs(img - lit_v)[erode(ground, 1)].max() <= 2


@pytest.mark.parametrize("receive", [True, False])
def test_receive_shadows_false_shows_no_shadow_on_that_object(render_dict, receive):
    light = {"type": "directional", "direction": [0, -1, 0], "color": [0.7] * 3, "shadow": True}
    plate = ((0.0, 2.0, 0.0), (2.5, 0.05, 2.5))
    cube = ((0.0, 0.5, 0.0), 1.0)
    cam = {"pos": (0.0, 1.6, 4.0), "target": (0.0, 0.8, 0.0), "fov": 45}
    data = scene(light, [box("plate", *plate), box("cube", *cube, receive_shadows=receive)], cam)
    img = render(render_dict, data)
    _, _, (_, on_cube), o, d, (_, t_cube) = classify(cam, [box_bounds(*plate), box_bounds(*cube)], 8.0)
    top = on_cube & (np.abs((o + d * np.where(np.isfinite(t_cube), t_cube, 0)[..., None])[..., 1] - 1.0) < 1e-6)
    top = erode(top, 1)
    assert top.sum() > 50
    shadowed = (KA + LIGHT_AMBIENT) * BOX_MD * 255
    lit = shadowed + 0.7 * BOX_MD * 255
    want = shadowed if receive else lit
    assert np.abs(img[top] - want).max() <= 2, (img[top].min(), img[top].max(), want)


def test_small_object_on_a_large_ground_gets_a_sharp_shadow(render_dict, renderer, tmp_path):
    """A 10 cm box on a 20 m ground, seen from close by: the map is fitted to what the camera sees."""
    cam = {"pos": (-0.05, 0.25, 0.2), "target": (-0.04, 0.0, -0.02), "fov": 40, "near": 0.01}
    small = ((0.0, 0.05, 0.0), 0.1)
    light = {"type": "directional", "direction": [-0.4, -1, -0.2], "color": [0.7] * 3, "shadow": True}
    data = scene(light, [box("b", *small)], cam, ground=20.0)
    img = render(render_dict, data)
    check_shadow(img, data, [box_bounds(*small)], cam)
    path = tmp_path / "small.yaml"
    path.write_text(yaml.safe_dump(data))
    rl = renderer.render(path).renderlist
    assert rl.pass_named("main").data.shadows[0].texel < 1e-3      # under a millimetre per texel


def test_a_caster_outside_the_view_still_casts(render_dict, renderer, tmp_path):
    """Culling for the shadow pass is against the light's frustum, not the camera's."""
    cam = {"pos": (0.0, 2.0, 4.0), "target": (0.0, 0.0, 0.0), "fov": 30}
    light = {"type": "directional", "direction": [0, -1, -1], "color": [0.7] * 3, "shadow": True}
    hidden = ((0.0, 3.0, 3.0), 1.0)        # above and behind the camera's view, shading the origin
    data = scene(light, [box("hidden", *hidden)], cam)
    path = tmp_path / "hidden.yaml"
    path.write_text(yaml.safe_dump(data))
    res = renderer.render(path)
    rl = res.renderlist
    assert "hidden" in {c.name for c in rl.culled}
    assert "hidden" in rl.pass_named("shadow0").items[0].names
    check_shadow(res.pixels.astype(np.float64)[..., 0], data, [box_bounds(*hidden)], cam)


# -- the render graph, reuse, determinism, limits ----------------------------------------------

SHOW = scene({"type": "spot", "position": [1, 4, 1], "direction": [-0.2, -1, -0.2], "shadow": True},
             [box("a", (0, 0.5, 0), 1.0), box("b", (1.5, 0.3, 0.5), 0.6)], CAM)
SHOW["lights"] += [{"type": "directional", "direction": [1, -2, 0.5], "color": [0.3] * 3, "shadow": True},
                   {"type": "point", "position": [-1, 1.5, 1], "color": [0.3] * 3, "shadow": True}]


def test_shadow_passes_in_the_render_graph(renderer, tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(SHOW))
    res = renderer.render(path)
    rl = res.renderlist
    assert graph_problems(rl) == []
    main = rl.pass_named("main")
    assert main.reads == ("shadow0", "shadow1", "shadow2")
    assert [sm.kind for sm in main.data.shadows] == ["spot", "directional", "point"]
    assert [rl.target(f"shadow{j}") .sampled_depth for j in range(3)] == [True] * 3
    assert 2 * rl.target("shadow2").width == 3 * rl.target("shadow2").height     # the 3 x 2 atlas of faces
    faces = [p for p in rl.passes if p.target == "shadow2"]
    assert len(faces) == 6 and [p.clear_depth for p in faces] == [1.0] + [None] * 5
    for item in main.items:
        if ("RECEIVE_SHADOWS", "3") in item.program.defines:
            assert [t.uniform for t in item.textures][-3:] == ["u_shadow_map0", "u_shadow_map1", "u_shadow_map2"]
    # the ground receives and does not cast
    assert all("ground" not in it.names for p in rl.passes if p.target.startswith("shadow") for it in p.items)


def test_shadow_targets_are_reused_and_renders_deterministic(renderer, tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(SHOW))
    first = renderer.render(path)
    second = renderer.render(path)
    assert second.stats.targets["created"] == 0, second.stats.targets
    assert second.stats.targets["reused"] >= 5           # three shadow maps, main, output
    assert np.array_equal(first.pixels, second.pixels)
    # shadows change the image (the test above is not vacuous)
    off = {**SHOW, "lights": [{k: v for k, v in lt.items() if k != "shadow"} for lt in SHOW["lights"]]}
    path.write_text(yaml.safe_dump(off))
    assert not np.array_equal(renderer.render(path).pixels, first.pixels)


def test_too_many_shadowed_lights_is_exit_2_at_the_light(tmp_path):
    from ggl_cli.renderlist import MAX_SHADOWS
    from ggl_cli.schema import models as m
    assert m.MAX_SHADOWS == MAX_SHADOWS
    text = "ggl: 1\ncamera: {position: [0, 2, 5]}\nlights:\n" + "".join(
        f"  - type: point\n    position: [{i}, 2, 0]\n    shadow: true\n" for i in range(MAX_SHADOWS + 1))
    scene_path = tmp_path / "bad.yaml"
    scene_path.write_text(text)
    out = tmp_path / "out.png"
    proc = subprocess.run([sys.executable, "-m", "ggl_cli.cli.main", "render", str(scene_path), "-o", str(out)],
                          capture_output=True, text=True, env=dict(os.environ), timeout=120)
    assert proc.returncode == 2, proc.stderr
    line = 4 + 3 * MAX_SHADOWS + 2               # the fifth light's shadow key
    assert f"{scene_path}:{line}:" in proc.stderr and "too many lights with shadows" in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr and not out.exists()
