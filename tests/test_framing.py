"""Auto-framing (camera.frame, ggl_cli/motion/framing.py) and fit (objects[].fit,
ggl_cli/compile/objects.py): measured in pixels against sizes computed here."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from ggl_cli.assets.library import AssetLibrary
from ggl_cli.compile import compile_frame
from ggl_cli.compile.evaluate import evaluate
from ggl_cli.errors import SceneError
from ggl_cli.motion.framing import DEFAULT_DIRECTION, enclosing_sphere, frame_instant
from ggl_cli.schema.validate import parse_scene_file

ROOT = Path(__file__).resolve().parents[1]
TORUS_KNOT = ROOT / "assets" / "meshes" / "torus_knot.obj"
MATERIALS = {"red": {"diffuse": [1, 0, 0]}, "blue": {"diffuse": [0, 0, 1]}, "green": {"diffuse": [0, 1, 0]}}


def scene(camera, objects, width=96, height=64, **extra):
    return {"ggl": 1, "output": {"width": width, "height": height, "samples": 1}, "camera": camera,
            "materials": MATERIALS, "objects": objects, **extra}


def write(tmp_path, data, name="s.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data, sort_keys=False))
    return p


def render(renderer, tmp_path, data, name="s.yaml"):
    return renderer.render(write(tmp_path, data, name)).pixels.astype(np.int64)


def framed_camera(tmp_path, data):
    parsed = parse_scene_file(write(tmp_path, data))
    return frame_instant(evaluate(parsed, 0.0), parsed, AssetLibrary()).camera


def extent(px, rgb):
    """(rows, columns) spanned by pixels of colour rgb: (first, last) of each, inclusive."""
    mask = np.all(np.abs(px - np.array(rgb)) <= 2, axis=-1)
    ys, xs = np.nonzero(mask)
    assert len(xs), f"no {rgb} pixels"
    return (int(ys.min()), int(ys.max())), (int(xs.min()), int(xs.max()))


def ball(size, position, material="red", name=None):
    """An unlit sphere of diameter ``size``."""
    out = {"mesh": "sphere", "material": material, "shading": "unlit", "position": list(position), "scale": size}
    if name:
        out["name"] = name
    return out


# ---------------------------------------------------------------------- framing

@pytest.mark.parametrize("size, position", [(0.15, [3, -2, 1]), (500, [-800, 300, 2000])])
@pytest.mark.parametrize("width, height", [(96, 64), (48, 80)])
def test_tiny_and_huge_objects_fill_the_view(renderer, tmp_path, size, position, width, height):
    cam = {"frame": "all", "frame_margin": 1.0}
    px = render(renderer, tmp_path, scene(cam, [ball(size, position)], width, height))
    (y0, y1), (x0, x1) = extent(px, (255, 0, 0))
    span = min(width, height)       # the sphere touches the narrower pair of edges
    assert 0.93 * span <= y1 - y0 + 1 <= span and 0.93 * span <= x1 - x0 + 1 <= span
    assert abs((y0 + y1) / 2 - (height - 1) / 2) <= 1 and abs((x0 + x1) / 2 - (width - 1) / 2) <= 1


def test_frame_margin_leaves_room(renderer, tmp_path):
    px = render(renderer, tmp_path, scene({"frame": "all", "frame_margin": 2.0}, [ball(3, [0, 0, 0])]))
    (y0, y1), _ = extent(px, (255, 0, 0))
    assert abs((y1 - y0 + 1) - 64 / 2) <= 2.5       # radius doubled: half the height


def test_frame_list_frames_only_the_named_objects(renderer, tmp_path):
    objs = [ball(1, [0, 0, 0], "red", "near"), ball(1, [30, 0, -30], "blue", "far"),
            {"name": "group", "mesh": "cube", "material": "green", "shading": "unlit", "position": [-40, 0, 0],
             "scale": 0.01, "children": [ball(100, [0, 0, 0], "green", "kid")]}]   # a child counts, scale 0.01
    cam = {"position": [0, 0, 10], "target": [0, 0, 0], "frame": ["near"], "frame_margin": 1.0}
    px = render(renderer, tmp_path, scene(cam, objs))
    (y0, y1), (x0, x1) = extent(px, (255, 0, 0))
    assert 60 <= y1 - y0 + 1 <= 64 and abs((x0 + x1) / 2 - 47.5) <= 1
    cam_all = framed_camera(tmp_path, scene({**cam, "frame": "all"}, objs))
    cam_group = framed_camera(tmp_path, scene({**cam, "frame": ["group"]}, objs))
    assert np.allclose(cam_group.target, [-40, 0, 0])            # the group's child: a diameter 1 ball
    assert np.isclose(np.linalg.norm(np.subtract(cam_group.position, cam_group.target)),
                      0.5 / math.sin(math.radians(25)))
    assert np.linalg.norm(np.subtract(cam_all.position, cam_all.target)) > 50   # all three: far back


def test_framing_keeps_the_view_direction_and_sets_the_distance(tmp_path):
    objs = [ball(2, [1, 2, 3])]
    cam = framed_camera(tmp_path, scene({"position": [0, 5, 0], "target": [4, 5, -3], "frame": "all",
                                         "frame_margin": 1.5, "fov": 30}, objs, 96, 64))
    d = np.subtract(cam.target, cam.position)
    assert np.allclose(cam.target, [1, 2, 3])
    assert np.allclose(d / np.linalg.norm(d), np.array([4, 0, -3]) / 5)
    # half vertical fov 15 degrees is the narrower one at aspect 1.5; radius 1 * margin 1.5
    assert np.isclose(np.linalg.norm(d), 1.5 / math.sin(math.radians(15)))
    default = framed_camera(tmp_path, scene({"frame": "all"}, objs))
    d = np.subtract(default.target, default.position)
    assert np.allclose(d / np.linalg.norm(d), DEFAULT_DIRECTION)
    assert np.allclose(DEFAULT_DIRECTION, np.array([-0.6, -0.45, -1]) / np.linalg.norm([-0.6, -0.45, -1]))


def test_framing_moves_near_and_far_out_of_the_way(tmp_path):
    tiny = framed_camera(tmp_path, scene({"frame": "all", "near": 5, "far": 6}, [ball(0.15, [0, 0, 0])]))
    dist = np.linalg.norm(tiny.position)
    assert tiny.near < dist - 0.075 and tiny.far > dist + 0.075
    huge = framed_camera(tmp_path, scene({"frame": "all"}, [ball(1500, [0, 0, 0])]))
    dist = np.linalg.norm(huge.position)
    assert huge.near == 0.1 and huge.far > dist + 750 > 1000


def test_orthographic_framing_sets_the_view_height(renderer, tmp_path):
    cam = {"type": "orthographic", "position": [0, 0, 1], "frame": "all", "frame_margin": 1.0}
    px = render(renderer, tmp_path, scene(cam, [ball(40, [100, 0, 0])]))
    (y0, y1), (x0, x1) = extent(px, (255, 0, 0))
    assert 62 <= y1 - y0 + 1 <= 64 and 62 <= x1 - x0 + 1 <= 64
    c = framed_camera(tmp_path, scene(cam, [ball(40, [100, 0, 0])], 48, 96))
    assert np.isclose(c.ortho_height, 40 * 2)              # taller than wide: the width fits 40
    assert np.linalg.norm(np.subtract(c.position, c.target)) - 20 > c.near


def test_framing_with_an_orbit_rig_takes_its_direction(tmp_path):
    data = scene({"frame": "all", "frame_margin": 1.0,
                  "rig": {"type": "orbit", "target": [0, 0, 0], "radius": 1, "height": 0, "start": 90}},
                 [ball(4, [0, 1, 0])])
    cam = framed_camera(tmp_path, data)
    assert np.allclose(cam.target, [0, 1, 0])
    assert np.allclose(cam.position, [2 / math.sin(math.radians(25)), 1, 0])   # on +X, the rig's side


def test_enclosing_sphere_contains_every_sphere():
    rng = np.random.default_rng(3)
    sp = np.concatenate([rng.normal(size=(50, 3)) * 10, rng.uniform(0.1, 3, (50, 1))], axis=1)
    c, r = enclosing_sphere(sp)
    assert (np.linalg.norm(sp[:, :3] - c, axis=1) + sp[:, 3] <= r + 1e-9).all()
    c1, r1 = enclosing_sphere(sp[::-1])
    assert np.allclose(c, c1) and r == r1                  # the file's order does not matter


def test_frame_of_an_unknown_object_is_an_error(tmp_path):
    with pytest.raises(SceneError, match="nope"):
        parse_scene_file(write(tmp_path, scene({"frame": ["nope"]}, [ball(1, [0, 0, 0], name="a")])))


def test_frame_without_objects_still_renders(renderer, tmp_path):
    px = render(renderer, tmp_path, scene({"frame": "all"}, []))
    assert px.max() == 0


# ---------------------------------------------------------------------- fit

def obj_box(path: Path, lo, hi) -> Path:
    """An OBJ of the box lo..hi (12 triangles)."""
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    v = [(x, y, z) for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)]
    faces = [(1, 2, 4, 3), (5, 7, 8, 6), (1, 5, 6, 2), (3, 4, 8, 7), (1, 3, 7, 5), (2, 6, 8, 4)]
    lines = [f"v {x} {y} {z}" for x, y, z in v] + [f"f {a} {b} {c} {d}" for a, b, c, d in faces]
    path.write_text("\n".join(lines) + "\n")
    return path


#: orthographic, from +Z, 16 pixels a unit: x = -2..2 is columns 0..63, y = 3..-1 rows 0..63
SIDE = {"type": "orthographic", "position": [0, 1, 10], "target": [0, 1, 0], "ortho_height": 4}


def px_rows(y_top, y_bottom):
    """The pixel rows a shape spanning y_bottom..y_top covers under SIDE (first, last)."""
    return round((3 - y_top) * 16), round((3 - y_bottom) * 16) - 1


def px_cols(x_left, x_right):
    return round((x_left + 2) * 16), round((x_right + 2) * 16) - 1


def near(got, want, tol=1):
    return all(abs(a - b) <= tol for a, b in zip(got, want))


def test_fit_bottom_stands_the_mesh_on_the_ground(renderer, tmp_path):
    obj_box(tmp_path / "tall.obj", (5, 7, -2), (6, 10, -1.5))        # 1 x 3 x 0.5, far from the origin
    objs = [{"mesh": "tall.obj", "material": "red", "shading": "unlit", "fit": {"size": 2, "align": "bottom"}}]
    px = render(renderer, tmp_path, scene(SIDE, objs, 64, 64))
    rows, cols = extent(px, (255, 0, 0))
    assert near(rows, px_rows(2, 0)) and near(cols, px_cols(-1 / 3, 1 / 3))     # 2 high, 2/3 wide, on y = 0


def test_fit_center_and_none(renderer, tmp_path):
    obj_box(tmp_path / "tall.obj", (0.5, 0, -0.25), (1.5, 3, 0.25))
    centre = {"mesh": "tall.obj", "material": "red", "shading": "unlit", "position": [0, 1, 0],
              "fit": {"size": 2, "align": "center"}}
    px = render(renderer, tmp_path, scene(SIDE, [centre], 64, 64))
    rows, cols = extent(px, (255, 0, 0))
    assert near(rows, px_rows(2, 0)) and near(cols, px_cols(-1 / 3, 1 / 3))
    none = {**centre, "position": [-1, 0, 0], "fit": {"size": 2, "align": "none"}}   # the origin stays put
    px = render(renderer, tmp_path, scene(SIDE, [none], 64, 64), name="b.yaml")
    rows, cols = extent(px, (255, 0, 0))
    assert near(rows, px_rows(2, 0)) and near(cols, px_cols(-1 + 1 / 3, -1 + 1))


def obj_bounds(path: Path) -> tuple[np.ndarray, np.ndarray]:
    vs = np.array([[float(x) for x in line.split()[1:4]] for line in path.read_text().splitlines()
                   if line.startswith("v ")])
    return vs.min(axis=0), vs.max(axis=0)


def test_fit_an_obj(renderer, tmp_path):
    lo, hi = obj_bounds(TORUS_KNOT)
    ext = hi - lo
    s = 2 / ext.max()
    objs = [{"mesh": str(TORUS_KNOT), "material": "red", "shading": "unlit", "fit": {"size": 2, "align": "bottom"}}]
    px = render(renderer, tmp_path, scene(SIDE, objs, 64, 64))
    rows, cols = extent(px, (255, 0, 0))
    assert near(rows, px_rows(ext[1] * s, 0)) and near(cols, px_cols(-ext[0] * s / 2, ext[0] * s / 2))
    assert max(ext[0], ext[1]) * s > 1.9            # the knot's largest extent is in the image plane


def test_fit_keeps_the_children_in_the_unfitted_frame(renderer, tmp_path):
    obj_box(tmp_path / "tall.obj", (5, 7, -2), (6, 10, -1.5))
    child = {"name": "kid", "mesh": "cube", "material": "blue", "shading": "unlit", "position": [1.5, 0.5, 0],
             "scale": 0.5}
    parent = {"name": "p", "mesh": "tall.obj", "material": "red", "shading": "unlit", "position": [-1, 0, 0],
              "fit": {"size": 2, "align": "bottom"}, "children": [child]}
    px = render(renderer, tmp_path, scene(SIDE, [parent], 64, 64))
    rows, cols = extent(px, (255, 0, 0))
    assert near(rows, px_rows(2, 0)) and near(cols, px_cols(-1 - 1 / 3, -1 + 1 / 3))
    rows, cols = extent(px, (0, 0, 255))               # the child: at (0.5, 0.5), half a unit wide
    assert near(rows, px_rows(0.75, 0.25)) and near(cols, px_cols(0.25, 0.75))
    # the object's own scale multiplies after the fit, and its children's frame too
    parent = {**parent, "position": [-1, 0, 0], "scale": 0.5}
    px = render(renderer, tmp_path, scene(SIDE, [parent], 64, 64), name="b.yaml")
    rows, cols = extent(px, (255, 0, 0))
    assert near(rows, px_rows(1, 0)) and near(cols, px_cols(-1 - 1 / 6, -1 + 1 / 6))
    rows, cols = extent(px, (0, 0, 255))               # (-1 + 0.75, 0.25), a quarter unit wide
    assert near(rows, px_rows(0.375, 0.125)) and near(cols, px_cols(-0.375, -0.125))


def test_fit_moves_the_culling_sphere_and_shadow_casters(tmp_path):
    obj_box(tmp_path / "far.obj", (99, -0.5, -0.5), (101, 0.5, 0.5))    # 2 x 1 x 1 around x = 100
    objs = [{"name": "box", "mesh": "far.obj", "fit": {"size": 1, "align": "center"}, "position": [0, 0.5, 0]}]
    data = scene({"position": [0, 2, 5]}, objs, ground={"size": 10},
                 lights=[{"type": "directional", "direction": [0, -1, 0], "shadow": True}])
    rl = compile_frame(parse_scene_file(write(tmp_path, data)), AssetLibrary())
    assert "box" in rl.drawn_names() and not rl.culled          # unfitted, its sphere is 100 units away
    main = [p for p in rl.passes if p.data is not None and any("box" in it.names for it in p.items)]
    item = next(it for p in main for it in p.items if "box" in it.names)
    assert np.allclose(item.bounds[0], [0, 0.5, 0, math.sqrt(1.5) / 2], atol=1e-6)  # half the box's diagonal
    model = item.transforms[0].astype(np.float64)
    assert np.allclose(model @ [100, 0.5, 0.5, 1], [0, 0.75, 0.25, 1], atol=1e-5)
    shadow = [p for p in rl.passes if "shadow" in p.name]
    assert shadow and any("box" in it.names for p in shadow for it in p.items)


def test_scenes_without_fit_compile_as_before(tmp_path):
    objs = [{"name": "a", "mesh": "cube", "position": [1, 0, 0], "scale": [1, 2, 3],
             "children": [{"name": "b", "mesh": "sphere", "position": [0, 1, 0]}]}]
    rl = compile_frame(parse_scene_file(write(tmp_path, scene({"position": [0, 2, 8]}, objs))), AssetLibrary())
    items = {n: it for p in rl.passes for it in p.items for n in it.names}
    assert np.allclose(items["b"].bounds[0], [1, 2, 0, 0.5 * 3], atol=1e-6)
