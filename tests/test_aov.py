"""Extra outputs (``--aov depth,normal,id``, CONTRACT.md "Composition").

Every check decodes the written PNGs and compares them with values computed here: the depth
of planes from ray-plane intersections (perspective and orthographic cameras), the normals of
a cube's faces from its rotation, the id colours of objects at known places from the hash of
their names through ``OUT.id.json`` (instanced objects and cut-outs too); then the CLI: stills,
a .jpg still, a sequence (per-frame files, ``--jobs 2`` byte-equal, ``--resume`` checking the
AOV files), a batch, and hostile options that exit 2 before anything is written.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

from ggl_cli.errors import OptionError
from ggl_cli.writers.aov import (
    aov_files,
    aov_option,
    encode_png_gray16,
    id_color,
    id_colors,
    parse_aov_option,
    result_aov_files,
)

W, H = 64, 48
NEAR, FAR = 0.5, 20.0


# ----------------------------------------------------------------------------- helpers (independent of ggl_cli)


def look_at(eye, target, up=(0.0, 1.0, 0.0)):
    """The camera's right, up and forward unit vectors (the usual look-at basis)."""
    eye, target, up = (np.asarray(v, float) for v in (eye, target, up))
    f = (target - eye) / np.linalg.norm(target - eye)
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    return s, np.cross(s, f), f


def screen(w: int = W, h: int = H) -> tuple[np.ndarray, np.ndarray]:
    """Pixel centres in normalised device units (x right, y up), row 0 at the top."""
    x = 2 * (np.arange(w) + 0.5) / w - 1
    y = 1 - 2 * (np.arange(h) + 0.5) / h
    return np.meshgrid(x, y)


def project(p, eye, target, fov, w: int = W, h: int = H, up=(0.0, 1.0, 0.0)) -> tuple[int, int]:
    """(row, col) of the pixel where world point ``p`` lands for a perspective camera."""
    s, u, f = look_at(eye, target, up)
    d = np.asarray(p, float) - np.asarray(eye, float)
    t = math.tan(math.radians(fov) / 2)
    x = d @ s / (d @ f) / (t * w / h)
    y = d @ u / (d @ f) / t
    return int((1 - y) / 2 * h), int((x + 1) / 2 * w)


def rotation(deg) -> np.ndarray:
    """R = Rz Ry Rx, Euler degrees (the contract's order)."""
    rx, ry, rz = (math.radians(a) for a in deg)
    Rx = np.array([[1, 0, 0], [0, math.cos(rx), -math.sin(rx)], [0, math.sin(rx), math.cos(rx)]])
    Ry = np.array([[math.cos(ry), 0, math.sin(ry)], [0, 1, 0], [-math.sin(ry), 0, math.cos(ry)]])
    Rz = np.array([[math.cos(rz), -math.sin(rz), 0], [math.sin(rz), math.cos(rz), 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def depth16(z) -> np.ndarray:
    """The contract's depth value: linear from near to far, 16 bits."""
    return np.floor(np.clip((np.asarray(z, float) - NEAR) / (FAR - NEAR), 0, 1) * 65535 + 0.5)


def normal8(n) -> np.ndarray:
    return np.floor((np.asarray(n, float) * 0.5 + 0.5) * 255 + 0.5)


def hexof(v) -> str:
    r, g, b = (int(c) for c in v)
    return f"#{r:02x}{g:02x}{b:02x}"


def decode(data: bytes) -> np.ndarray:
    with Image.open(io.BytesIO(data)) as im:
        return np.asarray(im).astype(np.int64)


def render_aovs(renderer, tmp_path: Path, scene: dict, aovs=("depth", "normal", "id"), name="scene.yaml"):
    """Render ``scene`` with ``aovs``; the result and its files decoded (suffix -> array or JSON)."""
    path = tmp_path / name
    path.write_text(yaml.safe_dump(scene, sort_keys=False), encoding="utf-8")
    result = renderer.render(path, aovs=tuple(aovs))
    files = result_aov_files(result)
    out = {k: json.loads(v) if k.endswith(".json") else decode(v) for k, v in files.items()}
    return result, files, out


def base_scene(camera: dict, objects: list, **extra) -> dict:
    return {"ggl": 1, "output": {"width": W, "height": H, "samples": 4},
            "camera": {"near": NEAR, "far": FAR, **camera},
            "lights": [{"type": "directional", "direction": [-1, -1, -1]}],
            "objects": objects, **extra}


# ----------------------------------------------------------------------------- depth


def test_depth_of_a_wall_facing_the_camera_is_its_distance(renderer, tmp_path):
    """A wall at D along the view axis: every pixel is (D - near) / (far - near) * 65535 (depth,
    not distance: the corners are further from the eye and have the same value)."""
    D = 7.25
    scene = base_scene({"position": [0, 0, 0], "target": [0, 0, -1], "fov": 60},
                       [{"name": "wall", "mesh": "plane", "position": [0, 0, -D], "rotation": [90, 0, 0],
                         "scale": 40}])
    _, _, out = render_aovs(renderer, tmp_path, scene, ("depth",))
    depth = out[".depth.png"]
    assert depth.shape == (H, W)
    assert np.abs(depth - depth16(D)).max() <= 1, (depth.min(), depth.max(), depth16(D))


@pytest.mark.parametrize("kind", ["perspective", "orthographic"])
def test_depth_of_a_tilted_plane_matches_the_formula_per_pixel(renderer, tmp_path, kind):
    """The ground plane seen at a slant: each pixel's eye-space depth from its ray's hit, linear
    from near to far; where the ray misses the plane or the hit is beyond far: 65535."""
    eye, target, fov, ortho_h = np.array([0.5, 4.0, 6.0]), np.array([0.0, 0.0, 0.0]), 50.0, 9.0
    camera = {"type": kind, "position": eye.tolist(), "target": target.tolist(), "fov": fov,
              "ortho_height": ortho_h}
    size = 80.0
    scene = base_scene(camera, [{"name": "floor", "mesh": "plane", "scale": size}])
    _, _, out = render_aovs(renderer, tmp_path, scene, ("depth",))
    s, u, f = look_at(eye, target)
    X, Y = screen()
    if kind == "perspective":
        t = math.tan(math.radians(fov) / 2)
        origin = np.broadcast_to(eye, (H, W, 3))
        rays = (X * t * W / H)[..., None] * s + (Y * t)[..., None] * u + f         # forward component 1
    else:
        origin = eye + (X * ortho_h / 2 * W / H)[..., None] * s + (Y * ortho_h / 2)[..., None] * u
        rays = np.broadcast_to(f, (H, W, 3))
    with np.errstate(divide="ignore", invalid="ignore"):
        z = -origin[..., 1] / rays[..., 1]                                       # eye depth of the y = 0 hit
    hit = origin + z[..., None] * rays
    on = (z > 0) & (np.abs(hit[..., 0]) < size / 2) & (np.abs(hit[..., 2]) < size / 2)
    want = np.where(on, depth16(np.where(on, z, FAR)), 65535)
    got = out[".depth.png"]
    assert np.abs(got - want).max() <= 1, f"max diff {np.abs(got - want).max()}"
    assert len(np.unique(want[on])) > 20                 # the values really vary across the image
    if kind == "perspective":
        assert (got[0] == 65535).all()                  # the top row sees past far
    assert (got < 65535).sum() > H * W // 3


# ----------------------------------------------------------------------------- normals


CUBE_EYE, CUBE_FOV = np.array([3.0, 2.5, 4.0]), 40.0


@pytest.mark.parametrize("rot", [(0, 0, 0), (15, 10, 10)])
def test_cube_faces_show_their_world_normals(renderer, tmp_path, rot):
    """Unrotated: the three faces seen are the axis colours (255,128,128), (128,255,128),
    (128,128,255); rotated: each visible face is R * axis encoded n * 0.5 + 0.5; the rest is black."""
    w, h = 96, 72
    scene = base_scene({"position": CUBE_EYE.tolist(), "target": [0, 0, 0], "fov": CUBE_FOV},
                       [{"name": "box", "mesh": "cube", "rotation": list(rot)}])
    scene["output"].update(width=w, height=h)
    _, _, out = render_aovs(renderer, tmp_path, scene, ("normal",))
    img = out[".normal.png"]
    assert img.shape == (h, w, 3)
    R = rotation(rot)
    seen = 0
    for axis in np.vstack([np.eye(3), -np.eye(3)]):
        n = R @ axis
        centre = 0.5 * n
        view = (CUBE_EYE - centre) / np.linalg.norm(CUBE_EYE - centre)
        if n @ view < 0.3:                               # hidden or too foreshortened to sample
            continue
        want = normal8(n)
        if rot != (0, 0, 0):                             # no component on a rounding boundary
            assert np.all(np.abs((n * 0.5 + 0.5) * 255 % 1 - 0.5) > 0.1)
        r, c = project(centre, CUBE_EYE, (0, 0, 0), CUBE_FOV, w, h)
        block = img[r - 1:r + 2, c - 1:c + 2].reshape(-1, 3)
        assert (block == want).all(), f"face {axis}: got {block[4]}, want {want}"
        seen += 1
    assert seen == 3
    if rot == (0, 0, 0):
        colours = {tuple(v) for v in img.reshape(-1, 3)}
        assert colours == {(255, 128, 128), (128, 255, 128), (128, 128, 255), (0, 0, 0)}
    assert (img[0, 0] == 0).all() and (img[-1, -1] == 0).all()     # the background: no normal


def test_a_back_face_shows_the_normal_facing_the_camera(renderer, tmp_path):
    """An open plane seen from below: its normal is -Y there (0, 0, 0 * 0.5 + 0.5 ...)."""
    scene = base_scene({"position": [0, -3, 0.01], "target": [0, 0, 0], "fov": 60},
                       [{"name": "sheet", "mesh": "plane", "scale": 30}])
    _, _, out = render_aovs(renderer, tmp_path, scene, ("normal",))
    assert (out[".normal.png"] == normal8([0, -1, 0])).all()


# ----------------------------------------------------------------------------- ids


def top_view(objects, **extra) -> dict:
    """An orthographic camera straight down (image right = +X, image top = -Z), 8 units high."""
    return base_scene({"type": "orthographic", "position": [0, 10, 0], "target": [0, 0, 0],
                       "up": [0, 0, -1], "ortho_height": 8}, objects, **extra)


def top_pixel(x: float, z: float) -> tuple[int, int]:
    width = 8 * W / H
    return int((z + 4) / 8 * H), int((x + width / 2) / width * W)


ID_OBJECTS = [
    {"name": "crate_1", "mesh": "cube", "material": "wood", "position": [-2, 0.5, -1]},
    {"name": "crate_2", "mesh": "cube", "material": "wood", "position": [2, 0.5, -1]},
    {"name": "ball", "mesh": "sphere", "material": "paint", "position": [0, 0.5, 1.5]},
]
ID_SCENE = dict(materials={"wood": {"diffuse": [0.6, 0.4, 0.2]}, "paint": {"diffuse": [0.2, 0.3, 0.9]}},
                ground={"size": 20})


def test_every_id_colour_maps_to_its_object_through_the_json(renderer, tmp_path):
    result, files, out = render_aovs(renderer, tmp_path, top_view(ID_OBJECTS, **ID_SCENE))
    ids, names = out[".id.png"], out[".id.json"]
    assert set(names.values()) == {"crate_1", "crate_2", "ball", "ground"}
    for colour, name in names.items():                   # the colour is the name's hash, as documented
        r, g, b = hashlib.blake2b(name.encode(), digest_size=3, person=b"ggl-aov-id").digest()
        assert colour == f"#{r:02x}{g:02x}{b:02x}"
    hexes = {hexof(v) for v in ids.reshape(-1, 3)}
    assert hexes <= set(names), "a colour between ids (a blended edge?)"    # samples: 4 in the main image
    for name, (x, z) in {"crate_1": (-2, -1), "crate_2": (2, -1), "ball": (0, 1.5), "ground": (-4, 3)}.items():
        r, c = top_pixel(x, z)
        block = ids[r - 1:r + 2, c - 1:c + 2].reshape(-1, 3)
        assert {names[hexof(v)] for v in block} == {name}
    # the two crates are one instanced draw in the id pass, each instance with its own colour
    id_pass = result.renderlist.pass_named("aov.id")
    assert any(it.names == ("crate_1", "crate_2") for it in id_pass.items)
    # stable per name: another order of the objects, another frame size: the same colours
    again = top_view(ID_OBJECTS[::-1], **ID_SCENE)
    _, files2, out2 = render_aovs(renderer, tmp_path, again, ("id",), name="again.yaml")
    assert files2[".id.png"] == files[".id.png"] and out2[".id.json"] == names
    assert {n: id_color(n) for n in names.values()} == id_colors(names.values())


def test_depth_and_normal_see_what_the_id_sees(renderer, tmp_path):
    """Near the ball's top (x = 0, z = 1.5, y = 1) the depth is 10 - the sphere's height there
    and the normal about +Y; on the ground the depth is 10 and the normal exactly +Y."""
    _, _, out = render_aovs(renderer, tmp_path, top_view(ID_OBJECTS, **ID_SCENE))
    r, c = top_pixel(0, 1.5)
    width = 8 * W / H
    x, z = -width / 2 + (c + 0.5) * width / W, -4 + (r + 0.5) * 8 / H     # the pixel centre's ray
    top = 0.5 + math.sqrt(0.25 - x ** 2 - (z - 1.5) ** 2)                # where it meets the sphere
    assert abs(out[".depth.png"][r, c] - depth16(10.0 - top)) <= 4
    n = np.array([x, top - 0.5, z - 1.5]) / 0.5                          # the sphere's normal there
    assert np.abs(out[".normal.png"][r, c] - normal8(n)).max() <= 3
    gr, gc = top_pixel(-4, 3)
    assert out[".depth.png"][gr, gc] == depth16(10.0)
    assert (out[".normal.png"][gr, gc] == normal8([0, 1, 0])).all()


def test_cut_outs_are_drawn_where_they_are_opaque_and_transparent_surfaces_not_at_all(renderer, tmp_path):
    """An alpha ramp cut at 0.5 in front of a transparent veil and a backdrop: where the ramp
    is kept the id is the cut-out's and the depth its plane's; elsewhere the backdrop's (the
    veil is never drawn, nor listed)."""
    tex = np.zeros((4, 64, 4), np.uint8)
    tex[..., :3] = (200, 100, 50)
    tex[..., 3] = np.round(np.linspace(0, 255, 64))
    Image.fromarray(tex, "RGBA").save(tmp_path / "ramp.png")
    objects = [{"name": "backdrop", "mesh": "quad", "material": "back", "position": [0, 0, -1], "scale": 20},
               {"name": "veil", "mesh": "quad", "material": "veil", "position": [0, 0, 0], "scale": 3},
               {"name": "cut", "mesh": "quad", "material": "cut", "position": [0, 0, 1], "scale": 3}]
    scene = base_scene({"type": "orthographic", "position": [0, 0, 5], "target": [0, 0, 0], "ortho_height": 4},
                       objects, materials={"back": {"diffuse": [0.2, 0.6, 0.4]},
                                           "veil": {"diffuse": [0.1, 0.1, 0.9], "opacity": 0.5},
                                           "cut": {"diffuse": [1, 1, 1], "texture": "ramp.png",
                                                   "alpha_cutoff": 0.5}})
    _, _, out = render_aovs(renderer, tmp_path, scene, ("depth", "id"))
    names = out[".id.json"]
    assert set(names.values()) == {"backdrop", "cut"}
    who = np.vectorize(lambda c: names.get(c, "-"))(
        np.apply_along_axis(hexof, -1, out[".id.png"]))
    width = 4 * W / H
    X, Y = np.meshgrid(-width / 2 + (np.arange(W) + 0.5) * width / W, 2 - (np.arange(H) + 0.5) * 4 / H)
    area = (np.abs(X) < 1.5) & (np.abs(Y) < 1.5)
    u = (X + 1.5) / 3
    assert (who[area & (u > 0.55)] == "cut").all() and (who[area & (u < 0.45)] == "backdrop").all()
    assert (who[~area] == "backdrop").all()
    depth = out[".depth.png"]
    assert (np.abs(depth[area & (u > 0.55)] - depth16(4.0)) <= 1).all()
    assert (np.abs(depth[~area] - depth16(6.0)) <= 1).all()


# ----------------------------------------------------------------------------- pure functions (no GL)


def test_parse_aov_option_normalises_and_rejects_unknown_names():
    assert parse_aov_option("id, depth,id") == ("depth", "id")
    assert parse_aov_option("normal,depth,id") == ("depth", "normal", "id")
    with pytest.raises(OptionError, match="did you mean 'normal'"):
        parse_aov_option("depth,normals")
    for bad in ("", ",", "depth,,id"):
        with pytest.raises(OptionError):
            parse_aov_option(bad)
    with pytest.raises(OptionError, match="PNG images"):
        aov_option("depth", "clip.mp4")
    assert aov_option(None, "clip.mp4") == () and aov_option("id", "out/") == ("id",)


def test_id_colours_are_never_black_and_collisions_inside_a_scene_are_resolved():
    names = [f"n{i}" for i in range(20000)]
    first: dict[tuple, str] = {}
    pair = None
    for n in names:
        c = id_color(n)
        assert c != (0, 0, 0)
        if c in first:
            pair = (first[c], n)
            break
        first[c] = n
    assert pair is not None, "20,000 names in 24 bits should collide"
    colours = id_colors(pair)
    a, b = sorted(pair)
    assert colours[a] == id_color(a) and colours[b] != colours[a] and colours[b] != (0, 0, 0)
    assert id_colors(pair) == id_colors(pair[::-1])


def test_aov_files_are_a_deterministic_function_of_the_arrays():
    rng = np.random.default_rng(3)
    depth = rng.random((5, 7)).astype(np.float32)
    normal = rng.random((5, 7, 3)).astype(np.float32)
    ids = np.zeros((5, 7, 3), np.float32)
    ids[1:3, 2:5] = np.array([10, 20, 30]) / 255
    arrays = {"depth": depth, "normal": normal, "id": ids}
    files = aov_files(arrays, {"#0a141e": "thing"})
    assert list(files) == [".depth.png", ".normal.png", ".id.png", ".id.json"]
    assert files == aov_files({k: v.copy() for k, v in arrays.items()}, {"#0a141e": "thing"})
    with Image.open(io.BytesIO(files[".depth.png"])) as im:
        assert im.mode.startswith("I") and im.size == (7, 5)
        assert (np.asarray(im).astype(np.int64) == np.floor(depth.astype(float) * 65535 + 0.5)).all()
    assert (decode(files[".normal.png"]) == np.floor(normal.astype(float) * 255 + 0.5)).all()
    assert {tuple(v) for v in decode(files[".id.png"]).reshape(-1, 3)} == {(0, 0, 0), (10, 20, 30)}
    assert json.loads(files[".id.json"]) == {"#0a141e": "thing"}
    full = encode_png_gray16(np.array([[0, 65535]], np.uint16))
    with Image.open(io.BytesIO(full)) as im:
        assert np.asarray(im).astype(np.int64).tolist() == [[0, 65535]]


# ----------------------------------------------------------------------------- CLI

ANIM = """ggl: 1
output: {width: 32, height: 24, samples: 1}
camera: {position: [3, 2.5, 4], target: [0, 0, 0], near: 0.5, far: 20}
lights: [{type: directional, direction: [-1, -1, -1]}]
ground: {size: 6}
objects:
  - {name: box, mesh: cube, position: [0, 0.5, 0]}
  - {name: ball, mesh: sphere, position: [1.2, 0.4, 0.8], scale: 0.8}
animation:
  fps: 24
  frames: 3
  tracks:
    - {target: objects.box.rotation, keys: [[0, [0, 0, 0]], [0.125, [0, 60, 0]]]}
"""
SUFFIXES = (".png", ".depth.png", ".normal.png", ".id.png", ".id.json")


def ggl(*args, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env.pop("CI", None)
    return subprocess.run([sys.executable, "-m", "ggl_cli.cli.entry", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, env=env, timeout=120)


def files_of(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.fixture(scope="module")
def seq(tmp_path_factory):
    root = tmp_path_factory.mktemp("aovseq")
    (root / "anim.yaml").write_text(ANIM)
    r = ggl("render", "anim.yaml", "-o", "ref/", "--aov", "id,normal,depth", cwd=root)
    assert r.returncode == 0, r.stderr
    return root, files_of(root / "ref")


@pytest.mark.gpu
def test_a_sequence_writes_each_aov_beside_each_frame(seq):
    root, ref = seq
    assert sorted(ref) == sorted(f"frame_{i:04d}{s}" for i in range(3) for s in SUFFIXES)
    ids = [json.loads(ref[f"frame_{i:04d}.id.json"]) for i in range(3)]
    assert ids[0] == ids[1] == ids[2] and set(ids[0].values()) == {"box", "ball", "ground"}
    assert ref["frame_0000.normal.png"] != ref["frame_0002.normal.png"]      # the box turns
    with Image.open(root / "ref" / "frame_0001.depth.png") as im:
        assert im.size == (32, 24) and im.mode.startswith("I")
    # a still of frame K has the bytes of the sequence's frame K, AOVs included
    r = ggl("render", "anim.yaml", "--frame", "2", "-o", "k.png", "--aov", "depth,normal,id", cwd=root)
    assert r.returncode == 0, r.stderr
    for s in SUFFIXES:
        assert (root / f"k{s}").read_bytes() == ref[f"frame_0002{s}"], s


@pytest.mark.gpu
def test_jobs_2_writes_the_same_bytes_as_jobs_1(seq):
    root, ref = seq
    r = ggl("render", "anim.yaml", "-o", "j2/", "--aov", "depth,normal,id", "--jobs", "2", cwd=root)
    assert r.returncode == 0, r.stderr
    assert files_of(root / "j2") == ref


@pytest.mark.gpu
def test_resume_renders_a_frame_again_when_one_of_its_aov_files_is_missing_or_broken(seq):
    root, ref = seq
    folder = root / "resumed"
    folder.mkdir()
    for name, data in ref.items():
        (folder / name).write_bytes(data)
    (folder / "frame_0001.normal.png").unlink()
    (folder / "frame_0002.id.json").write_text("{trunc")
    r = ggl("render", "anim.yaml", "-o", "resumed/", "--aov", "depth,normal,id", "--resume", cwd=root)
    assert r.returncode == 0, r.stderr
    assert "1 of 3 frames already complete" in r.stderr
    assert files_of(folder) == ref
    # frames complete without AOVs are not complete for a run that asks for them
    plain = root / "plain"
    r = ggl("render", "anim.yaml", "-o", "plain/", cwd=root)
    assert r.returncode == 0, r.stderr
    r = ggl("render", "anim.yaml", "-o", "plain/", "--aov", "depth", "--resume", cwd=root)
    assert r.returncode == 0 and "0 of 3 frames already complete" in r.stderr, r.stderr
    assert sorted(p.name for p in plain.glob("*.depth.png")) == [f"frame_{i:04d}.depth.png" for i in range(3)]


@pytest.mark.gpu
def test_stills_jpg_stills_and_batches_write_their_aovs_beside_the_image(seq):
    root, ref = seq
    (root / "still.yaml").write_text(ANIM.split("animation:")[0])
    r = ggl("render", "still.yaml", "-o", "s.png", "--aov", "depth", cwd=root)
    assert r.returncode == 0, r.stderr
    assert (root / "s.depth.png").is_file() and not (root / "s.id.png").exists()
    r = ggl("render", "still.yaml", "-o", "s.jpg", "--aov", "id", cwd=root)
    assert r.returncode == 0, r.stderr
    assert (root / "s.id.png").read_bytes() == ref["frame_0000.id.png"]     # frame 0 of the clip: the same view
    assert json.loads((root / "s.id.json").read_text()) == json.loads(ref["frame_0000.id.json"])
    r = ggl("render", "still.yaml", "anim.yaml", "--out-dir", "batch", "--aov", "depth,normal,id", cwd=root)
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in (root / "batch").iterdir()) == sorted(["anim", *(f"still{s}" for s in SUFFIXES)])
    assert files_of(root / "batch" / "anim") == ref


@pytest.mark.parametrize("args, message", [
    (["-o", "out.png", "--aov", "depth,colour"], "unknown output 'colour'"),
    (["-o", "out.png", "--aov", "nromal"], "did you mean 'normal'?"),
    (["-o", "clip.mp4", "--aov", "depth"], "--aov writes PNG images: use -o DIR/ or a .png still"),
    (["-o", "clip.gif", "--aov", "id"], "--aov writes PNG images"),
    (["--out-dir", "d", "--aov", "deep"], "unknown output 'deep'"),
])
def test_hostile_aov_options_exit_2_before_anything_is_written(tmp_path, args, message):
    (tmp_path / "anim.yaml").write_text(ANIM)
    r = ggl("render", "anim.yaml", *args, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in r.stderr, r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["anim.yaml"]
