"""Offscreen views (CONTRACT.md "Composition"): ``targets:`` sampled as textures (a monitor)
and ``insets:`` (picture-in-picture), checked against the same cameras rendered as stills.

The monitor is a screen quad filling an orthographic main view exactly, unlit with diffuse 1,
so each output pixel is the target's image sampled at that pixel's centre: at the target's own
size texel for texel, magnified bilinearly (edges clamped), minified by 2 from mip level 1
(the 2 x 2 box average). The expected images are computed here in numpy from stills of the
target's camera."""

from __future__ import annotations

import copy
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
W, H = 160, 120

WORLD = {
    "lights": [{"type": "ambient", "color": [0.15, 0.15, 0.15]},
               {"type": "directional", "direction": [-1, -2, -1.5]},
               {"type": "point", "position": [12, 3, 2], "color": [0.4, 0.6, 1.0]}],
    "materials": {"red": {"diffuse": [0.9, 0.15, 0.1], "specular": [0.5, 0.5, 0.5]},
                  "green": {"diffuse": [0.2, 0.8, 0.3]},
                  "screen": {"diffuse": [1, 1, 1], "texture": "target:mon"}},
}
# the world the security camera sees, around x = 10 (outside the main view)
THINGS = [{"name": "box", "mesh": "cube", "material": "red", "position": [9.3, 0.5, 0], "rotation": [0, 30, 0]},
          {"name": "ball", "mesh": "sphere", "material": "green", "position": [10.8, 0.6, 0.3], "scale": 1.2},
          {"name": "floor", "mesh": "plane", "position": [10, 0, 0], "scale": 6}]
SECURITY = {"position": [10, 3, 4], "target": [10, 0.5, 0], "fov": 45}
SCREEN = {"name": "screen", "mesh": "quad", "material": "screen", "shading": "unlit", "scale": [1.6, 1.2, 1]}


def monitor_scene(tw: int, th: int) -> dict:
    return {"ggl": 1, "output": {"width": W, "height": H, "samples": 1, "color_space": "linear"},
            "camera": {"type": "orthographic", "position": [0, 0, 5], "ortho_height": 1.2},
            **copy.deepcopy(WORLD), "cameras": {"security": dict(SECURITY)},
            "targets": {"mon": {"camera": "security", "width": tw, "height": th, "samples": 1}},
            "objects": [dict(SCREEN), *copy.deepcopy(THINGS)]}


def security_still(tw: int, th: int) -> dict:
    """The target's camera as the main camera at the target's size (the screen is not in view)."""
    scene = monitor_scene(tw, th)
    scene["output"].update(width=tw, height=th)
    scene["camera"] = dict(SECURITY)
    del scene["targets"], scene["cameras"]
    scene["materials"].pop("screen")
    scene["objects"] = [o for o in scene["objects"] if o["name"] != "screen"]
    return scene


def bilinear(img: np.ndarray, out_w: int, out_h: int) -> np.ndarray:
    """``img`` (h, w, 3) sampled at the centres of an out_w x out_h grid, edges clamped (GL_LINEAR)."""
    h, w = img.shape[:2]
    x = (np.arange(out_w) + 0.5) * w / out_w - 0.5
    y = (np.arange(out_h) + 0.5) * h / out_h - 0.5
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    fx, fy = (x - x0)[None, :, None], (y - y0)[:, None, None]
    xa, xb = np.clip(x0, 0, w - 1), np.clip(x0 + 1, 0, w - 1)
    ya, yb = np.clip(y0, 0, h - 1), np.clip(y0 + 1, 0, h - 1)
    top = img[ya][:, xa] * (1 - fx) + img[ya][:, xb] * fx
    bottom = img[yb][:, xa] * (1 - fx) + img[yb][:, xb] * fx
    return top * (1 - fy) + bottom * fy


@pytest.fixture
def rendered(render_dict):
    def run(scene: dict) -> np.ndarray:
        return render_dict(scene).astype(np.float64)
    return run


def test_monitor_shows_the_target_camera_texel_for_texel(rendered):
    still = rendered(security_still(W, H))
    monitor = rendered(monitor_scene(W, H))
    assert still.std() > 20                     # a real picture, not a flat colour
    assert np.abs(monitor - still).max() <= 1   # half-float storage: at most one level of rounding


def test_monitor_magnifies_bilinearly(rendered):
    still = rendered(security_still(W // 2, H // 2))
    monitor = rendered(monitor_scene(W // 2, H // 2))
    expected = bilinear(still, W, H)
    assert np.abs(monitor - expected).max() <= 2
    assert np.abs(monitor - bilinear(still[:, ::-1], W, H)).mean() > 10     # orientation matters


def test_monitor_minifies_from_its_mipmaps(rendered):
    still = rendered(security_still(2 * W, 2 * H))
    monitor = rendered(monitor_scene(2 * W, 2 * H))
    box = still.reshape(H, 2, W, 2, 3).mean(axis=(1, 3))      # mip level 1: the 2 x 2 average
    err = np.abs(monitor - box)
    assert err.mean() < 0.6 and np.percentile(err, 99) <= 2
    # without mipmaps a 2:1 bilinear fetch would land on texel corners: the same average here, so
    # check that fine detail is averaged, not aliased: the still's 2x2 spread exceeds the error
    assert (still.reshape(H, 2, W, 2, 3).std(axis=(1, 3)).max()) > 20


def test_target_follows_its_camera_and_is_rendered_first(renderer, tmp_path):
    scene = monitor_scene(64, 48)
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(scene), encoding="utf-8")
    rl = renderer.render(path).renderlist
    names = [p.name for p in rl.passes]
    assert names.index("target:mon") < names.index("target:mon.resolve") < names.index("main")
    assert rl.target("target:mon").mipmaps and rl.target("target:mon").width == 64
    assert "target:mon" in rl.pass_named("main").reads


def test_unsampled_target_is_not_rendered(renderer, tmp_path):
    scene = monitor_scene(64, 48)
    scene["materials"]["screen"]["texture"] = None
    del scene["materials"]["screen"]["texture"]
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(scene), encoding="utf-8")
    rl = renderer.render(path).renderlist
    assert not any(p.name.startswith(("target:", "view:")) for p in rl.passes)


def test_a_target_can_show_another_target(rendered):
    """Chained: the main view shows a, whose camera sees a screen showing b."""
    scene = monitor_scene(W, H)
    scene["materials"]["screen_b"] = {"diffuse": [1, 1, 1], "texture": "target:b"}
    scene["cameras"]["looker"] = {"position": [-20, 0, 3], "target": [-20, 0, 0], "fov": 30}
    scene["targets"] = {"mon": {"camera": "looker", "width": W, "height": H, "samples": 1},
                        "b": {"camera": "security", "width": 64, "height": 48, "samples": 1}}
    scene["objects"].append({"name": "screen_b", "mesh": "quad", "material": "screen_b", "shading": "unlit",
                             "position": [-20, 0, 0], "scale": [1.6, 1.2, 1]})
    out = rendered(scene)
    # the chain shows the security view (bright floor and objects) in the middle of the frame
    middle = out[H // 2 - 10:H // 2 + 10, W // 2 - 10:W // 2 + 10]
    assert middle.mean() > 30


# -- insets ------------------------------------------------------------------------------------

def inset_scene(insets: list | None, samples: int = 4) -> dict:
    scene = {"ggl": 1, "output": {"width": W, "height": H, "samples": samples, "background": [0.05, 0.05, 0.1]},
             "camera": {"position": [10, 2, 7], "target": [10, 0.5, 0]},
             **copy.deepcopy(WORLD), "cameras": {"side": {"position": [16, 2, 0], "target": [10, 0.5, 0]}},
             "objects": copy.deepcopy(THINGS)}
    scene["materials"].pop("screen")
    if insets is not None:
        scene["insets"] = insets
    return scene


@pytest.mark.parametrize("samples", [1, 4])
def test_inset_holds_the_other_camera_and_leaves_the_rest(rendered, samples):
    x, y, w, h = 12, 8, 64, 40
    base = rendered(inset_scene(None, samples))
    out = rendered(inset_scene([{"camera": "side", "rect": [x, y, w, h], "background": [0.3, 0, 0]}], samples))
    alone = inset_scene(None, samples)
    alone["output"].update(width=w, height=h, background=[0.3, 0, 0])
    alone["camera"] = alone["cameras"].pop("side")
    still = rendered(alone)
    assert np.array_equal(out[y:y + h, x:x + w], still)          # the rect holds the other camera's still
    mask = np.ones((H, W), bool)
    mask[y:y + h, x:x + w] = False
    assert np.array_equal(out[mask], base[mask])                 # everything else is unchanged
    assert np.abs(still - base[y:y + h, x:x + w]).mean() > 5


def test_inset_border_is_the_encoded_colour_around_the_rect(rendered):
    x, y, w, h, bw = 20, 30, 50, 40, 3
    color = [1.0, 0.5, 0.0]
    out = rendered(inset_scene([{"camera": "side", "rect": [x, y, w, h], "border": {"width": bw, "color": color}}]))
    base = rendered(inset_scene(None))
    srgb = [round((12.92 * c if c <= 0.0031308 else 1.055 * c ** (1 / 2.4) - 0.055) * 255) for c in color]
    ring = np.zeros((H, W), bool)
    ring[y - bw:y + h + bw, x - bw:x + w + bw] = True
    ring[y:y + h, x:x + w] = False
    assert ring.sum() == (w + 2 * bw) * (h + 2 * bw) - w * h
    assert (out[ring] == srgb).all()
    outside = ~np.zeros((H, W), bool)
    outside[y - bw:y + h + bw, x - bw:x + w + bw] = False
    assert np.array_equal(out[outside], base[outside])


def test_inset_renders_at_the_rect_aspect(renderer, tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(inset_scene([{"camera": "side", "rect": [0, 0, 100, 20]}])), encoding="utf-8")
    rl = renderer.render(path).renderlist
    proj = rl.pass_named("inset0").camera.projection
    assert proj[1, 1] / proj[0, 0] == pytest.approx(100 / 20, rel=1e-5)


# -- hostile -----------------------------------------------------------------------------------

def run_cli(tmp_path: Path, scene: dict) -> subprocess.CompletedProcess:
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(scene, sort_keys=False), encoding="utf-8")
    return subprocess.run([sys.executable, "-m", "ggl_cli.cli.main", "render", str(path), "-o",
                           str(tmp_path / "out.png")], capture_output=True, text=True, cwd=ROOT)


def _mutate(kind: str) -> dict:
    scene = monitor_scene(64, 48)
    if kind == "unknown_target_camera":
        scene["targets"]["mon"]["camera"] = "securty"
    elif kind == "unknown_inset_camera":
        scene["insets"] = [{"camera": "nope", "rect": [0, 0, 10, 10]}]
    elif kind == "inset_outside":
        scene["insets"] = [{"camera": "security", "rect": [150, 0, 20, 10]}]
    elif kind == "target_absurd":
        scene["targets"]["mon"]["width"] = 100000
    elif kind == "target_too_much_memory":
        scene["targets"]["mon"].update(width=8192, height=8192, samples=16)
    elif kind == "unknown_target":
        scene["materials"]["screen"]["texture"] = "target:mn"
    elif kind == "self_cycle":
        scene["cameras"]["security"] = {"position": [0, 0, 4], "target": [0, 0, 0]}
    elif kind == "cycle_of_two":
        scene["materials"]["screen_b"] = {"diffuse": [1, 1, 1], "texture": "target:b"}
        scene["cameras"]["b_cam"] = {"position": [0, 0, 4], "target": [0, 0, 0]}
        scene["cameras"]["security"] = {"position": [-20, 0, 3], "target": [-20, 0, 0]}
        scene["targets"]["b"] = {"camera": "b_cam"}
        scene["objects"].append({"name": "screen_b", "mesh": "quad", "material": "screen_b",
                                 "position": [-20, 0, 0]})
    return scene


HOSTILE = {
    "unknown_target_camera": "targets.mon.camera: target 'mon': unknown camera 'securty' (did you mean 'security'?)",
    "unknown_inset_camera": "insets[0].camera: insets[0]: unknown camera 'nope'",
    "inset_outside": "insets[0].rect: the rect [150, 0, 20, 10] reaches (170, 10), outside the 160x120 output",
    "target_absurd": "targets.mon.width: Input should be less than or equal to 8192",
    "target_too_much_memory": "target 'mon' is too large: 8192x8192 with 16 sample(s)",
    "unknown_target": "materials.screen.texture: unknown target 'mn' (did you mean 'mon'?)",
    "self_cycle": "targets.mon: target cycle mon -> mon: the camera 'security' of 'mon' sees 'screen'",
    "cycle_of_two": "target cycle mon -> b -> mon",
}


@pytest.mark.parametrize("kind", sorted(HOSTILE))
def test_hostile_views(tmp_path, kind):
    proc = run_cli(tmp_path, _mutate(kind))
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert lines[0].startswith(str(tmp_path / "bad.yaml") + ":"), lines[0]
    assert HOSTILE[kind] in lines[0], lines[0]
    assert not (tmp_path / "out.png").exists()


def test_target_camera_rig_moves_with_the_clip(renderer, tmp_path):
    """A named camera's rig is placed at each frame's time, as the main camera's would be."""
    rig = {"type": "orbit", "target": [10, 0.5, 0], "radius": 5, "height": 2.5, "turns": 0.25, "start": -60}
    scene = monitor_scene(W, H)
    scene["cameras"]["security"] = {"rig": rig, "fov": 45}
    scene["animation"] = {"fps": 8, "frames": 8}
    still = security_still(W, H)
    still["camera"] = {"rig": rig, "fov": 45}
    still["animation"] = {"fps": 8, "frames": 8}
    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    a.write_text(yaml.safe_dump(scene), encoding="utf-8")
    b.write_text(yaml.safe_dump(still), encoding="utf-8")
    frames = {}
    for k in (0, 3):
        monitor = renderer.render(a, frame=k).pixels.astype(np.int16)
        expected = renderer.render(b, frame=k).pixels.astype(np.int16)
        assert np.abs(monitor - expected).max() <= 1
        frames[k] = monitor
    assert np.abs(frames[0] - frames[3]).mean() > 5
