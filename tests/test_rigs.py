"""Camera rigs (ggl_cli/motion/rigs.py): orbit, path, follow and first person, checked against
their formulas computed here and, where it shows, in pixels."""

from __future__ import annotations

import math
from itertools import pairwise

import numpy as np
import pytest
import yaml

from ggl_cli.compile.camera import camera_data
from ggl_cli.compile.evaluate import collect, evaluate, frame_time
from ggl_cli.motion.rigs import camera_at
from ggl_cli.schema import models as m
from ggl_cli.schema.validate import parse_scene_file

RED = {"diffuse": [1, 0, 0]}
BLUE = {"diffuse": [0, 0, 1]}
GREEN = {"diffuse": [0, 1, 0]}


def scene(camera, objects=(), animation=None, width=64, height=48):
    out = {"ggl": 1, "output": {"width": width, "height": height, "samples": 1}, "camera": camera,
           "materials": {"red": RED, "blue": BLUE, "green": GREEN}, "objects": list(objects)}
    if animation:
        out["animation"] = animation
    return out


def parse(tmp_path, data, name="s.yaml"):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data, sort_keys=False))
    return parse_scene_file(p)


def camera_of(parsed, frame):
    return evaluate(parsed, frame_time(parsed.scene, frame), frame).camera


def render(renderer, tmp_path, data, frame=0, name="s.yaml"):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data, sort_keys=False))
    return renderer.render(p, frame=frame).pixels.astype(np.int64)


def is_(px, rgb):
    return bool(np.all(np.abs(px - np.array(rgb)) <= 2))


def unit(v):
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v)


def view_dir(cam):
    return unit(np.subtract(cam.target, cam.position))


# ---------------------------------------------------------------------- orbit

ORBIT = {"type": "orbit", "target": [1, 0.5, -2], "radius": 4, "height": 1.5, "turns": 2, "start": 30}


def test_orbit_position_is_the_formula_at_every_frame(tmp_path):
    parsed = parse(tmp_path, scene({"rig": ORBIT}, animation={"fps": 10, "frames": 20}))
    for i in range(20):
        cam = camera_of(parsed, i)
        a = math.radians(30 + 360 * 2 * (i / 10) / 2.0)        # clip = 20 frames / 10 fps
        want = np.array([1 + 4 * math.sin(a), 0.5 + 1.5, -2 + 4 * math.cos(a)])
        assert np.allclose(cam.position, want, atol=1e-9), i
        assert np.allclose(cam.target, [1, 0.5, -2])
        assert tuple(cam.up) == (0, 1, 0)


def test_orbit_without_animation_is_the_start_angle(tmp_path):
    parsed = parse(tmp_path, scene({"rig": {"type": "orbit", "radius": 3, "height": 0, "start": 90}}))
    assert np.allclose(camera_of(parsed, 0).position, [3, 0, 0], atol=1e-12)   # 90 degrees: on +X


TWO_TONE = [{"name": "front", "mesh": "cube", "material": "red", "shading": "unlit", "position": [0, 0, 0.5]},
            {"name": "back", "mesh": "cube", "material": "blue", "shading": "unlit", "position": [0, 0, -0.5]}]


def test_orbit_sees_opposite_sides_at_frame_0_and_halfway(renderer, tmp_path):
    data = scene({"fov": 40, "rig": {"type": "orbit", "radius": 6, "height": 0, "turns": 1}}, TWO_TONE,
                 animation={"fps": 8, "frames": 8})
    first = render(renderer, tmp_path, data, 0)
    half = render(renderer, tmp_path, data, 4)
    quarter = render(renderer, tmp_path, data, 2)
    assert is_(first[24, 32], (255, 0, 0))           # from +Z: the red front
    assert is_(half[24, 32], (0, 0, 255))            # from -Z: the blue back
    # a quarter turn (counter-clockwise seen from above) is on +X: +Z on the left of the image
    assert is_(quarter[24, 26], (255, 0, 0)) and is_(quarter[24, 38], (0, 0, 255))


# ---------------------------------------------------------------------- path

def polyline_point(points, s):
    """The point at arc length s of the polyline, walking it here."""
    pts = [np.array(p, np.float64) for p in points]
    for a, b in pairwise(pts):
        seg = np.linalg.norm(b - a)
        if s <= seg + 1e-12:
            return a + (b - a) * (s / seg), unit(b - a)
        s -= seg
    return pts[-1], unit(pts[-1] - pts[-2])


def test_open_path_moves_at_constant_speed(tmp_path):
    points = [[0, 1, 0], [2.5, 1, 0], [2.5, 1, -1.5], [2.5, 3, -1.5]]   # segments 2.5, 1.5, 2: length 6
    parsed = parse(tmp_path, scene({"rig": {"type": "path", "points": points}},
                                   animation={"fps": 12, "frames": 7}))
    for i in range(7):      # frame i of 7 has covered i / 6 of the length: arc length i
        cam = camera_of(parsed, i)
        want, _ = polyline_point(points, i)
        assert np.allclose(cam.position, want, atol=1e-9), i
        # looking along the segment it is on (frame 4 sits exactly on the second corner: the next one)
        assert np.allclose(view_dir(cam), polyline_point(points, min(i + 1e-9, 6))[1], atol=1e-6), i
    assert np.allclose(camera_of(parsed, 6).position, points[-1])
    assert np.allclose(camera_of(parsed, 30).position, points[-1])        # held after the clip
    # the last segment is vertical: the camera still has an up it can use
    last = camera_of(parsed, 6)
    assert np.allclose(view_dir(last), [0, 1, 0])
    assert np.linalg.norm(np.cross(view_dir(last), last.up)) > 0.5
    assert np.isfinite(camera_data(last, 64, 48).view).all()


def test_path_looks_at_a_target_when_given(tmp_path):
    rig = {"type": "path", "points": [[-4, 1, 5], [4, 1, 5]], "target": [0, 0, 0]}
    parsed = parse(tmp_path, scene({"rig": rig}, animation={"fps": 4, "frames": 5}))
    cam = camera_of(parsed, 1)
    assert np.allclose(cam.position, [-2, 1, 5])
    assert np.allclose(cam.target, [0, 0, 0])


def test_closed_path_wraps_through_the_closing_segment(tmp_path):
    square = [[0, 0, 0], [2, 0, 0], [2, 0, -2], [0, 0, -2]]      # a loop of 8 with the way back
    parsed = parse(tmp_path, scene({"rig": {"type": "path", "points": square, "closed": True}},
                                   animation={"fps": 4, "frames": 8}))
    loop = square + [square[0]]
    for i in range(8):
        cam = camera_of(parsed, i)
        assert np.allclose(cam.position, polyline_point(loop, i)[0], atol=1e-9), i
        assert np.allclose(view_dir(cam), polyline_point(loop, i + 1e-9)[1], atol=1e-9), i   # corners: the next
    assert np.allclose(camera_of(parsed, 7).position, [0, 0, -1])          # on the way back
    assert np.allclose(view_dir(camera_of(parsed, 7)), [0, 0, 1])
    assert np.allclose(camera_of(parsed, 8).position, [0, 0, 0], atol=1e-9)   # after the clip: wrapped
    assert np.allclose(camera_of(parsed, 9).position, [0.25 * 4, 0, 0], atol=1e-9)


def test_one_frame_path_is_at_its_first_point(tmp_path):
    parsed = parse(tmp_path, scene({"rig": {"type": "path", "points": [[1, 2, 3], [4, 2, 3]]}}))
    cam = camera_of(parsed, 0)
    assert np.allclose(cam.position, [1, 2, 3]) and np.allclose(view_dir(cam), [1, 0, 0])


# ---------------------------------------------------------------------- follow

def test_follow_offset_is_in_the_objects_frame_without_its_scale(tmp_path):
    objs = [{"name": "base", "mesh": "cube", "position": [1, 0, 0], "rotation": [0, 90, 0], "scale": 3,
             "children": [{"name": "car", "mesh": "cube", "position": [0, 0, 1], "scale": [1, 2, 5]}]}]
    rig = {"type": "follow", "object": "car", "offset": [0, 2, -6], "look_offset": [0, 1, 0]}
    parsed = parse(tmp_path, scene({"rig": rig}, objs))
    cam = camera_of(parsed, 0)
    # car's origin: (1,0,0) + Ry(90) * 3 * (0,0,1) = (1,0,0) + 3 * (1,0,0) = (4, 0, 0); Ry(90): z -> x, x -> -z
    ry = np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0]], np.float64)
    origin = np.array([4.0, 0, 0])
    assert np.allclose(cam.position, origin + ry @ [0, 2, -6], atol=1e-9)     # (-2, 2, 0)
    assert np.allclose(cam.target, origin + ry @ [0, 1, 0], atol=1e-9)


def test_follow_tracks_a_moving_object(tmp_path):
    objs = [{"name": "car", "mesh": "cube", "position": [5, 0, 2], "rotation": [0, 30, 0]}]
    parsed = parse(tmp_path, scene({"rig": {"type": "follow", "object": "car"}}, objs))
    table = collect(parsed)
    cam0 = camera_at(parsed.scene.camera, 0.0, None, table)
    moved = type(table)(**{**table.__dict__, "position": np.array([[-3.0, 1.0, 7.0]])})
    cam1 = camera_at(parsed.scene.camera, 0.0, None, moved)
    assert np.allclose(np.subtract(cam1.position, cam0.position), [-8, 1, 5])
    assert np.allclose(cam1.target, [-3, 1, 7])


def centroid(px, rgb):
    mask = np.all(np.abs(px - np.array(rgb)) <= 2, axis=-1)
    ys, xs = np.nonzero(mask)
    assert len(xs) > 20, "the object is not in view"
    return xs.mean(), ys.mean()


@pytest.mark.parametrize("where", [([4, 0, -3], 0), ([-6, 2, 5], 135)])
def test_follow_keeps_the_object_at_the_image_centre(renderer, tmp_path, where):
    position, yaw = where
    objs = [{"name": "car", "mesh": "sphere", "material": "red", "shading": "unlit", "position": position,
             "rotation": [0, yaw, 0]},
            {"name": "post", "mesh": "cube", "material": "blue", "shading": "unlit", "position": [0, 0, 0]}]
    data = scene({"fov": 40, "rig": {"type": "follow", "object": "car", "offset": [0, 1, -4]}}, objs)
    cx, cy = centroid(render(renderer, tmp_path, data), (255, 0, 0))
    assert abs(cx - 31.5) < 0.75 and abs(cy - 23.5) < 0.75


def test_follow_of_a_missing_object_is_an_error(tmp_path):
    from ggl_cli.errors import SceneError
    with pytest.raises(SceneError, match="nope"):
        parse(tmp_path, scene({"rig": {"type": "follow", "object": "nope"}}, TWO_TONE))
    table = collect(parse(tmp_path, scene({"position": [0, 0, 5]}, TWO_TONE)))
    with pytest.raises(SceneError, match="nope"):           # rigs.py's own check (a table without it)
        camera_at(m.Camera(rig={"type": "follow", "object": "nope"}), 0.0, None, table)


# ---------------------------------------------------------------------- first person

@pytest.mark.parametrize("yaw, pitch", [(0, 0), (90, 0), (-90, 0), (180, 0), (30, 20), (200, -60)])
def test_first_person_direction_is_the_formula(yaw, pitch):
    cam = camera_at(m.Camera(rig={"type": "first_person", "position": [1, 2, 3], "yaw": yaw, "pitch": pitch}),
                    0.0, None, None)
    y, p = math.radians(yaw), math.radians(pitch)
    # right-handed about +Y from -Z, then up by the pitch
    want = np.array([-math.sin(y) * math.cos(p), math.sin(p), -math.cos(y) * math.cos(p)])
    assert np.allclose(cam.position, [1, 2, 3])
    assert np.allclose(view_dir(cam), want, atol=1e-12)


def test_first_person_yaw_90_looks_down_minus_x(renderer, tmp_path):
    objs = [{"name": "west", "mesh": "cube", "material": "red", "shading": "unlit", "position": [-5, 1.7, 0]},
            {"name": "north", "mesh": "cube", "material": "blue", "shading": "unlit", "position": [0, 1.7, -5]},
            {"name": "east", "mesh": "cube", "material": "green", "shading": "unlit", "position": [5, 1.7, 0]}]
    cam = {"fov": 40, "rig": {"type": "first_person", "position": [0, 1.7, 0], "yaw": 90}}
    assert is_(render(renderer, tmp_path, scene(cam, objs))[24, 32], (255, 0, 0))
    cam["rig"]["yaw"] = 0
    assert is_(render(renderer, tmp_path, scene(cam, objs), name="b.yaml")[24, 32], (0, 0, 255))


def test_first_person_yaw_track_turns_the_camera(tmp_path):
    anim = {"fps": 4, "frames": 5, "tracks": [{"target": "camera.rig.yaw", "keys": [[0, 0], [1, 90]]}]}
    parsed = parse(tmp_path, scene({"rig": {"type": "first_person"}}, animation=anim))
    assert np.allclose(view_dir(camera_of(parsed, 0)), [0, 0, -1], atol=1e-12)
    assert np.allclose(view_dir(camera_of(parsed, 2)), unit([-1, 0, -1]), atol=1e-12)
    assert np.allclose(view_dir(camera_of(parsed, 4)), [-1, 0, 0], atol=1e-12)


# ---------------------------------------------------------------------- up never parallel

@pytest.mark.parametrize("camera", [
    m.Camera(rig={"type": "orbit", "radius": 1e-9, "height": 5}),
    m.Camera(rig={"type": "orbit", "radius": 1e-9, "height": -5, "start": 40}),
    m.Camera(rig={"type": "path", "points": [[0, 0, 0], [0, 5, 0]]}),
    m.Camera(rig={"type": "path", "points": [[0, 5, 0], [0, 0, 0]]}),
    m.Camera(rig={"type": "path", "points": [[1, 1, 1], [1, 1, 1]]}),
    m.Camera(rig={"type": "first_person", "pitch": 89}),
])
def test_up_is_never_parallel_to_the_view(camera):
    cam = camera_at(camera, 0.0, None, None)
    d = np.subtract(cam.target, cam.position)
    assert np.linalg.norm(d) > 0
    assert np.linalg.norm(np.cross(unit(d), cam.up)) > 1e-3
    m.Camera.model_validate(cam.model_dump())          # passes the camera's own checks
    assert np.isfinite(camera_data(cam, 64, 48).view).all()


def test_pitch_90_from_a_track_still_has_an_up():
    rig = m.FirstPersonRig(type="first_person", yaw=90).model_copy(update={"pitch": 90.0})
    cam = camera_at(m.Camera(rig=rig), 0.0, None, None)
    assert np.allclose(view_dir(cam), [0, 1, 0], atol=1e-12)
    assert np.allclose(cam.up, [-1, 0, 0], atol=1e-12)         # the heading: yaw 90 faces -X


def test_without_a_rig_the_camera_is_unchanged():
    cam = m.Camera(position=(1, 2, 3))
    assert camera_at(cam, 1.5, None, None) is cam
