"""Transparency (CONTRACT.md "Transparency"): small linear-colour-space renders against values
computed here in numpy from the contract's formulas (alpha blending ``a * C + (1 - a) *
behind`` in linear light, the lighting and fog formulas), plus file-order independence,
alpha cut-outs, texture and MTL alpha, and opaque materials staying exactly as they were."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from contract_lighting import contract_lighting
from PIL import Image

W, H = 64, 48
ORTHO_H = 4.0
EYE = np.array([0.0, 0.0, 10.0])
TOL = 2                          # out of 255

BACK = (0.2, 0.6, 0.4)           # the unlit backdrop's colour


def scene(objects, materials, lights=(), fog=None, camera=None, samples=1):
    """Orthographic camera on +Z looking down -Z at quads in XY (image right = +X, top = +Y),
    in front of a large unlit backdrop quad at z = -1 (materials ``back``)."""
    mats = {"back": {"diffuse": list(BACK)}, **materials}
    out = {
        "ggl": 1,
        "output": {"width": W, "height": H, "samples": samples, "color_space": "linear"},
        "camera": camera or {"type": "orthographic", "position": EYE.tolist(), "target": [0, 0, 0],
                             "ortho_height": ORTHO_H},
        "lights": list(lights),
        "materials": mats,
        "objects": [{"name": "backdrop", "mesh": "quad", "material": "back", "shading": "unlit",
                     "position": [0, 0, -1], "scale": 20}, *objects],
    }
    if fog is not None:
        out["fog"] = fog
    return out


def pixel_xy() -> tuple[np.ndarray, np.ndarray]:
    """World x, y seen at each pixel centre."""
    width = ORTHO_H * W / H
    x = -width / 2 + (np.arange(W) + 0.5) * width / W
    y = ORTHO_H / 2 - (np.arange(H) + 0.5) * ORTHO_H / H
    return np.meshgrid(x, y)


def inside(cx: float, cy: float, half: float) -> np.ndarray:
    """Pixels whose centres lie inside the axis-aligned square of a quad (centre, half edge)."""
    X, Y = pixel_xy()
    return (np.abs(X - cx) < half) & (np.abs(Y - cy) < half)


def to8(linear) -> np.ndarray:
    return np.round(np.clip(np.asarray(linear, float), 0, 1) * 255)


def srgb_decode(c8) -> np.ndarray:
    c = np.asarray(c8, float) / 255
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def assert_close(actual: np.ndarray, want: np.ndarray, tol: int = TOL) -> None:
    diff = np.abs(actual.astype(int) - want.astype(int))
    worst = np.unravel_index(np.argmax(diff.max(-1)), diff.shape[:2])
    assert diff.max() <= tol, (f"max diff {diff.max()} at pixel {worst}: got {actual[worst]}, "
                               f"want {want[worst]}")


def quad(name, material, x=0.0, y=0.0, z=0.0, size=2.0, shading="unlit", **extra):
    return {"name": name, "mesh": "quad", "material": material, "shading": shading,
            "position": [x, y, z], "scale": size, **extra}


def over(layers, behind=BACK):
    """Composite (colour, alpha, mask) layers far to near over ``behind``: a * C + (1 - a) * behind."""
    out = np.broadcast_to(np.asarray(behind, float), (H, W, 3)).copy()
    for color, a, mask in layers:
        c = np.broadcast_to(np.asarray(color, float), (H, W, 3))
        a = np.broadcast_to(np.asarray(a, float), (H, W))
        blended = a[..., None] * c + (1 - a[..., None]) * out
        out = np.where(mask[..., None], blended, out)
    return out


# ----------------------------------------------------------------------------- blending


def test_unlit_half_transparent_surface_blends_over_what_is_behind(render_dict):
    C, a = (0.9, 0.3, 0.1), 0.4
    img = render_dict(scene([quad("glass", "g", z=1)], {"g": {"diffuse": list(C), "opacity": a}}))
    want = to8(over([(C, a, inside(0, 0, 1))]))
    assert_close(img, want)
    assert tuple(img[H // 2, W // 2]) == tuple(to8(np.multiply(a, C) + np.multiply(1 - a, BACK)))
    assert tuple(img[2, 2]) == tuple(to8(BACK))           # outside the pane: the backdrop


@pytest.mark.parametrize("shading", ["blinn", "phong", "blinn_vertex"])
def test_lit_transparent_surface_blends_its_shaded_colour(render_dict, shading):
    lights = [{"type": "ambient", "color": [0.1, 0.1, 0.1]},
              {"type": "directional", "direction": [-0.4, -0.3, -1.0], "color": [1, 0.95, 0.9], "intensity": 0.7}]
    mat = {"diffuse": [0.2, 0.5, 0.9], "specular": [0.6, 0.6, 0.6] if "vertex" not in shading else [0, 0, 0],
           "shininess": 12, "opacity": 0.55}
    img = render_dict(scene([quad("glass", "g", z=1, size=3, shading=shading)], {"g": mat}, lights))
    X, Y = pixel_xy()
    P = np.stack([X, Y, np.ones_like(X)], -1)
    C = contract_lighting(P, np.array([0.0, 0.0, 1.0]), EYE, lights, mat, shading.split("_")[0])
    assert C.max() < 1.0                                     # nothing clamps before blending
    assert_close(img, to8(over([(C, 0.55, inside(0, 0, 1.5))])))


def test_closed_transparent_mesh_shows_one_layer(render_dict):
    """A transparent cube draws its front faces only: one layer of a * C over what is behind."""
    C, a = (1.0, 0.8, 0.2), 0.5
    img = render_dict(scene([{"name": "box", "mesh": "cube", "material": "g", "shading": "unlit", "scale": 1.5}],
                            {"g": {"diffuse": list(C), "opacity": a}}))
    assert_close(img, to8(over([(C, a, inside(0, 0, 0.75))])))


# ----------------------------------------------------------------------------- order


STACK_MATS = {"r": {"diffuse": [0.9, 0.1, 0.1], "opacity": 0.5},
              "g": {"diffuse": [0.1, 0.9, 0.2], "opacity": 0.4},
              "b": {"diffuse": [0.1, 0.2, 0.9], "opacity": 0.6},
              "w": {"diffuse": [0.9, 0.9, 0.9], "opacity": 0.3},
              "k": {"diffuse": [0.05, 0.05, 0.05], "opacity": 0.7},
              "solid": {"diffuse": [0.7, 0.5, 0.1]}}


def stack_objects():
    """Transparent quads at three depths overlapping in the middle, an opaque square behind
    the nearest, and two quads at exactly equal distances (x = +-0.4, z = 2) overlapping."""
    return [quad("far", "r", x=-0.4, y=0.3, z=0.2, size=1.6),
            quad("mid", "g", x=0.0, y=0.0, z=0.8, size=1.6),
            quad("near", "b", x=0.4, y=-0.3, z=1.4, size=1.6),
            quad("tie_left", "w", x=-0.4, y=-1.3, z=2.0, size=1.0),
            quad("tie_right", "k", x=0.4, y=-1.3, z=2.0, size=1.0),
            quad("solid", "solid", x=1.3, y=0.6, z=0.5, size=0.8)]


def test_file_order_never_changes_the_image(render_dict):
    objs = stack_objects()
    images = []
    for perm in [(0, 1, 2, 3, 4, 5), (5, 4, 3, 2, 1, 0), (2, 0, 4, 1, 5, 3), (3, 4, 0, 5, 2, 1)]:
        images.append(render_dict(scene([objs[i] for i in perm], STACK_MATS)))
    renamed = [dict(o, name=f"object_{9 - i}") for i, o in enumerate(objs)]    # names play no part
    images.append(render_dict(scene(renamed[::-1], STACK_MATS)))
    unnamed = [{k: v for k, v in o.items() if k != "name"} for o in objs]       # generated names
    images.append(render_dict(scene(unnamed[::-1], STACK_MATS)))
    images.append(render_dict(scene(unnamed, STACK_MATS)))
    for other in images[1:]:
        assert np.array_equal(images[0], other)
    # and it is the far-to-near composite; in the tie both quads blend (no depth writes), in
    # one order or the other
    m = STACK_MATS
    layers = [(m["solid"]["diffuse"], 1.0, inside(1.3, 0.6, 0.4)),
              (m["r"]["diffuse"], 0.5, inside(-0.4, 0.3, 0.8) & ~inside(1.3, 0.6, 0.4)),
              (m["g"]["diffuse"], 0.4, inside(0.0, 0.0, 0.8)),
              (m["b"]["diffuse"], 0.6, inside(0.4, -0.3, 0.8))]
    w = (m["w"]["diffuse"], 0.3, inside(-0.4, -1.3, 0.5))
    k = (m["k"]["diffuse"], 0.7, inside(0.4, -1.3, 0.5))
    wants = [to8(over(layers + [w, k])), to8(over(layers + [k, w]))]
    assert not np.array_equal(*wants)
    assert any(np.abs(images[0] - want).max() <= TOL for want in wants)
    # perspective camera: distances to the bounding-sphere centres decide
    cam = {"position": [0.3, 0.2, 6.0], "target": [0, 0, 0], "fov": 40}
    a = render_dict(scene(objs, STACK_MATS, camera=cam))
    b = render_dict(scene(objs[::-1], STACK_MATS, camera=cam))
    assert np.array_equal(a, b)


@pytest.mark.parametrize("order", list(itertools.permutations(range(4)))[::4])
def test_transparent_objects_never_hide_what_is_behind(render_dict, order):
    """Near one first or far one first, with the opaque square anywhere in the list."""
    objs = stack_objects()[:3] + [stack_objects()[5]]
    img = render_dict(scene([objs[i] for i in order], STACK_MATS))
    mats = STACK_MATS
    layers = [(mats["solid"]["diffuse"], 1.0, inside(1.3, 0.6, 0.4)),       # opaque, at z = 0.5
              (mats["r"]["diffuse"], 0.5, inside(-0.4, 0.3, 0.8) & ~inside(1.3, 0.6, 0.4)),
              (mats["g"]["diffuse"], 0.4, inside(0.0, 0.0, 0.8)),
              (mats["b"]["diffuse"], 0.6, inside(0.4, -0.3, 0.8))]
    assert_close(img, to8(over(layers)))


# ----------------------------------------------------------------------------- textures


def write_png(path, rgba: np.ndarray) -> str:
    mode = "L" if rgba.ndim == 2 else {3: "RGB", 4: "RGBA"}[rgba.shape[-1]]
    Image.fromarray(np.ascontiguousarray(rgba.astype(np.uint8)), mode).save(path)
    return path.name


def test_alpha_cutoff_gives_hard_edges_and_writes_depth(render_dict, tmp_path):
    """An alpha ramp cut at 0.5: each pixel is the texture colour or what is behind, nothing
    between; where the cut-out is drawn it hides a transparent quad behind it (depth written)."""
    rgb = (200, 100, 50)
    tex = np.zeros((4, 64, 4), np.uint8)
    tex[..., :3] = rgb
    tex[..., 3] = np.round(np.linspace(0, 255, 64))                # alpha ramps left to right
    write_png(tmp_path / "ramp.png", tex)
    mats = {"cut": {"diffuse": [1, 1, 1], "texture": "ramp.png", "alpha_cutoff": 0.5},
            "veil": {"diffuse": [0.1, 0.1, 0.9], "opacity": 0.5}}
    objs = [quad("veil", "veil", z=0.0, size=3.0), quad("cut", "cut", z=1.0, size=3.0)]
    img = render_dict(scene(objs, mats))
    assert np.array_equal(img, render_dict(scene(objs[::-1], mats)))
    C = to8(srgb_decode(rgb))
    veiled = to8(0.5 * np.array([0.1, 0.1, 0.9]) + 0.5 * np.array(BACK))
    area = inside(0, 0, 1.5)
    is_cut = (np.abs(img - C) <= 1).all(-1)
    is_veil = (np.abs(img - veiled) <= 1).all(-1)
    assert (is_cut | is_veil)[area].all(), "a pixel between the cut-out colour and the background"
    X, _ = pixel_xy()
    u = (X + 1.5) / 3.0                                           # texture u across the quad
    assert is_cut[area & (u > 0.55)].all() and is_veil[area & (u < 0.45)].all()
    assert not is_cut[~area].any()


def test_png_alpha_multiplies_opacity(render_dict, tmp_path):
    rgb, alpha8 = (180, 60, 220), 128
    tex = np.zeros((4, 4, 4), np.uint8)
    tex[..., :3], tex[..., 3] = rgb, alpha8
    write_png(tmp_path / "half.png", tex)
    mats = {"t": {"diffuse": [1.0, 1.0, 0.5], "texture": "half.png", "opacity": 0.6}}
    img = render_dict(scene([quad("decal", "t", z=1)], mats))
    C = srgb_decode(rgb) * np.array([1.0, 1.0, 0.5])
    assert_close(img, to8(over([(C, 0.6 * alpha8 / 255, inside(0, 0, 1))])))


def write_obj(tmp_path, mtl_lines: list[str], name: str = "pane") -> str:
    (tmp_path / f"{name}.mtl").write_text("\n".join(["newmtl glass", "Kd 0.9 0.2 0.1", *mtl_lines]) + "\n")
    (tmp_path / f"{name}.obj").write_text(
        f"mtllib {name}.mtl\n"
        "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n"
        "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
        "usemtl glass\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n")
    return f"{name}.obj"


def mtl_alpha_cases(tmp_path):
    grey = np.full((4, 4), 64, np.uint8)                       # map_d without alpha: its grey level
    write_png(tmp_path / "grey.png", grey)
    rgba = np.zeros((4, 4, 4), np.uint8)
    rgba[..., :3], rgba[..., 3] = 255, 191                     # map_d with alpha: its alpha channel
    write_png(tmp_path / "mask.png", rgba)
    return {"d": (["d 0.5"], 0.5), "tr": (["Tr 0.25"], 0.75), "d_wins": (["d 0.3", "Tr 0.9"], 0.3),
            "meshlab_tr1": (["Tr 1"], 1.0), "map_d_grey": (["map_d grey.png"], 64 / 255),
            "map_d_alpha": (["d 0.8", "map_d mask.png"], 0.8 * 191 / 255)}


@pytest.mark.parametrize("case", ["d", "tr", "d_wins", "meshlab_tr1", "map_d_grey", "map_d_alpha"])
def test_mtl_opacity_keys(render_dict, tmp_path, case):
    lines, a = mtl_alpha_cases(tmp_path)[case]
    mesh = write_obj(tmp_path, lines)
    img = render_dict(scene([{"name": "pane", "mesh": mesh, "shading": "unlit", "position": [0, 0, 1]}], {}))
    assert_close(img, to8(over([((0.9, 0.2, 0.1), a, inside(0, 0, 1))])))


# ----------------------------------------------------------------------------- fog, opaque


def test_fog_applies_to_the_transparent_colour_before_blending(render_dict):
    fog = {"mode": "linear", "color": [0.7, 0.7, 0.75], "start": 6, "end": 14}
    C, a = (0.9, 0.8, 0.1), 0.5
    img = render_dict(scene([quad("glass", "g", z=1, size=3)], {"g": {"diffuse": list(C), "opacity": a}}, fog=fog))
    X, Y = pixel_xy()
    fogc = np.array(fog["color"])

    def fogged(color, z):
        d = np.sqrt(X ** 2 + Y ** 2 + (EYE[2] - z) ** 2)          # distance, not depth
        f = np.clip((fog["end"] - d) / (fog["end"] - fog["start"]), 0, 1)[..., None]
        return f * np.asarray(color) + (1 - f) * fogc

    behind = fogged(BACK, -1.0)
    front = fogged(C, 1.0)
    want = np.where(inside(0, 0, 1.5)[..., None], a * front + (1 - a) * behind, behind)
    assert_close(img, to8(want))


def test_opaque_materials_keep_their_program_and_bytes(renderer, render_dict, tmp_path):
    """opacity 1 (given or not) and an RGBA texture whose alpha is 255 everywhere stay opaque:
    the same program and state as before transparency existed, the same bytes."""
    tex = np.zeros((4, 4, 4), np.uint8)
    tex[..., :3], tex[..., 3] = (90, 160, 30), 255
    write_png(tmp_path / "solid.png", tex)
    lights = [{"type": "directional", "direction": [-1, -1, -1]}]
    base = {"diffuse": [0.6, 0.4, 0.2], "specular": [0.3, 0.3, 0.3]}
    objs = [quad("a", "m", x=-1, z=1), quad("b", "t", x=1, z=1, shading="blinn"),
            {"name": "c", "mesh": "cube", "material": "m", "position": [0, 1.3, 0], "shading": "phong_vertex"}]
    plain = render_dict(scene(objs, {"m": base, "t": {"texture": "solid.png"}}, lights))
    explicit = render_dict(scene(objs, {"m": {**base, "opacity": 1.0}, "t": {"texture": "solid.png", "opacity": 1}},
                                 lights))
    assert np.array_equal(plain, explicit)
    res = renderer.render(tmp_path / "scene.yaml")
    main = res.renderlist.pass_named("main")
    for item in main.items:
        defines = item.program.define_dict()
        assert not {"TRANSPARENT", "ALPHA_CUTOFF", "HAS_ALPHA_MAP"} & set(defines)
        assert item.state.depth_write and item.state.blend == "none"
        assert not any(name.startswith(("u_opacity", "u_alpha")) for name, _ in item.uniforms)
    assert np.array_equal(res.pixels, plain)


def test_transparent_items_come_last_far_to_near(renderer, render_dict, tmp_path):
    render_dict(scene(stack_objects(), STACK_MATS))
    items = renderer.render(tmp_path / "scene.yaml").renderlist.pass_named("main").items
    kinds = ["T" if ("TRANSPARENT", "1") in it.program.defines else "O" for it in items]
    assert kinds == sorted(kinds, key=lambda k: k == "T") and kinds.count("T") == 5
    transparent = [it for it in items if ("TRANSPARENT", "1") in it.program.defines]
    dist = [float(np.linalg.norm(it.bounds[0, :3] - EYE)) for it in transparent]
    assert dist == sorted(dist, reverse=True)
    assert all(it.instances == 1 and not it.state.depth_write and it.state.blend == "alpha" for it in transparent)
    assert [it.names[0] for it in transparent][:3] == ["far", "mid", "near"]
