"""The Python API (``import ggl_cli as ggl``, CONTRACT.md "Python API"): the pixels are the
bytes ``ggl render`` writes for the same scene (a file, the same scene as a dict or a Scene,
one frame or a sequence's frames, with extra outputs), errors are exceptions with the command
line's messages, and the API prints nothing, exits never and leaves signal handlers alone."""

from __future__ import annotations

import io
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

import ggl_cli as ggl

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "scenes"

gpu = pytest.mark.gpu


def cli(*args, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env.pop("CI", None)
    return subprocess.run([sys.executable, "-m", "ggl_cli.cli.entry", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, env=env, timeout=300)


def decoded(path: Path) -> np.ndarray:
    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"))


@pytest.fixture(scope="module")
def api():
    with ggl.Renderer() as r:
        yield r


# -- import --------------------------------------------------------------------------------

def test_import_loads_neither_opengl_nor_typer_nor_the_models():
    code = ("import sys, ggl_cli\n"
            "heavy = ('moderngl', 'glcontext', 'typer', 'click', 'pydantic', 'numpy', 'PIL', 'yaml')\n"
            "print(','.join(m for m in heavy if m in sys.modules))\n"
            "print(ggl_cli.__version__)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded, version = out.stdout.splitlines()
    assert loaded == ""
    assert version == ggl.__version__


def test_the_public_names_resolve_and_nothing_else_does():
    for name in ggl.__all__:
        assert getattr(ggl, name) is not None, name
        assert name in dir(ggl)
    assert ggl.Scene.__name__ == "Scene" and ggl.Scene.model_fields["ggl"].is_required()
    assert issubclass(ggl.SceneError, ggl.GglError) and issubclass(ggl.AssetError, ggl.GglError)
    with pytest.raises(AttributeError, match="no attribute 'rendr'"):
        ggl.rendr  # noqa: B018
    assert (ROOT / "ggl_cli" / "py.typed").is_file()


# -- the same pixels as ggl render ------------------------------------------------------------

@gpu
def test_a_still_file_dict_and_scene_give_the_cli_bytes(api, tmp_path, monkeypatch):
    scene = SCENES / "fig_directional_top.yaml"
    r = cli("render", scene, "-o", tmp_path / "cli.png", "-q", cwd=ROOT)
    assert r.returncode == 0, r.stderr
    want = decoded(tmp_path / "cli.png")
    assert np.array_equal(ggl.render(scene), want)                    # a path
    res = api.render(str(scene))
    assert np.array_equal(res.pixels, want) and res.frame == 0 and res.pixels.dtype == np.uint8
    assert res.save(tmp_path / "api.png").read_bytes() == (tmp_path / "cli.png").read_bytes()
    assert res.png() == (tmp_path / "cli.png").read_bytes()
    data = yaml.safe_load(scene.read_text(encoding="utf-8"))
    monkeypatch.chdir(tmp_path)                                        # base_dir, not the cwd
    assert np.array_equal(api.render(data, base_dir=SCENES).pixels, want)
    built = ggl.Scene.model_validate(data)
    assert np.array_equal(api.render(built, base_dir=SCENES).pixels, want)
    loaded = ggl.load(scene)                                           # remembers its folder
    assert loaded == built
    assert np.array_equal(api.render(loaded).pixels, want)
    again = ggl.Scene.model_validate(yaml.safe_load(loaded.to_yaml()))
    assert again == loaded
    assert np.array_equal(api.render(again, base_dir=SCENES).pixels, want)


@gpu
def test_a_frame_of_an_animated_scene_and_frames_give_the_cli_bytes(api, tmp_path):
    scene = SCENES / "turntable.yaml"
    r = cli("render", scene, "-o", tmp_path / "f7.png", "--frame", "7", "-q", cwd=ROOT)
    assert r.returncode == 0, r.stderr
    r = cli("render", scene, "-o", f"{tmp_path / 'seq'}/", "--frames", "20:23", "-q", cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert np.array_equal(ggl.render(scene, frame=7), decoded(tmp_path / "f7.png"))
    res = api.render(scene, frame=7)
    assert res.png() == (tmp_path / "f7.png").read_bytes()             # the frame's metadata too
    got = list(api.frames(scene, range(20, 23)))
    assert [g.frame for g in got] == [20, 21, 22]
    for g in got:
        frame_file = tmp_path / "seq" / f"frame_{g.frame:04d}.png"
        assert g.png() == frame_file.read_bytes(), frame_file.name
    assert not np.array_equal(got[0].pixels, got[1].pixels)           # it turns


@gpu
def test_extra_outputs_are_the_cli_files(api, tmp_path):
    scene = SCENES / "shadows.yaml"
    (tmp_path / "cli").mkdir()
    r = cli("render", scene, "-o", tmp_path / "cli" / "shadows.png", "--aov", "depth,normal,id", "-q", cwd=ROOT)
    assert r.returncode == 0, r.stderr
    res = api.render(scene, aovs=("id", "depth", "normal"))
    assert list(res.aovs) == ["depth", "normal", "id"]
    assert res.aovs["depth"].shape == res.pixels.shape[:2] and res.aovs["normal"].shape == res.pixels.shape
    (tmp_path / "api").mkdir()
    res.save(tmp_path / "api" / "shadows.png")
    for suffix in (".png", ".depth.png", ".normal.png", ".id.png", ".id.json"):
        a, b = tmp_path / "api" / f"shadows{suffix}", tmp_path / "cli" / f"shadows{suffix}"
        assert a.read_bytes() == b.read_bytes(), suffix
    pixels, aovs = ggl.render(scene, aovs=["depth"])
    assert np.array_equal(pixels, res.pixels) and np.array_equal(aovs["depth"], res.aovs["depth"])


@gpu
def test_python_values_in_a_dict_are_taken_as_yaml_would_give_them(api):
    base = {"ggl": 1, "output": {"width": 48, "height": 32, "samples": 1},
            "camera": {"position": [0, 1, 4]}, "lights": [{"type": "directional", "direction": [-1, -1, -1]}],
            "materials": {"m": {"diffuse": [0.8, 0.2, 0.1]}}, "objects": [{"mesh": "cube", "material": "m"}]}
    want = api.render(base).pixels
    assert want.shape == (32, 48, 3) and want.max() > 50
    numpyish = {**base, "camera": {"position": np.array([0.0, 1.0, 4.0])},
                "lights": [{"type": "directional", "direction": (np.float32(-1), -1, np.int64(-1))}]}
    assert np.array_equal(api.render(numpyish).pixels, want)
    moved = {**base, "camera": {"position": [0, 1.5, 4]}}
    assert not np.array_equal(api.render(moved).pixels, want)


@gpu
def test_a_scene_with_shots_as_data(api, tmp_path):
    scene = SCENES / "shots.yaml"
    data = yaml.safe_load(scene.read_text(encoding="utf-8"))
    a = api.render(scene, frame=36)
    b = api.render(data, frame=36, base_dir=SCENES)
    assert a.shot == b.shot is not None
    assert np.array_equal(a.pixels, b.pixels)


# -- results -----------------------------------------------------------------------------------

@gpu
def test_a_result_is_an_image_in_every_form(api):
    res = api.render({"ggl": 1, "output": {"width": 40, "height": 30, "samples": 1, "background": [1, 0, 0]},
                      "camera": {"position": [0, 0, 5]}})
    assert np.array_equal(res.pixels[0, 0], [255, 0, 0])
    img = res.image()
    assert img.mode == "RGB" and img.size == (40, 30) and np.array_equal(np.asarray(img), res.pixels)
    with Image.open(io.BytesIO(res._repr_png_())) as im:
        assert np.array_equal(np.asarray(im.convert("RGB")), res.pixels)
    assert np.asarray(res) is res.pixels
    assert (res.width, res.height) == (40, 30)
    assert repr(res).startswith("<ggl.Result 40x30 frame 0")
    info = api.gl_info()
    assert info["renderer"] and info["version"] and set(info) == {"renderer", "version", "vendor", "backend"}


def test_a_closed_renderer_refuses_to_render():
    r = ggl.Renderer()
    r.close()
    with pytest.raises(RuntimeError, match="closed"):
        r.render({"ggl": 1, "camera": {"position": [0, 0, 5]}})


# -- errors ----------------------------------------------------------------------------------

def messages(exc: ggl.GglError) -> list[str]:
    return str(exc).splitlines()


def test_a_misspelt_key_in_a_dict_reads_as_the_cli_message_without_a_file(capfd):
    with pytest.raises(ggl.SceneError) as e:
        ggl.render({"ggl": 1, "camera": {"positon": [0, 1, 4]}})
    assert messages(e.value) == ["camera.positon: unknown key 'positon' (did you mean 'position'?)"]
    assert capfd.readouterr() == ("", "")


def test_dict_and_file_report_the_same_problems(tmp_path, capfd):
    data = {"ggl": 1, "camera": {"position": [0, 1, 4]},
            "lights": [{"type": "point", "position": [0, 2, 0], "attenuation": {"linear": "fast"}}],
            "objects": [{"mesh": "cube", "scale": -1}, {"mesh": "cube", "shadng": "phong"}]}
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    with pytest.raises(ggl.SceneError) as from_dict:
        ggl.check(data, base_dir=tmp_path)
    with pytest.raises(ggl.SceneError) as from_file:
        ggl.check(path)
    d = messages(from_dict.value)
    f = messages(from_file.value)
    assert len(d) == len(f) == 3
    assert all(line.startswith(f"{path}:") for line in f)
    assert sorted(d) == sorted(line.split(": ", 1)[1] for line in f)   # file:line:col dropped, the rest equal
    assert "lights[0].attenuation.linear: Input should be a valid number (got 'fast')" in d
    assert capfd.readouterr() == ("", "")


@gpu
def test_missing_files_name_the_key_and_the_path(tmp_path, capfd):
    with pytest.raises(ggl.SceneError) as e:
        ggl.render({"ggl": 1, "camera": {"position": [0, 1, 4]},
                    "objects": [{"mesh": "cube"}, {"mesh": "models/nope.obj"}]}, base_dir=tmp_path)
    assert messages(e.value) == [f"objects[1].mesh: mesh file not found: {tmp_path / 'models' / 'nope.obj'}"]
    (tmp_path / "broken.obj").write_text("v 0 0 0\nv 1 0 0\nf 1 2 7\n", encoding="utf-8")
    with pytest.raises(ggl.AssetError) as e:
        ggl.render({"ggl": 1, "camera": {"position": [0, 1, 4]}, "objects": [{"mesh": "broken.obj"}]},
                   base_dir=tmp_path)
    assert str(e.value).startswith(f"{tmp_path / 'broken.obj'}:3")   # the asset's own file:line
    assert capfd.readouterr() == ("", "")


def test_load_reports_at_the_file_lines_and_a_copy_is_data(tmp_path, monkeypatch):
    path = tmp_path / "s.yaml"
    path.write_text("ggl: 1\ncamera: {position: [0, 1, 4]}\nobjects:\n  - {mesh: cube, material: gold}\n",
                    encoding="utf-8")
    with pytest.raises(ggl.SceneError) as e:
        ggl.load(path)
    assert messages(e.value) == [f"{path}:4:28: objects[0].material: unknown material 'gold' (materials: none defined)"]
    with pytest.raises(ggl.SceneError, match=r"s2.yaml: scene file not found"):
        ggl.load(tmp_path / "s2.yaml")
    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", encoding="utf-8")
    path.write_text("ggl: 1\ncamera: {position: [0, 1, 4]}\nobjects:\n  - {mesh: tri.obj}\n", encoding="utf-8")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    scene = ggl.load(path)
    assert ggl.check(scene) == []                              # its paths: beside its file
    copy = scene.model_copy()                                  # data: relative to base_dir or the cwd
    assert ggl.check(copy, base_dir=tmp_path) == []
    with pytest.raises(ggl.SceneError) as e:
        ggl.check(copy)
    assert messages(e.value) == [f"objects[0].mesh: mesh file not found: {elsewhere / 'tri.obj'}"]


@gpu
def test_warnings_are_collected_not_printed_and_strict_raises(api, tmp_path, capfd):
    (tmp_path / "tri.obj").write_text("mtllib gone.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", encoding="utf-8")
    scene = {"ggl": 1, "output": {"width": 32, "height": 32, "samples": 1}, "camera": {"position": [0, 0, 4]},
             "objects": [{"mesh": "tri.obj"}]}
    res = api.render(scene, base_dir=tmp_path)
    assert len(res.warnings) == 1 and str(tmp_path / "tri.obj") in res.warnings[0]
    assert "gone.mtl" in res.warnings[0]
    assert ggl.check(scene, base_dir=tmp_path) == res.warnings
    with pytest.raises(ggl.AssetError, match=r"gone\.mtl"):
        ggl.render(scene, base_dir=tmp_path, strict=True)
    assert capfd.readouterr() == ("", "")


@gpu
def test_bad_arguments(api):
    scene = SCENES / "turntable.yaml"
    with pytest.raises(ggl.GglError, match=r"^frame 96: the clip has 96 frames \(0 to 95\)$"):
        api.render(scene, frame=96)
    with pytest.raises(ggl.GglError, match="frame numbers start at 0"):
        list(api.frames(scene, [3, -1]))
    with pytest.raises(ValueError, match="unknown AOV 'depht' \\(did you mean 'depth'\\?\\)"):
        api.render(scene, aovs=["depht"])
    with pytest.raises(TypeError, match="base_dir applies to a scene given as a dict"):
        api.render(scene, base_dir=SCENES)
    with pytest.raises(TypeError, match="not int"):
        api.render(42)                                              # type: ignore[arg-type]
    with pytest.raises(TypeError, match="whole number"):
        api.render(scene, frame=1.5)                                # type: ignore[arg-type]


@gpu
def test_a_sequence_leaves_the_signal_handlers_and_streams_alone(api, capfd):
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    results = list(api.frames({"ggl": 1, "output": {"width": 32, "height": 24, "samples": 1},
                               "camera": {"position": [0, 1, 4]}, "objects": [{"name": "c", "mesh": "cube"}],
                               "animation": {"fps": 24, "duration": 0.25,
                                             "tracks": [{"target": "objects.c.rotation",
                                                         "keys": [[0, [0, 0, 0]], [0.25, [0, 90, 0]]]}]}}))
    assert [r.frame for r in results] == list(range(6))
    assert {s: signal.getsignal(s) for s in before} == before
    assert capfd.readouterr() == ("", "")


# -- Scene -------------------------------------------------------------------------------------

@pytest.mark.parametrize("path", sorted(SCENES.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_scene_round_trips_through_to_yaml(path):
    scene = ggl.load(path)
    again = ggl.Scene.model_validate(yaml.safe_load(scene.to_yaml()))
    assert again == scene


@gpu
def test_a_renderer_left_open_or_dropped_ends_quietly():
    code = ("import gc, ggl_cli as ggl\n"
            "scene = {'ggl': 1, 'output': {'width': 16, 'height': 16}, 'camera': {'position': [0, 0, 3]}}\n"
            "r = ggl.Renderer(); r.render(scene); del r; gc.collect()\n"       # collected: closed
            "kept = ggl.Renderer(); kept.render(scene)\n")                      # open at exit
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert (out.returncode, out.stdout, out.stderr) == (0, "", "")
