"""Shots (CONTRACT.md "Composition"): a scene's ``shots:`` played one after another.

Every frame of a sequence is compared with the scene the shot stands for, written out by hand
and rendered alone (pixels equal): the shot's camera in place of the scene's, its clip, its
local time starting at 0, another scene file at this scene's output size. The resource checks
count the executor's uploads and look at what is resident when the next shot renders. The
hostile cases go through the CLI: exit 2, one ``file:line:col: key: message`` line, nothing written.
"""

from __future__ import annotations

import copy
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from ggl_cli.composition.shots import label, lengths, locate, resolve_shot, shot_option, starts, total_frames
from ggl_cli.errors import OptionError
from ggl_cli.pipeline import Renderer, load_scene
from ggl_cli.schema import models as m

OUTPUT = {"width": 64, "height": 48, "samples": 1, "background": [0.1, 0.1, 0.1]}
LIGHTS = [{"type": "ambient", "color": [0.1, 0.1, 0.1]}, {"type": "directional", "direction": [-1, -1, -1]}]
TRACKS = [{"target": "objects.box.position", "keys": [[0, [-1, 0.5, 0]], [0.125, [1, 0.5, 0]]]},
          {"target": "camera.fov", "keys": [[0, 30], [0.125, 60]]}]
SIDE = {"position": [4, 1.5, 2], "target": [0, 0.5, 0]}
MASTER = {
    "ggl": 1, "output": OUTPUT,
    "camera": {"position": [0, 1, 5], "target": [0, 0.5, 0]},
    "cameras": {"side": SIDE},
    "animation": {"fps": 24, "tracks": TRACKS},
    "lights": LIGHTS,
    "materials": {"red": {"diffuse": [0.8, 0.2, 0.1]}},
    "objects": [{"name": "box", "mesh": "cube", "material": "red"},
                {"name": "tetra", "mesh": "only1.obj", "position": [0, 1.6, 0], "scale": 0.5}],
}
THREE = [{"name": "a", "camera": "side", "frames": 3},
         {"name": "b", "scene": "other.yaml", "duration": 0.125},     # round(0.125 * 24) = 3 frames
         {"frames": 3}]                                               # this scene, its own camera
OTHER = {
    "ggl": 1, "output": {"width": 32, "height": 24, "samples": 4, "background": [0.2, 0.4, 0.6]},
    "camera": {"position": [0, 2, 5], "target": [0, 0.5, 0]},
    "animation": {"fps": 24, "frames": 3,
                  "tracks": [{"target": "objects.box.rotation", "keys": [[0, [0, 0, 0]], [0.125, [0, 90, 0]]]}]},
    "lights": LIGHTS,
    "objects": [{"name": "box", "mesh": "cube", "position": [0, 0.5, 0]},
                {"name": "cone", "mesh": "cone", "position": [1.5, 0.5, 0]}],
}
TETRA = "v 0 1 0\nv -1 -1 1\nv 1 -1 1\nv 0 -1 -1\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n"


def dump(path: Path, data: dict) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def write_scenes(root: Path, shots: list | None = None) -> Path:
    (root / "only1.obj").write_text(TETRA)
    dump(root / "other.yaml", OTHER)
    return dump(root / "master.yaml", dict(MASTER, shots=shots if shots is not None else THREE))


def alone_scenes(root: Path) -> list[tuple[Path, int]]:
    """Each shot of THREE as a scene of its own: (file, frames)."""
    a = {k: v for k, v in MASTER.items() if k != "cameras"}
    a = dict(a, camera=SIDE, animation={"fps": 24, "frames": 3, "tracks": TRACKS[:1]})  # camera tracks dropped
    b = dict(OTHER, output=dict(OUTPUT, background=OTHER["output"]["background"]))     # this size, its background
    c = {k: v for k, v in MASTER.items() if k != "cameras"}
    c = dict(c, animation={"fps": 24, "frames": 3, "tracks": TRACKS})
    return [(dump(root / "alone_a.yaml", a), 3), (dump(root / "alone_b.yaml", b), 3),
            (dump(root / "alone_c.yaml", c), 3)]


def srgb8(c: float) -> int:
    return round(255 * (12.92 * c if c <= 0.0031308 else 1.055 * c ** (1 / 2.4) - 0.055))


def ggl(*args, cwd: Path, module: str = "ggl_cli.cli.entry") -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env.pop("CI", None)
    return subprocess.run([sys.executable, "-m", module, *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, env=env, timeout=180)


def pngs(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.glob("frame_*.png"))}


# -- numbering (no GPU) ---------------------------------------------------------------------

def test_frames_follow_one_numbering_and_each_shot_starts_at_0(tmp_path):
    scene = load_scene(write_scenes(tmp_path)).scene
    assert lengths(scene) == (3, 3, 3) and starts(scene) == (0, 3, 6) and total_frames(scene) == 9
    assert [locate(scene, f) for f in range(9)] == [(k, j) for k in range(3) for j in range(3)]
    assert locate(scene, 10) == (2, 4)                      # past the end: the last shot, as clips do
    assert [label(scene, k) for k in range(3)] == ["a", "b", "3"]
    from ggl_cli.compile.evaluate import frame_count
    from ggl_cli.golden.runner import golden_frames
    from ggl_cli.sequence.plan import clip_of
    assert frame_count(scene) == 9
    clip = clip_of(scene)
    assert clip is not None and (clip.frames, clip.fps) == (9, 24.0)
    assert golden_frames(load_scene(tmp_path / "master.yaml")) == [0]


def test_duration_rounds_at_the_scenes_fps():
    shots = [m.Shot(duration=0.52), m.Shot(frames=4), m.Shot(duration=1.0)]
    scene = m.Scene(ggl=1, camera=m.Camera(position=(0, 0, 5)), animation=m.Animation(fps=30), shots=shots)
    assert lengths(scene) == (round(0.52 * 30), 4, 30) and total_frames(scene) == 16 + 4 + 30
    no_anim = m.Scene(ggl=1, camera=m.Camera(position=(0, 0, 5)), shots=shots)
    assert lengths(no_anim) == (round(0.52 * 24), 4, 24)     # 24 fps without animation


def test_shot_option_counts_frames_from_the_shots_start(tmp_path):
    scene = load_scene(write_scenes(tmp_path)).scene
    assert resolve_shot(scene, "b") == 1 and resolve_shot(scene, "2") == 1 and resolve_shot(scene, "3") == 2
    assert shot_option(scene, "b", None, None, still=True) == (3, None)
    assert shot_option(scene, "b", 2, None, still=True) == (5, None)
    assert shot_option(scene, "b", None, None, still=False) == (None, "3:6")
    assert shot_option(scene, "b", None, "1:", still=False) == (None, "4:6")
    assert shot_option(scene, "3", 1, None, still=False) == (7, None)
    with pytest.raises(OptionError, match=r"no such shot \(did you mean 'b'\?\); the shots are 1 \(a\), 2 \(b\), 3 "):
        resolve_shot(scene, "bb")
    with pytest.raises(OptionError, match="shot 'b' has 3 frames"):
        shot_option(scene, "b", 3, None, still=True)


# -- pixels ---------------------------------------------------------------------------------

def test_each_frame_equals_its_shot_rendered_alone(renderer, tmp_path):
    master = load_scene(write_scenes(tmp_path))
    alone = alone_scenes(tmp_path)
    frames = [renderer.render(master, frame=f) for f in range(9)]
    F = 0
    for k, (path, n) in enumerate(alone):
        for j in range(n):
            ref = renderer.render(path, frame=j).pixels
            got = frames[F]
            assert got.shot == k and got.pixels.shape == (48, 64, 3)
            assert np.array_equal(got.pixels, ref), f"frame {F} (shot {k}, frame {j}) differs from {path.name}"
            F += 1
    # time starts at 0 in each shot: frame 3 is other.yaml's frame 0, not its frame 2 (t = 2/24)
    assert not np.array_equal(frames[3].pixels, renderer.render(alone[1][0], frame=2).pixels)
    assert not np.array_equal(frames[0].pixels, frames[1].pixels), "the track moves the box within a shot"
    # other.yaml renders at this scene's size with its own background (sRGB-encoded)
    assert tuple(frames[3].pixels[0, 0]) == tuple(srgb8(c) for c in OTHER["output"]["background"])
    assert tuple(frames[0].pixels[0, 0]) == (srgb8(0.1),) * 3


def test_an_inline_camera_and_a_rig_run_over_the_shot(renderer, tmp_path):
    orbit = {"rig": {"type": "orbit", "target": [0, 0.5, 0], "radius": 5, "height": 1.5, "turns": 0.5}}
    path = write_scenes(tmp_path, [{"frames": 2}, {"camera": orbit, "frames": 4}])
    alone = {k: v for k, v in MASTER.items() if k != "cameras"}
    dump(tmp_path / "orbit_alone.yaml", dict(alone, camera=orbit,
                                             animation={"fps": 24, "frames": 4, "tracks": TRACKS[:1]}))
    master = load_scene(path)
    for j in range(4):
        got = renderer.render(master, frame=2 + j).pixels
        assert np.array_equal(got, renderer.render(tmp_path / "orbit_alone.yaml", frame=j).pixels), j


def test_overlay_values_are_the_sequences_and_this_scenes_overlay_covers_every_shot(renderer, tmp_path):
    layer = {"text": "{shot} {frame} {time:.3f}", "position": [2, 2], "size": 12}
    plain = load_scene(write_scenes(tmp_path))
    path = dump(tmp_path / "titled.yaml", dict(MASTER, shots=THREE, overlay=[layer]))
    master = load_scene(path)
    for (alone, _), frame, text in zip(alone_scenes(tmp_path), (1, 4, 7), ("a 1 0.042", "b 4 0.167", "3 7 0.292")):
        data = yaml.safe_load(alone.read_text())
        dump(alone, dict(data, overlay=[dict(layer, text=text)]))          # the values written out
        got = renderer.render(master, frame=frame).pixels
        assert np.array_equal(got, renderer.render(alone, frame=frame - 3 * (frame // 3)).pixels), text
        assert not np.array_equal(got, renderer.render(plain, frame=frame).pixels), "the text is drawn"


# -- resources ------------------------------------------------------------------------------

def test_the_shared_mesh_is_uploaded_once_and_a_shot1_mesh_released_before_shot2(tmp_path):
    path = write_scenes(tmp_path, THREE[:2])
    master = load_scene(path)
    with Renderer(use_cache=False) as r:
        ex = r.executor
        meshes = ex.resources.meshes.cache
        only1 = r.library.mesh_key("only1.obj", tmp_path)
        seen: list[tuple[int, bool, object]] = []
        execute = ex.execute

        def spy(rl):                    # what is resident when each frame's draws start
            seen.append((rl.frame, only1 in meshes, meshes.peek("builtin:cube")))
            return execute(rl)
        ex.execute = spy                # type: ignore[method-assign]
        results = [r.render(master, frame=f) for f in range(6)]
        uploads = sum(res.stats.uploads["meshes"] for res in results)
        # shot a: cube + tetra, shot b: cube + cone: three distinct meshes, the cube once
        assert uploads == 3
        cube = seen[1][2]
        assert cube is not None and all(c is cube for _, _, c in seen[1:]), "the cube stays the same GPU mesh"
        assert [s[1] for s in seen] == [False, True, True, False, False, False]
        assert [res.released for res in results[:3]] == [None, None, None]
        assert results[3].released == {"meshes": 1, "textures": 0, "cpu_meshes": 1, "cpu_images": 0}
        assert only1 not in meshes and r.library.loaded_mesh(only1) is None     # GPU and CPU copies
        assert all(res.released is None for res in results[4:])


def test_a_mesh_a_later_shot_uses_stays_resident(tmp_path):
    master = load_scene(write_scenes(tmp_path))      # a, b, then this scene again (the tetra)
    with Renderer(use_cache=False) as r:
        results = [r.render(master, frame=f) for f in range(9)]
        assert results[3].released is not None and results[3].released["meshes"] == 0   # shot 3 needs it
        assert results[6].released is not None and results[6].released["meshes"] == 1   # the cone: shot b only
        assert sum(res.stats.uploads["meshes"] for res in results) == 3                 # cube, tetra, cone once


# -- the CLI --------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def seq(tmp_path_factory):
    root = tmp_path_factory.mktemp("shots")
    write_scenes(root, THREE[:2])
    dump(root / "still.yaml", {k: v for k, v in MASTER.items() if k not in ("animation", "cameras")}
         | {"objects": [{"mesh": "cube"}]})
    r = ggl("render", "master.yaml", "-o", "ref/", "--stats", cwd=root)
    assert r.returncode == 0, r.stderr
    return root, pngs(root / "ref"), r.stderr


def test_a_sequence_writes_every_shots_frames_and_stats_per_shot(seq):
    _, ref, err = seq
    assert list(ref) == [f"frame_{i:04d}.png" for i in range(6)]
    lines = err.splitlines()
    i = next(n for n, ln in enumerate(lines) if ln.startswith("shot 1 (a)"))
    assert "3 frames (frames 0 to 2); nothing released at its start" in lines[i]
    assert lines[i + 2].split() == ["meshes", "uploaded", "2,", "reused", "4,", "released", "0"]
    assert lines[i + 4].startswith("shot 2 (b)")
    assert ("3 frames (frames 3 to 5); released at its start: GPU meshes 1, textures 0; "
            "CPU copies meshes 1, images 0") in lines[i + 4]
    assert lines[i + 6].split()[:3] == ["meshes", "uploaded", "1,"]          # the cone; the cube stays


def test_shot_still_and_shot_folder_keep_the_global_numbering(seq):
    root, ref, _ = seq
    r = ggl("render", "master.yaml", "--shot", "b", "--frame", "1", "-o", "b1.png", cwd=root)
    assert r.returncode == 0, r.stderr
    assert (root / "b1.png").read_bytes() == ref["frame_0004.png"]
    r = ggl("render", "master.yaml", "--shot", "1", "-o", "a0.png", cwd=root)
    assert r.returncode == 0, r.stderr
    assert (root / "a0.png").read_bytes() == ref["frame_0000.png"]
    r = ggl("render", "master.yaml", "--shot", "2", "-o", "only_b/", cwd=root)
    assert r.returncode == 0, r.stderr
    assert pngs(root / "only_b") == {k: ref[k] for k in ("frame_0003.png", "frame_0004.png", "frame_0005.png")}


def test_jobs_2_equals_jobs_1_byte_for_byte(seq):
    root, ref, _ = seq
    r = ggl("render", "master.yaml", "-o", "j2/", "--jobs", "2", cwd=root, module="ggl_cli.cli.main")
    assert r.returncode == 0, r.stderr
    assert pngs(root / "j2") == ref


@pytest.mark.parametrize("args, needle", [
    (("master.yaml", "--shot", "c", "-o", "x.png"),
     "--shot c: no such shot; the shots are 1 (a), 2 (b) (a name, or a number from 1 to 2)"),
    (("master.yaml", "--shot", "b", "--frame", "3", "-o", "x.png"), "shot 'b' has 3 frames (0 to 2)"),
    (("still.yaml", "--shot", "1", "-o", "x.png"), "--shot 1: this scene has no shots"),
])
def test_bad_shot_options_exit_2(seq, args, needle):
    root, _, _ = seq
    before = sorted(p.name for p in root.iterdir())
    r = ggl("render", *args, cwd=root)
    assert r.returncode == 2 and needle in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert sorted(p.name for p in root.iterdir()) == before


def _hostile(tmp_path: Path, name: str) -> tuple[str, str, str]:
    """(file, key, the message's start) of each hostile case, after writing its scenes."""
    (tmp_path / "only1.obj").write_text(TETRA)
    master = copy.deepcopy(dict(MASTER, shots=THREE[:2]))
    other = copy.deepcopy(OTHER)
    file = "master.yaml"
    if name == "missing_scene":
        master["shots"][1]["scene"] = "nowhere.yaml"
        key, msg = "shots[1].scene", "scene file not found: "
    elif name == "unknown_camera":
        master["shots"][0]["camera"] = "sid"
        key, msg = "shots[0].camera", "unknown camera 'sid' (did you mean 'side'?) (cameras of this scene: side)"
    elif name == "nested_shots":
        other["shots"] = [{"frames": 2}]
        key, msg = "shots[1].scene", "other.yaml has shots itself"
    elif name == "self":
        master["shots"][1]["scene"] = "master.yaml"
        key, msg = "shots[1].scene", "master.yaml has shots itself"
    elif name == "frames_with_shots":
        master["animation"] = dict(master["animation"], frames=10)
        key, msg = "animation.frames", "a scene with shots takes its length from them"
    elif name == "fps":
        other["animation"] = dict(other["animation"], fps=30, frames=4)
        key, msg = "shots[1].scene", "other.yaml runs at 30 fps, this scene at 24"
    elif name == "broken_shot_scene":
        other["objects"][1] = {"name": "cone", "mesh": "cone", "positon": [1, 0, 0]}
        file, key, msg = "other.yaml", "objects[1].positon", ""
    elif name == "inline_follow":
        master["shots"][0]["camera"] = {"rig": {"type": "follow", "object": "bx"}}
        key, msg = "shots[0].camera.rig.object", "follow rig: unknown object 'bx' (did you mean 'box'?)"
    else:
        raise AssertionError(name)
    dump(tmp_path / "other.yaml", other)
    dump(tmp_path / "master.yaml", master)
    return file, key, msg


@pytest.mark.parametrize("name", ["missing_scene", "unknown_camera", "nested_shots", "self", "frames_with_shots",
                                  "fps", "broken_shot_scene", "inline_follow"])
def test_hostile_shots_exit_2_at_their_line(tmp_path, name):
    file, key, msg = _hostile(tmp_path, name)
    before = sorted(p.name for p in tmp_path.iterdir())
    r = ggl("render", "master.yaml", "-o", "out/", cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    head, rest = lines[0].split(f": {key}: ", 1)
    where, line, col = head.rsplit(":", 2)
    assert Path(where).name == file and int(line) > 0 and int(col) > 0, lines[0]
    assert rest.startswith(msg), lines[0]
    last = key.split(".")[-1].split("[")[0]
    assert last in (tmp_path / file).read_text().splitlines()[int(line) - 1], lines[0]     # the key's own line
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    r = ggl("check", "master.yaml", cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.strip().splitlines() == lines, r.stderr


# -- ggl watch ------------------------------------------------------------------------------

def test_watch_plays_the_shots_and_follows_a_shots_scene_file(tmp_path, renderer):
    from test_watch_server import SSE, get, scene, version_at_least, write

    from ggl_cli.watch.session import WatchSession
    from ggl_cli.writers.image import encode_png
    path = write_scenes(tmp_path, THREE[:2])
    s = WatchSession(path, port=0).start()
    sse = SSE(s.url)
    try:
        st = sse.wait(version_at_least(1), what="first frame")
        assert scene(st)["frames"] == 6 and scene(st)["fps"] == 24
        code, headers, body = get(s.url, "/frame/0.png?v=1&f=4")              # shot b, its frame 1
        assert code == 200 and headers["X-Frame-Index"] == "4"
        assert body == encode_png(renderer.render(path, frame=4).pixels)
        other = dict(OTHER, output=dict(OTHER["output"], background=[0.6, 0.2, 0.2]))
        write(tmp_path / "other.yaml", yaml.safe_dump(other, sort_keys=False))   # the shot's own file
        st = sse.wait(version_at_least(2), what="re-render after the shot's scene was saved")
        _, headers, body = get(s.url, "/frame/0.png")
        assert headers["X-Frame-Index"] == "4"
        px = renderer.render(path, frame=4).pixels
        assert body == encode_png(px) and tuple(px[0, 0]) == (srgb8(0.6), srgb8(0.2), srgb8(0.2))
    finally:
        s.stop()
        sse.close()
