"""Animation tracks (CONTRACT.md, "Animation and sequences"): interpolation against formulas
written out here, motion seen in pixels (an orthographic camera: a cube's centroid at the
interpolated position, projected, within half a pixel), every kind of target changing the
image as its value says, and bad tracks exiting 2 at their line with a did-you-mean."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from ggl_cli.compile.evaluate import evaluate, frame_count
from ggl_cli.motion import tracks as tr
from ggl_cli.schema.validate import parse_scene_file


def parsed(tmp_path: Path, scene: dict, name: str = "s.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(scene, sort_keys=False))
    return parse_scene_file(path)


def base(tracks: list, frames: int = 48, fps: float = 24.0, **more) -> dict:
    return {"ggl": 1, "output": {"width": 101, "height": 61, "samples": 1, "color_space": "linear"},
            "camera": {"type": "orthographic", "position": [0, 0, 10], "target": [0, 0, 0], "ortho_height": 6},
            "lights": [{"name": "amb", "type": "ambient", "color": [1, 1, 1]}],
            "materials": {"m": {"diffuse": [1, 1, 1]}},
            "objects": [{"name": "box", "mesh": "cube", "material": "m", "shading": "unlit", "scale": 0.5}],
            "animation": {"fps": fps, "frames": frames, "tracks": tracks}, **more}


def value(tmp_path, track: dict, t: float, key=lambda inst: inst.objects.position[0]):
    return np.asarray(key(evaluate(parsed(tmp_path, base([track], frames=96)), t)), np.float64)


# -- interpolation -----------------------------------------------------------------------------

def test_linear_interpolates_each_component(tmp_path):
    track = {"target": "objects.box.position", "keys": [[0, [0, 0, 0]], [1, [2, -1, 4]], [2, [2, 1, 0]]]}
    for t, expect in ((0.25, [0.5, -0.25, 1]), (1.0, [2, -1, 4]), (1.5, [2, 0, 2])):
        np.testing.assert_allclose(value(tmp_path, track, t), expect, atol=1e-12)


def test_before_the_first_and_after_the_last_key_the_value_holds(tmp_path):
    track = {"target": "objects.box.position", "keys": [[0.5, [1, 0, 0]], [1.0, [3, 0, 0]]]}
    np.testing.assert_allclose(value(tmp_path, track, 0.0), [1, 0, 0])
    np.testing.assert_allclose(value(tmp_path, track, 2.0), [3, 0, 0])


def test_step_holds_each_key_until_the_next(tmp_path):
    track = {"target": "objects.box.position", "keys": [[0, [0, 0, 0]], [1, [5, 0, 0]], [1.5, [7, 0, 0]]],
             "interpolation": "step"}
    for t, x in ((0.0, 0), (0.99, 0), (1.0, 5), (1.49, 5), (1.5, 7), (2.0, 7)):
        assert value(tmp_path, track, t)[0] == x, t


def test_smooth_eases_in_and_out_of_a_two_key_track(tmp_path):
    track = {"target": "objects.box.position", "keys": [[0, [0, 0, 0]], [2, [4, 0, 0]]], "interpolation": "smooth"}
    x = lambda t: value(tmp_path, track, t)[0]          # noqa: E731
    eps = 1e-3
    assert abs(x(eps) - x(0)) / eps < 1e-2               # zero velocity at both ends
    assert abs(x(2) - x(2 - eps)) / eps < 1e-2
    assert x(1.0) == pytest.approx(2.0)                  # symmetric
    assert x(0.5) == pytest.approx(4 * (3 * 0.25 ** 2 - 2 * 0.25 ** 3))   # the smoothstep Hermite


def test_smooth_has_continuous_velocity_through_inner_keys(tmp_path):
    track = {"target": "objects.box.position", "keys": [[0, [0, 0, 0]], [1, [1, 0, 0]], [3, [5, 0, 0]]],
             "interpolation": "smooth"}
    x = lambda t: value(tmp_path, track, t)[0]          # noqa: E731
    eps = 1e-4
    left, right = (x(1) - x(1 - eps)) / eps, (x(1 + eps) - x(1)) / eps
    assert left == pytest.approx(right, rel=1e-2)
    assert left == pytest.approx((5 - 0) / (3 - 0), rel=1e-2)      # Catmull-Rom slope at the inner key


def test_linear_rotation_passes_45_at_the_midpoint_and_360_is_a_full_turn(tmp_path):
    rot = lambda track, t: value(tmp_path, track, t, key=lambda i: i.objects.rotation[0])  # noqa: E731
    assert rot({"target": "objects.box.rotation", "keys": [[0, [0, 0, 0]], [2, [0, 90, 0]]]}, 1.0)[1] == 45
    assert rot({"target": "objects.box.rotation", "keys": [[0, [0, 0, 0]], [2, [0, 360, 0]]]}, 1.0)[1] == 180


def test_slerp_turns_the_short_way(tmp_path):
    track = {"target": "objects.box.rotation", "keys": [[0, [0, 0, 0]], [2, [0, 350, 0]]], "interpolation": "slerp"}
    np.testing.assert_allclose(value(tmp_path, track, 1.0, key=lambda i: i.objects.rotation[0]), [0, -5, 0],
                               atol=1e-9)


def test_slerp_of_general_orientations_matches_the_quaternion_formula():
    a, b = np.array([10.0, 20.0, 30.0]), np.array([-40.0, 80.0, 5.0])
    qa, qb = tr.quaternion(a), tr.quaternion(b)
    for u in (0.0, 0.3, 1.0):
        e = tr.INTERPOLATE["slerp"](np.array([0.0, 1.0]), np.stack([a, b]), 0, u)
        q = tr.quaternion(e)
        theta = math.acos(abs(float(np.dot(qa, qb))))
        sign = 1.0 if np.dot(qa, qb) >= 0 else -1.0
        expect = (math.sin((1 - u) * theta) * qa + math.sin(u * theta) * sign * qb) / math.sin(theta)
        assert min(np.abs(q - expect).max(), np.abs(q + expect).max()) < 1e-9


def test_euler_round_trip():
    rng = np.random.default_rng(3)
    for e in rng.uniform(-80, 80, (50, 3)):
        np.testing.assert_allclose(tr.euler(tr.quaternion(e)), e, atol=1e-9)


# -- motion in pixels ----------------------------------------------------------------------------

def centroid(pixels: np.ndarray) -> tuple[float, float]:
    ys, xs = np.nonzero(pixels[..., 0] > 127)
    return float(xs.mean()) + 0.5, float(ys.mean()) + 0.5


@pytest.mark.parametrize("interpolation", ["linear", "step", "smooth"])
def test_a_cube_follows_its_track_on_screen(renderer, tmp_path, interpolation):
    keys = [[0, [-2, -0.5, 0]], [1.0, [1.5, 1.0, 0]], [2.0, [3, 0, 0]]]
    sc = base([{"target": "objects.box.position", "keys": keys, "interpolation": interpolation}])
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(sc))
    p = parse_scene_file(path)
    scale = 61 / 6                                        # pixels per unit: height / ortho_height
    track = tr.compile_tracks(p.scene)[0]
    for frame in (0, 7, 24, 31, 47):
        x, y, _ = tr.sample(track, frame / 24)
        cx, cy = centroid(renderer.render(p, frame=frame).pixels)
        assert abs(cx - (101 / 2 + x * scale)) <= 0.5, (frame, cx)
        assert abs(cy - (61 / 2 - y * scale)) <= 0.5, (frame, cy)


def test_every_kind_of_target_changes_the_image(renderer, tmp_path):
    """An ambient light's intensity and the camera's ortho height, each on a linear track,
    checked against the values they give."""
    sc = base([{"target": "lights.amb.intensity", "keys": [[0, 1.0], [2, 0.25]]},
               {"target": "camera.ortho_height", "keys": [[0, 6], [2, 12]]}])
    sc["objects"][0]["shading"] = "blinn"                 # lit by the ambient light alone
    sc["materials"]["m"]["ambient"] = [1, 1, 1]
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(sc))
    p = parse_scene_file(path)
    for frame in (0, 24, 47):
        t = frame / 24
        k = 1.0 - 0.375 * t                               # the light's intensity
        px = renderer.render(p, frame=frame).pixels
        # ambient term only: intensity * light colour * material ambient (the ambient key stays 1)
        assert np.abs(px[30, 50].astype(float) - np.round(np.clip([k, k, k], 0, 1) * 255)).max() <= 1, frame
        side = (px[..., 0] > 10).sum(axis=0).max()        # the cube's height in pixels
        assert abs(side - 0.5 * 61 / (6 + 3 * t)) <= 1.0, (frame, side)


def test_material_and_particle_tracks_drive_colour(renderer, tmp_path):
    sc = base([{"target": "materials.m.diffuse", "keys": [[0, [1, 1, 1]], [2, [0.2, 0.4, 1.0]]]},
               {"target": "particles.dot.color", "keys": [[0, [1, 0, 0]], [2, [0, 1, 0]]]}])
    sc["particles"] = [{"name": "dot", "count": 1, "speed": 0, "lifetime": 100, "prewarm": 1, "size": 1.0,
                        "position": [-2, 0, 1], "blend": "alpha"}]
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(sc))
    p = parse_scene_file(path)
    px = renderer.render(p, frame=24).pixels
    np.testing.assert_allclose(px[30, 50], np.round(np.array([0.6, 0.7, 1.0]) * 255), atol=1)
    column = 50 - round(2 * 61 / 6)
    r = abs(column + 0.5 - (101 / 2 - 2 * 61 / 6)) / (0.5 * 61 / 6)    # from the dot's centre, in half-sizes
    alpha = (1 - r * r) ** 2                                          # the default sprite
    np.testing.assert_allclose(px[30, column], np.round(alpha * np.array([0.5, 0.5, 0.0]) * 255), atol=1)


def test_frame_count_and_times(tmp_path):
    p = parsed(tmp_path, base([], frames=30, fps=10))
    assert frame_count(p.scene) == 30
    sc = base([{"target": "objects.box.position", "keys": [[0, [0, 0, 0]], [1.5, [1, 0, 0]]]}])
    del sc["animation"]["frames"]
    assert frame_count(parsed(tmp_path, sc, "b.yaml").scene) == 37      # the last key's frame + 1
    sc["animation"]["duration"] = 2.0
    assert frame_count(parsed(tmp_path, sc, "c.yaml").scene) == 48


def test_frame_n_alone_equals_frame_n_of_a_run(tmp_path):
    from ggl_cli.pipeline import Renderer
    sc = base([{"target": "objects.box.rotation", "keys": [[0, [0, 0, 0]], [2, [30, 90, 0]]]},
               {"target": "objects.box.position", "keys": [[0, [-1, 0, 0]], [2, [1, 0, 0]]],
                "interpolation": "smooth"}])
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(sc))
    with Renderer() as r:
        run = [r.render(path, frame=i).pixels for i in range(0, 40, 13)]
    with Renderer() as alone:
        assert np.array_equal(alone.render(path, frame=39).pixels, run[-1])


# -- bad tracks -----------------------------------------------------------------------------------

SCENE = """ggl: 1
camera: {position: [0, 2, 6]}
lights:
  - {name: key, type: point, position: [0, 3, 2]}
materials:
  red: {diffuse: [0.8, 0.1, 0.1]}
objects:
  - {name: box, mesh: cube, material: red}
particles:
  - {name: sparks, count: 10}
animation:
  fps: 24
  frames: 48
  tracks:
"""
BAD_TRACKS = {
    "unknown_object": ("{target: objects.bx.position, keys: [[0, [0, 0, 0]]]}",
                       "unknown object 'bx' (did you mean 'box'?)"),
    "unknown_key": ("{target: objects.box.rotaton, keys: [[0, [0, 0, 0]]]}", "did you mean 'rotation'?"),
    "unknown_kind": ("{target: object.box.position, keys: [[0, [0, 0, 0]]]}", "did you mean 'objects'?"),
    "unknown_light": ("{target: lights.kye.color, keys: [[0, [1, 1, 1]]]}",
                      "unknown light 'kye' (did you mean 'key'?)"),
    "light_key_of_other_type": ("{target: lights.key.direction, keys: [[0, [0, -1, 0]]]}",
                                "a point light has no animatable key 'direction'"),
    "unknown_material": ("{target: materials.redd.diffuse, keys: [[0, [1, 1, 1]]]}", "did you mean 'red'?"),
    "unknown_particles": ("{target: particles.spark.color, keys: [[0, [1, 1, 1]]]}", "did you mean 'sparks'?"),
    "camera_key": ("{target: camera.fvo, keys: [[0, 50]]}", "did you mean 'fov'?"),
    "rig_without_rig": ("{target: camera.rig.yaw, keys: [[0, 50]]}", "the camera has no rig"),
    "wrong_shape": ("{target: objects.box.position, keys: [[0, [0, 0]]]}", "should be a list of 3 numbers"),
    "number_for_colour": ("{target: materials.red.diffuse, keys: [[0, 2]]}", "should be a colour"),
    "out_of_order": ("{target: objects.box.position, keys: [[1, [0, 0, 0]], [0.5, [1, 0, 0]]]}",
                     "keys out of time order"),
    "past_the_clip": ("{target: objects.box.position, keys: [[0, [0, 0, 0]], [3, [1, 0, 0]]]}",
                      "past the clip's end (48 frames at 24 fps = 2 s)"),
    "negative_time": ("{target: objects.box.position, keys: [[-1, [0, 0, 0]]]}", "before the clip's start"),
    "slerp_off_rotation": ("{target: objects.box.position, keys: [[0, [0, 0, 0]]], interpolation: slerp}",
                           "slerp interpolates rotations"),
    "bad_interpolation": ("{target: objects.box.position, keys: [[0, [0, 0, 0]]], interpolation: cubic}",
                          "'step', 'linear', 'smooth' or 'slerp'"),
    "fov_out_of_range": ("{target: camera.fov, keys: [[0, 200]]}", "less than 180"),
    "no_keys": ("{target: camera.fov, keys: []}", "at least 1 item"),
}


@pytest.mark.parametrize("name", sorted(BAD_TRACKS))
def test_bad_tracks_exit_2_at_their_line(tmp_path, name):
    track, needle = BAD_TRACKS[name]
    path = tmp_path / "bad.yaml"
    path.write_text(SCENE + "    - " + track + "\n")
    proc = subprocess.run([sys.executable, "-m", "ggl_cli.cli.main", "check", str(path)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    assert f"{path}:15:" in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
    assert needle in proc.stderr, proc.stderr


@pytest.mark.parametrize("animation, needle", [
    ("{fps: 0, frames: 4}", "greater than 0"),
    ("{fps: 24, frames: -1}", "greater than or equal to 1"),
    ("{fps: 24, frames: 4, duration: 1}", "give frames or duration, not both"),
    ("{fps: 24, frames: 2000000}", "less than or equal to 1000000"),
])
def test_bad_clips_exit_2(tmp_path, animation, needle):
    path = tmp_path / "bad.yaml"
    path.write_text("ggl: 1\ncamera: {position: [0, 2, 6]}\nanimation: " + animation + "\n")
    proc = subprocess.run([sys.executable, "-m", "ggl_cli.cli.main", "check", str(path)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and f"{path}:3:" in proc.stderr and needle in proc.stderr, proc.stderr
