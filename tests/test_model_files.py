"""Model files end to end (CONTRACT.md "Model files" and "A model file as the scene"): ggl
render/check/test of a model with no scene file, PLY and STL renders (ASCII and binary alike,
colours and point clouds per pixel), glTF lights, cameras, node tracks, clips and their
errors, hostile files through the CLI (exit 2, nothing written), --jobs byte-identical."""

from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import ROOT, shared_assets
from PIL import Image
from typer.testing import CliRunner

from ggl_cli.cli.main import app

ARM = ROOT / "assets" / "models" / "arm.glb"
SCAN_SMALL = ROOT / "assets" / "models" / "scan_small.ply"


@pytest.fixture(autouse=True)
def _clean_model_options(monkeypatch, tmp_path):
    """The model scene's options live in an environment variable (for worker processes):
    every test starts without one."""
    monkeypatch.setenv("GGL_MODEL_SCENE", "")       # empty: no options; removed again after the test
    monkeypatch.chdir(tmp_path)


def ggl(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def png(path: Path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGB"))


def write_glb(path: Path, doc: dict, binary: bytes) -> Path:
    js = json.dumps(doc).encode()
    js += b" " * (-len(js) % 4)
    binary += b"\0" * (-len(binary) % 4)
    doc_len = 12 + 8 + len(js) + 8 + len(binary)
    path.write_bytes(struct.pack("<III", 0x46546C67, 2, doc_len) + struct.pack("<II", len(js), 0x4E4F534A) + js
                     + struct.pack("<II", len(binary), 0x004E4942) + binary)
    return path


def quad_glb(path: Path, extra_nodes=(), lights=None, material=None) -> Path:
    """A 2 x 2 quad in the XY plane facing +Z, with normals; optional extra nodes and lights."""
    pos = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    nrm = np.tile(np.array([0, 0, 1], np.float32), (4, 1))
    idx = np.array([0, 1, 2, 0, 2, 3], np.uint16)
    binary = pos.tobytes() + nrm.tobytes() + idx.tobytes()
    doc = {"asset": {"version": "2.0"}, "scene": 0,
           "scenes": [{"nodes": [0, *range(1, 1 + len(extra_nodes))]}],
           "nodes": [{"mesh": 0, "name": "Quad"}, *extra_nodes],
           "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2,
                                       **({"material": 0} if material else {})}]}],
           "accessors": [
               {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0],
                "max": [1, 1, 0]},
               {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
               {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}],
           "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48},
                           {"buffer": 0, "byteOffset": 48, "byteLength": 48},
                           {"buffer": 0, "byteOffset": 96, "byteLength": 12}],
           "buffers": [{"byteLength": 108}]}
    if material:
        doc["materials"] = [material]
    if lights is not None:
        doc["extensionsUsed"] = ["KHR_lights_punctual"]
        doc["extensions"] = {"KHR_lights_punctual": {"lights": lights}}
    return write_glb(path, doc, binary)


# -- a model file as the scene -------------------------------------------------------------------

@pytest.mark.gpu
def test_render_a_model_with_no_scene_file_and_its_printed_scene_renders_the_same(tmp_path):
    r = ggl("render", ARM, "-o", tmp_path / "arm.png")
    assert r.exit_code == 0, r.output
    a = png(tmp_path / "arm.png")
    assert a.shape == (480, 640, 3)
    # the model stands out of the studio background in the middle of the frame (framed)
    centre = a[160:320, 213:427].astype(int)
    assert (np.abs(centre - a[5, 5].astype(int)).sum(axis=2) > 60).mean() > 0.05
    r = ggl("render", ARM, "--print-scene")
    assert r.exit_code == 0, r.output
    scene = yaml.safe_load(r.output)
    assert scene["output"]["tone_mapping"] == "pbr_neutral" and scene["camera"]["frame"] == "all"
    assert scene["environment"]["background"] is True
    (tmp_path / "printed.yaml").write_text(r.output)
    assert ggl("render", tmp_path / "printed.yaml", "-o", tmp_path / "printed.png").exit_code == 0
    assert np.array_equal(png(tmp_path / "printed.png"), a)


@pytest.mark.gpu
def test_size_option_and_its_errors(tmp_path):
    r = ggl("render", SCAN_SMALL, "--size", "96x64", "-o", tmp_path / "s.png")
    assert r.exit_code == 0, r.output
    assert png(tmp_path / "s.png").shape == (64, 96, 3)
    for bad in ("96", "0x10", "axb", "99999x10"):
        r = ggl("render", SCAN_SMALL, "--size", bad, "-o", tmp_path / "bad.png")
        assert r.exit_code == 2 and "--size" in r.output, (bad, r.output)
        assert not (tmp_path / "bad.png").exists()
    (tmp_path / "scene.yaml").write_text("ggl: 1\ncamera: {position: [0, 0, 5]}\n")
    r = ggl("render", tmp_path / "scene.yaml", "--size", "10x10")
    assert r.exit_code == 2 and "model files" in r.output


@pytest.mark.gpu
def test_a_model_to_a_folder_plays_its_first_animation(tmp_path):
    r = ggl("render", ARM, "--size", "64x64", "-o", f"{tmp_path / 'frames'}/", "--frames", "0:13")
    assert r.exit_code == 0, r.output
    frames = sorted((tmp_path / "frames").glob("frame_*.png"))
    assert len(frames) == 13
    assert not np.array_equal(png(frames[0]), png(frames[12]))    # the arm moved (clip 0: Wave)
    video = yaml.safe_load(ggl("render", ARM, "-o", "arm.mp4", "--print-scene").output)
    assert video["objects"][0]["clip"] == 0 and video["animation"]["duration"] == pytest.approx(2.0)
    still = yaml.safe_load(ggl("render", ARM, "-o", "arm.png", "--print-scene").output)
    assert "clip" not in still["objects"][0] and "animation" not in still      # a still: every node's own TRS


def test_check_a_model_file(tmp_path):
    assert ggl("check", ARM).exit_code == 0
    assert ggl("check", SCAN_SMALL).exit_code == 0


@pytest.mark.gpu
def test_golden_test_a_folder_of_model_files_with_views(tmp_path):
    models = tmp_path / "models"
    models.mkdir()
    (models / "scan.ply").write_bytes(SCAN_SMALL.read_bytes())
    quad_glb(models / "quad.glb")
    r = ggl("test", models, "--goldens", tmp_path / "g", "--update", "--size", "48x36", "--views", "2")
    assert r.exit_code == 1 or r.exit_code == 0, r.output
    made = sorted(p.name for p in (tmp_path / "g").glob("*.png"))
    assert made == ["quad.frame_0000.png", "quad.frame_0001.png", "scan.frame_0000.png", "scan.frame_0001.png"]
    assert not np.array_equal(png(tmp_path / "g" / "scan.frame_0000.png"), png(tmp_path / "g" / "scan.frame_0001.png"))
    r = ggl("test", models, "--goldens", tmp_path / "g", "--size", "48x36", "--views", "2", "--no-report")
    assert r.exit_code == 0, r.output
    assert "4 pass" in r.output


# -- PLY and STL -----------------------------------------------------------------------------------

def _scene(mesh: Path, **obj) -> dict:
    return {"ggl": 1, "output": {"width": 96, "height": 72, "samples": 1},
            "camera": {"position": [0.6, 0.5, 1.1], "target": [0, 0.06, 0], "fov": 45},
            "lights": [{"type": "directional", "direction": [-0.4, -1, -0.3]}],
            "objects": [{"name": "m", "mesh": str(mesh), **obj}]}


def _ascii_ply_to_binary(src: Path, dst: Path, order: str) -> None:
    lines = src.read_text().splitlines()
    end = lines.index("end_header")
    head = [ln.replace("format ascii 1.0", f"format binary_{order}_endian 1.0") for ln in lines[:end + 1]]
    props = [ln.split() for ln in head if ln.startswith("property")]
    dtype = [(p[2], {"float": "f4", "uchar": "u1"}[p[1]]) for p in props]
    rows = [ln.split() for ln in lines[end + 1:] if ln.strip()]
    rec = np.empty(len(rows), dtype=[(n, ("<" if order == "little" else ">") + t) for n, t in dtype])
    for j, (name, _) in enumerate(dtype):
        rec[name] = [float(r[j]) for r in rows]
    dst.write_bytes(("\n".join(head) + "\n").encode() + rec.tobytes())


@pytest.mark.gpu
def test_ascii_and_binary_ply_render_the_same_bytes(render_dict, tmp_path):
    for order in ("little", "big"):
        _ascii_ply_to_binary(SCAN_SMALL, tmp_path / f"scan_{order}.ply", order)
    a = render_dict(_scene(SCAN_SMALL, point_size=3))
    for order in ("little", "big"):
        b = render_dict(_scene(tmp_path / f"scan_{order}.ply", point_size=3))
        assert np.array_equal(a, b), order
    assert (a.max(axis=2) > 20).mean() > 0.05      # the points are there


def _stl_to_ascii(src: Path, dst: Path) -> int:
    data = src.read_bytes()
    n = struct.unpack_from("<I", data, 80)[0]
    rec = np.frombuffer(data, dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")], count=n, offset=84)
    out = ["solid converted"]
    for r in rec:
        out.append("facet normal {:.9g} {:.9g} {:.9g}".format(*r["n"]))
        out.append("outer loop")
        out.extend("vertex {:.9g} {:.9g} {:.9g}".format(*v) for v in r["v"])
        out.append("endloop")
        out.append("endfacet")
    out.append("endsolid converted")
    dst.write_text("\n".join(out) + "\n")
    return n


@pytest.mark.gpu
def test_ascii_and_binary_stl_render_the_same_bytes_and_smooth_false_is_faceted(render_dict, tmp_path):
    teapot = shared_assets() / "ply-stl-samples" / "trimesh" / "teapot.stl"
    assert _stl_to_ascii(teapot, tmp_path / "teapot_ascii.stl") > 100
    scene = _scene(teapot)
    scene["camera"] = {"frame": "all", "position": [1, 1.2, 2], "target": [0, 0, 0], "fov": 40}
    a = render_dict(scene)
    scene["objects"][0]["mesh"] = str(tmp_path / "teapot_ascii.stl")
    b = render_dict(scene)
    assert np.array_equal(a, b)
    scene["objects"][0]["smooth"] = False
    c = render_dict(scene)
    assert not np.array_equal(b, c)
    from ggl_cli.assets.library import FLAT_PREFIX, AssetLibrary
    lib = AssetLibrary(use_disk_cache=False)
    key = lib.mesh_key(str(teapot), tmp_path)
    smooth, flat = lib.mesh(key), lib.mesh(FLAT_PREFIX + key)
    assert smooth.vertex_count < 3 * smooth.triangle_count           # welded: shared vertices
    assert flat.vertex_count == 3 * flat.triangle_count == 3 * smooth.triangle_count
    corner_normals = flat.normals[flat.indices]                      # (T, 3, 3): one normal per facet
    assert np.allclose(corner_normals[:, 0], corner_normals[:, 1]) and np.allclose(corner_normals[:, 0],
                                                                                    corner_normals[:, 2])


def _one_point_ply(path: Path, rgb=(255, 0, 0), normal=None) -> Path:
    props = "property float x\nproperty float y\nproperty float z\n"
    values = "0 0 0"
    if normal is not None:
        props += "property float nx\nproperty float ny\nproperty float nz\n"
        values += " " + " ".join(str(c) for c in normal)
    props += "property uchar red\nproperty uchar green\nproperty uchar blue\n"
    values += " " + " ".join(str(c) for c in rgb)
    path.write_text(f"ply\nformat ascii 1.0\nelement vertex 1\n{props}end_header\n{values}\n")
    return path


@pytest.mark.gpu
def test_a_point_is_a_round_disc_of_point_size_pixels_in_its_colour(render_dict, tmp_path):
    scene = {"ggl": 1, "output": {"width": 64, "height": 64, "samples": 1},
             "camera": {"position": [0, 0, 3], "target": [0, 0, 0], "fov": 40},
             "materials": {"white": {"diffuse": [1, 1, 1]}},
             "objects": [{"name": "p", "mesh": str(_one_point_ply(tmp_path / "p.ply")), "point_size": 30,
                          "material": "white"}]}
    img = render_dict(scene)
    assert tuple(img[32, 32]) == (255.0, 0.0, 0.0)               # unlit: the vertex colour itself
    lit = img.max(axis=2) > 0
    assert abs(lit.sum() - np.pi * 15 ** 2) < 0.1 * np.pi * 15 ** 2   # a disc of diameter 30
    assert not lit[32 - 14, 32 - 14] and lit[32, 32 - 13]         # its square's corner is dropped


@pytest.mark.gpu
def test_points_with_normals_are_lit(render_dict, tmp_path):
    def shot(normal):
        return render_dict({"ggl": 1, "output": {"width": 32, "height": 32, "samples": 1},
                            "camera": {"position": [0, 0, 3], "target": [0, 0, 0], "fov": 40},
                            "lights": [{"type": "directional", "direction": [0, 0, -1]}],
                            "materials": {"white": {"diffuse": [1, 1, 1]}},
                            "objects": [{"name": "p", "mesh": str(_one_point_ply(tmp_path / f"n{normal[2]}.ply",
                                                                                  (255, 255, 255), normal)),
                                         "point_size": 10, "material": "white"}]})[16, 16]
    towards, away = shot((0, 0, 1)), shot((0, 0, -1))
    assert towards.min() > 200 and away.max() < 60


# -- glTF in scenes ------------------------------------------------------------------------------

def _gltf_scene(model: Path, **obj) -> dict:
    return {"ggl": 1, "output": {"width": 48, "height": 48, "samples": 1},
            "camera": {"position": [0, 0, 4], "target": [0, 0, 0], "fov": 45},
            "objects": [{"name": "q", "mesh": str(model), **obj}]}


@pytest.mark.gpu
def test_khr_lights_punctual_lights_join_the_scene(render_dict, tmp_path):
    dark = render_dict(_gltf_scene(quad_glb(tmp_path / "plain.glb")))
    lit_node = {"name": "Lamp", "translation": [0, 0, 2], "extensions": {"KHR_lights_punctual": {"light": 0}}}
    lights = [{"type": "point", "color": [1, 1, 1], "intensity": 8}]
    lit = render_dict(_gltf_scene(quad_glb(tmp_path / "lit.glb", [lit_node], lights)))
    assert dark[24, 24].max() < 5 and lit[24, 24].min() > 60
    # the inverse square: the centre (distance 2) brighter than a corner (distance ~2.4)
    assert lit[24, 24].mean() > lit[40, 40].mean()
    # a spot along the node's -Z: lit inside its outer cone (half angle 0.3 rad: radius 0.62 at
    # the quad), dark outside, and dimmer towards the edge (the extension's smooth falloff)
    spot = [{"type": "spot", "intensity": 8, "spot": {"innerConeAngle": 0.05, "outerConeAngle": 0.3}}]
    img = render_dict(_gltf_scene(quad_glb(tmp_path / "spot.glb", [lit_node], spot)))
    half = 4 * np.tan(np.radians(22.5))              # the view's half height at the quad: 48 px span
    px = lambda r: round(24 + r / half * 24)         # noqa: E731  (world x on the quad -> column)
    assert img[24, 24].min() > 60
    assert img[24, px(0.75)].max() < 3 and img[24, px(0.45)].mean() < img[24, px(0.1)].mean()


@pytest.mark.gpu
def test_a_file_camera_is_the_main_camera_and_unknown_ones_are_errors(render_dict, tmp_path):
    cam_node = {"name": "Cam", "camera": 0, "translation": [0, 0, 3]}
    model = quad_glb(tmp_path / "cam.glb", [cam_node])
    doc_path = model
    data = bytearray(doc_path.read_bytes())
    # add the camera definition by rebuilding the file
    js_len = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20:20 + js_len])
    doc["cameras"] = [{"type": "perspective", "perspective": {"yfov": 0.9, "znear": 0.1, "zfar": 50}, "name": "Main"}]
    binary = bytes(data[20 + js_len + 8:])
    write_glb(model, doc, binary)
    scene = _gltf_scene(model, shading="unlit", material="w")
    scene["materials"] = {"w": {"diffuse": [1, 1, 1]}}
    scene["camera"] = {"use": "q/Main"}
    by_name = render_dict(scene)
    scene["camera"] = {"use": "q/0"}
    assert np.array_equal(render_dict(scene), by_name)
    # the quad (2 x 2 at distance 3, yfov 0.9 rad) covers the expected share of the height
    half = np.tan(0.45) * 3
    rows = (by_name.max(axis=2) > 128).any(axis=1).sum()
    assert abs(rows - 48 * 1.0 / half) <= 2
    scene["camera"] = {"use": "q/Nope"}
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(scene))
    r = ggl("render", tmp_path / "bad.yaml", "-o", tmp_path / "bad.png")
    assert r.exit_code == 2 and "q/Nope" in r.output and "Main" in r.output
    assert not (tmp_path / "bad.png").exists()


@pytest.mark.gpu
def test_tracks_on_a_files_nodes_and_their_errors(render_dict, tmp_path):
    base = {"ggl": 1, "output": {"width": 64, "height": 64, "samples": 1},
            "camera": {"position": [0.3, 0.6, 2.4], "target": [0, 0.5, 0], "fov": 45},
            "lights": [{"type": "directional", "direction": [0, -1, -1], "intensity": 3}],
            "animation": {"fps": 1, "frames": 3},
            "objects": [{"name": "arm", "mesh": str(ARM)}]}
    rest = render_dict(base)
    base["animation"]["tracks"] = [{"target": "objects.arm.Elbow.rotation", "keys": [[0, [0, 0, 0]], [2, [0, 0, 80]]]}]
    (tmp_path / "t.yaml").write_text(yaml.safe_dump(base))
    from ggl_cli.pipeline import Renderer
    with Renderer() as r:
        f0 = r.render(tmp_path / "t.yaml", frame=0).pixels
        f2 = r.render(tmp_path / "t.yaml", frame=2).pixels
    assert np.array_equal(f0, rest) and not np.array_equal(f2, rest)
    base["animation"]["tracks"][0]["target"] = "objects.arm.Knee.rotation"
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(base))
    r = ggl("render", tmp_path / "bad.yaml", "-o", tmp_path / "bad.png")
    assert r.exit_code == 2 and "Knee" in r.output and "Elbow" in r.output


def test_clip_errors_name_the_place(tmp_path):
    scene = {"ggl": 1, "camera": {"position": [0, 1, 3]},
             "objects": [{"name": "arm", "mesh": str(ARM), "clip": "Dance"}]}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(scene))
    r = ggl("check", tmp_path / "s.yaml")
    assert r.exit_code == 2 and "Dance" in r.output and "'Wave'" in r.output and "s.yaml:" in r.output
    scene["objects"][0] = {"name": "box", "mesh": "cube", "clip": "Wave"}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(scene))
    r = ggl("check", tmp_path / "s.yaml")
    assert r.exit_code == 2 and "needs a glTF model" in r.output


@pytest.mark.gpu
@pytest.mark.slow
def test_jobs_render_an_animated_gltf_sequence_byte_identically(tmp_path):
    scene = yaml.safe_load((ROOT / "scenes" / "gltf_arm.yaml").read_text())
    scene["output"].update(width=64, height=64)
    scene["environment"]["source"] = str(ROOT / "assets" / "hdr" / "studio.hdr")
    scene["objects"][0]["mesh"] = str(ARM)
    scene.pop("ground")
    (tmp_path / "arm.yaml").write_text(yaml.safe_dump(scene))
    for jobs in (1, 2):
        r = ggl("render", tmp_path / "arm.yaml", "-o", f"{tmp_path / f'j{jobs}'}/", "--frames", "0:6",
                "--jobs", jobs, "--quiet")
        assert r.exit_code == 0, r.output
    for k in range(6):
        a = (tmp_path / "j1" / f"frame_{k:04d}.png").read_bytes()
        assert a == (tmp_path / "j2" / f"frame_{k:04d}.png").read_bytes(), k


# -- hostile files through the CLI ---------------------------------------------------------------

@pytest.mark.parametrize("name,content,expect", [
    ("bad_magic.glb", b"glTX" + b"\0" * 40, "bad.glb"),
    ("short.glb", struct.pack("<III", 0x46546C67, 2, 9999) + b"\0" * 8, "9999 bytes"),
    ("cycle.gltf", json.dumps({"asset": {"version": "2.0"}, "nodes": [{"children": [1]}, {"children": [0]}]}).encode(),
     "nodes"),
    ("huge.ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\nproperty float x\n"
                 b"property float y\nproperty float z\nend_header\n" + b"\0" * 64, "vertex"),
    ("huge.stl", b"\0" * 80 + struct.pack("<I", 1_000_000_000) + b"\0" * 100, "huge.stl"),
])
def test_hostile_model_files_are_exit_2_with_the_file_named_and_nothing_written(tmp_path, name, content, expect):
    f = tmp_path / name
    f.write_bytes(content)
    out = tmp_path / "out.png"
    r = ggl("render", f, "-o", out)
    assert r.exit_code == 2, r.output
    assert name in r.output and "Traceback" not in r.output
    assert expect.replace("bad.glb", name) in r.output or expect in r.output.lower()
    assert not out.exists()
    scene = {"ggl": 1, "camera": {"position": [0, 1, 3]}, "objects": [{"name": "x", "mesh": str(f)}]}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(scene))
    r = ggl("render", tmp_path / "s.yaml", "-o", out)
    assert r.exit_code == 2 and name in r.output and not out.exists()


@pytest.mark.gpu
def test_frame_and_follow_rigs_address_a_files_nodes(tmp_path):
    from ggl_cli.assets.library import AssetLibrary
    from ggl_cli.compile.evaluate import evaluate, frame_time
    from ggl_cli.compile.frame import compile_frame
    from ggl_cli.compile.nodes import node_frame, split_node_ref
    from ggl_cli.schema.validate import parse_scene_file
    base = {"ggl": 1, "output": {"width": 64, "height": 64, "samples": 1},
            "animation": {"fps": 4, "frames": 8},
            "objects": [{"name": "arm", "mesh": str(ARM), "clip": "Wave", "position": [1, 0, 0]}]}
    lib = AssetLibrary(use_disk_cache=False)

    def camera(cam: dict, frame: int):
        (tmp_path / "s.yaml").write_text(yaml.safe_dump({**base, "camera": cam}))
        parsed = parse_scene_file(tmp_path / "s.yaml")
        rl = compile_frame(parsed, lib, frame)
        return parsed, rl.passes[-1], rl
    # follow: the camera keeps its offset in the wrist's frame as the clip moves the wrist
    parsed, *_ = camera({"rig": {"type": "follow", "object": "arm.Wrist", "offset": [0, 0, 2]}}, 0)
    eyes = []
    for k in (0, 3):
        parsed, _, rl = camera({"rig": {"type": "follow", "object": "arm.Wrist", "offset": [0, 0, 2]}}, k)
        inst = evaluate(parsed, frame_time(parsed.scene, k), k)
        f = node_frame(parsed, lib, inst, split_node_ref(inst.objects, "arm.Wrist"))
        main = next(p for p in rl.passes if (p.data is not None and p.target.endswith("main")) or p.name == "main")
        eye = np.asarray(main.data.camera.eye)
        assert np.allclose(eye, f[:3, 3] + f[:3, :3] @ [0, 0, 2], atol=1e-4)
        eyes.append(eye)
    assert np.linalg.norm(eyes[0] - eyes[1]) > 0.05          # the wrist moved, so did the camera
    # frame: [arm.Wrist] encloses the vertices the wrist moves (the hand, at the top of the arm)
    from ggl_cli.compile.nodes import node_spheres

    def hand_offset(names):
        parsed, _, rl = camera({"position": [0, 0.5, 3], "frame": names}, 0)
        main = next(p for p in rl.passes if p.name == "main")
        inst = evaluate(parsed, 0.0, 0)
        hand = node_spheres(parsed, lib, inst, split_node_ref(inst.objects, "arm.Wrist"))[0]
        clip = main.data.camera.view_projection.astype(np.float64) @ np.append(hand[:3], 1.0)
        return float(np.linalg.norm(clip[:2] / clip[3])), hand
    centred, hand = hand_offset(["arm.Wrist"])
    assert hand[1] > 0.75 and 0.02 < hand[3] < 0.3             # the hand: high up, small
    assert centred < 0.01 < 0.1 < hand_offset(["arm"])[0]


@pytest.mark.gpu
def test_a_map_on_the_other_uv_set_reads_it(render_dict, tmp_path):
    """An occlusion map on TEXCOORD_1 while the base colour is on TEXCOORD_0 (lightmapped AO, as
    exporters write it): the occlusion reads set 1."""
    import io
    png_img = io.BytesIO()
    half = np.zeros((8, 8, 3), np.uint8)
    half[:, 4:] = 255                                   # occlusion: left half black, right half white
    Image.fromarray(half).save(png_img, "PNG")
    img_bytes = png_img.getvalue()
    pos = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    nrm = np.tile(np.array([0, 0, 1], np.float32), (4, 1))
    uv0 = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], np.float32)            # spans the image
    uv1 = np.full((4, 2), 0.9, np.float32)                                   # always the white half
    idx = np.array([0, 1, 2, 0, 2, 3], np.uint16)
    parts = [pos.tobytes(), nrm.tobytes(), uv0.tobytes(), uv1.tobytes(), idx.tobytes(), img_bytes]
    views, off = [], 0
    for p in parts:
        views.append({"buffer": 0, "byteOffset": off, "byteLength": len(p)})
        off += len(p) + (-len(p)) % 4
    binary = b"".join(p + b"\0" * ((-len(p)) % 4) for p in parts)

    def doc(texcoord: int) -> dict:
        return {"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
                "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2,
                                                           "TEXCOORD_1": 3}, "indices": 4, "material": 0}]}],
                "materials": [{"pbrMetallicRoughness": {"metallicFactor": 0, "roughnessFactor": 1},
                               "occlusionTexture": {"index": 0, "texCoord": texcoord}}],
                "textures": [{"source": 0}], "images": [{"bufferView": 5, "mimeType": "image/png"}],
                "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
                               "min": [-1, -1, 0], "max": [1, 1, 0]},
                              {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
                              {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"},
                              {"bufferView": 3, "componentType": 5126, "count": 4, "type": "VEC2"},
                              {"bufferView": 4, "componentType": 5123, "count": 6, "type": "SCALAR"}],
                "bufferViews": views, "buffers": [{"byteLength": len(binary)}]}
    shots = {}
    for tc in (0, 1):
        scene = _gltf_scene(write_glb(tmp_path / f"ao{tc}.glb", doc(tc), binary))
        scene["lights"] = [{"type": "ambient", "intensity": 3.0}]
        shots[tc] = render_dict(scene)
    left, right = (16, 14), (16, 34)
    assert shots[0][left].max() < 5 < shots[0][right].min()                 # set 0: the image's halves
    assert shots[1][left].min() > 20 and np.allclose(shots[1][left], shots[1][right], atol=2)   # set 1: white


@pytest.mark.gpu
def test_ext_texture_webp_images_are_decoded(render_dict, tmp_path):
    """EXT_texture_webp (web-optimised GLBs): the WebP source wins over the fallback PNG."""
    import io
    def encoded(colour, fmt):
        out = io.BytesIO()
        Image.new("RGB", (8, 8), colour).save(out, fmt)
        return out.getvalue()
    webp, png_bytes = encoded((255, 0, 0), "WEBP"), encoded((0, 0, 255), "PNG")
    pos = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    uv = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], np.float32)
    idx = np.array([0, 1, 2, 0, 2, 3], np.uint16)
    parts = [pos.tobytes(), uv.tobytes(), idx.tobytes(), webp, png_bytes]
    views, off = [], 0
    for p in parts:
        views.append({"buffer": 0, "byteOffset": off, "byteLength": len(p)})
        off += len(p) + (-len(p)) % 4
    binary = b"".join(p + b"\0" * ((-len(p)) % 4) for p in parts)
    doc = {"asset": {"version": "2.0"}, "extensionsUsed": ["EXT_texture_webp"], "scenes": [{"nodes": [0]}],
           "nodes": [{"mesh": 0}],
           "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0}]}],
           "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}},
                          "extensions": {"KHR_materials_unlit": {}}}],
           "extensionsRequired": [],
           "textures": [{"source": 1, "extensions": {"EXT_texture_webp": {"source": 0}}}],
           "images": [{"bufferView": 3, "mimeType": "image/webp"}, {"bufferView": 4, "mimeType": "image/png"}],
           "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
                          "min": [-1, -1, 0], "max": [1, 1, 0]},
                         {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
                         {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}],
           "bufferViews": views, "buffers": [{"byteLength": len(binary)}]}
    doc["extensionsUsed"].append("KHR_materials_unlit")
    img = render_dict(_gltf_scene(write_glb(tmp_path / "webp.glb", doc, binary)))
    r, g, b = img[24, 24]
    assert r > 200 and g < 30 and b < 30, img[24, 24]


@pytest.mark.gpu
def test_color_0_alpha_multiplies_a_blended_materials_alpha(render_dict, tmp_path):
    pos = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    col = np.tile(np.array([1, 1, 1, 0.25], np.float32), (4, 1))
    idx = np.array([0, 1, 2, 0, 2, 3], np.uint16)
    parts = [pos.tobytes(), col.tobytes(), idx.tobytes()]
    views, off = [], 0
    for p in parts:
        views.append({"buffer": 0, "byteOffset": off, "byteLength": len(p)})
        off += len(p)
    binary = b"".join(parts)

    def doc(mode: str) -> dict:
        return {"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_materials_unlit"], "scenes": [{"nodes": [0]}],
                "nodes": [{"mesh": 0}],
                "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "COLOR_0": 1}, "indices": 2,
                                            "material": 0}]}],
                "materials": [{"alphaMode": mode, "extensions": {"KHR_materials_unlit": {}}}],
                "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
                               "min": [-1, -1, 0], "max": [1, 1, 0]},
                              {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC4"},
                              {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}],
                "bufferViews": views, "buffers": [{"byteLength": len(binary)}]}
    shots = {}
    for mode in ("BLEND", "OPAQUE"):
        scene = _gltf_scene(write_glb(tmp_path / f"{mode}.glb", doc(mode), binary))
        scene["output"].update(background=[0, 0, 1], color_space="linear")
        shots[mode] = render_dict(scene)[24, 24] / 255.0
    assert np.allclose(shots["OPAQUE"], [1, 1, 1], atol=0.01)                 # OPAQUE ignores alpha
    assert np.allclose(shots["BLEND"], [0.25, 0.25, 1.0], atol=0.01)          # 0.25 white over blue


def test_a_corrupt_image_inside_a_glb_is_exit_2_naming_it(tmp_path):
    glb = shared_assets() / "gltf-khronos-samples" / "BoxTextured" / "glTF-Binary" / "BoxTextured.glb"
    data = bytearray(glb.read_bytes())
    js_len = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20:20 + js_len])
    view = doc["bufferViews"][doc["images"][0]["bufferView"]]
    start = 20 + js_len + 8 + view.get("byteOffset", 0)
    data[start + 100:start + view["byteLength"]] = bytes(view["byteLength"] - 100)   # the PNG cut short
    bad = tmp_path / "bad.glb"
    bad.write_bytes(bytes(data))
    for cmd in (("check", bad), ("render", bad, "-o", tmp_path / "bad.png")):
        r = ggl(*cmd)
        assert r.exit_code == 2 and "bad.glb: images[0]: corrupt or truncated PNG image" in r.output, r.output
    assert not (tmp_path / "bad.png").exists()


@pytest.mark.gpu
def test_a_maps_own_texture_transform(render_dict, tmp_path):
    """KHR_texture_transform on the emissive map only (the occlusion map, first, has none): the
    emissive pattern is shifted by half the image, the rest is not."""
    import io

    def png_of(pixels):
        out = io.BytesIO()
        Image.fromarray(pixels).save(out, "PNG")
        return out.getvalue()
    halves = np.zeros((8, 8, 3), np.uint8)
    halves[:, 4:] = 255                                   # left black, right white
    white = np.full((8, 8, 3), 255, np.uint8)
    pos = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    nrm = np.tile(np.array([0, 0, 1], np.float32), (4, 1))
    uv = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], np.float32)
    idx = np.array([0, 1, 2, 0, 2, 3], np.uint16)
    parts = [pos.tobytes(), nrm.tobytes(), uv.tobytes(), idx.tobytes(), png_of(white), png_of(halves)]
    views, off = [], 0
    for p in parts:
        views.append({"buffer": 0, "byteOffset": off, "byteLength": len(p)})
        off += len(p) + (-len(p)) % 4
    binary = b"".join(p + b"\0" * ((-len(p)) % 4) for p in parts)

    def doc(offset):
        emissive = {"index": 1}
        if offset is not None:
            emissive["extensions"] = {"KHR_texture_transform": {"offset": offset}}
        return {"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_texture_transform"],
                "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
                "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2},
                                            "indices": 3, "material": 0}]}],
                "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1]},
                               "occlusionTexture": {"index": 0}, "emissiveTexture": emissive,
                               "emissiveFactor": [1, 1, 1]}],
                "samplers": [{"magFilter": 9728, "minFilter": 9728}],
                "textures": [{"source": 0, "sampler": 0}, {"source": 1, "sampler": 0}],
                "images": [{"bufferView": 4, "mimeType": "image/png"}, {"bufferView": 5, "mimeType": "image/png"}],
                "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
                               "min": [-1, -1, 0], "max": [1, 1, 0]},
                              {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
                              {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"},
                              {"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"}],
                "bufferViews": views, "buffers": [{"byteLength": len(binary)}]}
    shots = {}
    for name, offset in (("plain", None), ("shifted", [0.5, 0.0])):
        shots[name] = render_dict(_gltf_scene(write_glb(tmp_path / f"{name}.glb", doc(offset), binary)))
    left, right = (24, 14), (24, 34)
    assert shots["plain"][left].max() < 10 and shots["plain"][right].min() > 200
    assert shots["shifted"][left].min() > 200 and shots["shifted"][right].max() < 10
