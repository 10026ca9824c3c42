"""Frustum culling at compile time (no GPU) and its effect on the image (none)."""

from __future__ import annotations

import numpy as np
import yaml

from ggl_cli.assets.library import AssetLibrary
from ggl_cli.compile import compile_frame
from ggl_cli.compile.camera import camera_data
from ggl_cli.compile.culling import frustum_planes, spheres_visible
from ggl_cli.schema import models as m
from ggl_cli.schema.validate import parse_scene_file


def scene(objects, camera=None):
    return {"ggl": 1, "output": {"width": 64, "height": 48, "samples": 1},
            "camera": camera or {"position": [0, 0, 5], "target": [0, 0, 0], "fov": 50, "far": 50},
            "lights": [{"type": "directional", "direction": [0, -1, -1]}], "objects": objects}


def compile_dict(tmp_path, data, name="s.yaml"):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data))
    parsed = parse_scene_file(p)
    return parsed, compile_frame(parsed, AssetLibrary())


INSIDE = [{"name": "centre", "mesh": "cube"}, {"name": "left", "mesh": "sphere", "position": [-1.5, 0, 0]}]
OUTSIDE = [
    {"name": "behind", "mesh": "cube", "position": [0, 0, 10]},
    {"name": "far_left", "mesh": "cube", "position": [-30, 0, 0]},
    {"name": "above", "mesh": "sphere", "position": [0, 20, -5]},
    {"name": "beyond_far", "mesh": "cube", "position": [0, 0, -60]},
    {"name": "parent_out", "mesh": "cube", "position": [50, 0, 0],
     "children": [{"name": "child_in", "mesh": "cube", "position": [-50, 0, 0]}]},
]


def test_outside_objects_absent_from_renderlist(tmp_path):
    _, rl = compile_dict(tmp_path, scene(INSIDE + OUTSIDE))
    drawn = rl.drawn_names()
    assert drawn == {"centre", "left", "child_in"}
    assert {c.name for c in rl.culled} == {"behind", "far_left", "above", "beyond_far", "parent_out"}


def test_straddling_object_is_kept(tmp_path):
    # centre just outside the left plane but radius reaching in
    cam = camera_data(m.Camera(position=(0, 0, 5)), 64, 48)
    planes = frustum_planes(cam.view_projection)
    half_w = 5 * np.tan(np.radians(25)) * 64 / 48
    assert spheres_visible(planes, [[-half_w - 0.3, 0, 0, 0.5]])[0]
    assert not spheres_visible(planes, [[-half_w - 0.8, 0, 0, 0.5]])[0]


def test_children_compose_parent_times_child(tmp_path):
    objs = [{"name": "p", "mesh": "cube", "position": [1, 0, 0], "rotation": [0, 90, 0], "scale": 2,
             "children": [{"name": "c", "mesh": "cube", "position": [1, 0, 0]}]}]
    _, rl = compile_dict(tmp_path, scene(objs))
    by_name = {n: it.transforms[i] for it in rl.passes[0].items for i, n in enumerate(it.names)}
    child = by_name["c"].astype(np.float64)
    # the child's origin: parent translate (1,0,0) + R_y(90) * 2 * (1,0,0) = (1, 0, -2)
    assert np.allclose(child @ [0, 0, 0, 1], [1, 0, -2, 1], atol=1e-6)
    assert np.allclose(child[:3, :3], by_name["p"][:3, :3], atol=1e-6)


def test_culling_does_not_change_the_image(tmp_path, renderer):
    a = tmp_path / "a.yaml"
    b = tmp_path / "b.yaml"
    a.write_text(yaml.safe_dump(scene(INSIDE)))
    b.write_text(yaml.safe_dump(scene(INSIDE + OUTSIDE[:4])))
    ra, rb = renderer.render(a), renderer.render(b)
    assert len(rb.renderlist.culled) == 4 and rb.stats.culled == 4
    assert ra.pixels.tobytes() == rb.pixels.tobytes()
    assert ra.pixels.max() > 0


def test_identical_objects_batch_into_one_instanced_draw(tmp_path):
    objs = [{"name": f"c{i}", "mesh": "cube", "position": [i * 0.1 - 1, 0, 0], "scale": 0.05} for i in range(20)]
    _, rl = compile_dict(tmp_path, scene(objs))
    items = rl.passes[0].items
    assert len(items) == 1 and items[0].instances == 20


def test_opaque_sorted_by_program_then_near_to_far(tmp_path):
    objs = [{"name": "far", "mesh": "cube", "material": "a", "position": [0, 0, -8]},
            {"name": "near", "mesh": "sphere", "material": "a", "position": [0, 0, 2]},
            {"name": "unlit", "mesh": "cube", "shading": "unlit", "position": [0, 0, 0]}]
    data = scene(objs)
    data["materials"] = {"a": {"diffuse": [1, 0, 0]}, "b": {"diffuse": [0, 1, 0]}}
    _, rl = compile_dict(tmp_path, data)
    names = [it.names[0] for it in rl.passes[0].items]
    lit = [n for n in names if n != "unlit"]
    assert lit == ["near", "far"]                      # same program and material: near to far
    assert names.index("unlit") in (0, len(names) - 1)   # programs are not interleaved


def test_rotation_order_is_x_then_y_then_z(tmp_path):
    """R = Rz Ry Rx: with rotation [90, 90, 0], +Y goes to +Z (about X), then to +X (about Y)."""
    _, rl = compile_dict(tmp_path, scene([{"name": "r", "mesh": "cube", "rotation": [90, 90, 0]}]))
    m = rl.passes[0].items[0].transforms[0].astype(np.float64)
    assert np.allclose(m[:3, :3] @ [0, 1, 0], [1, 0, 0], atol=1e-6)
    _, rl = compile_dict(tmp_path, scene([{"name": "r", "mesh": "cube", "rotation": [0, 90, 90]}]), "b.yaml")
    m = rl.passes[0].items[0].transforms[0].astype(np.float64)
    # +X: about Y (90) -> -Z, about Z (90) stays -Z
    assert np.allclose(m[:3, :3] @ [1, 0, 0], [0, 0, -1], atol=1e-6)
