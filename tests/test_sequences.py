"""Sequences: ``ggl render`` of an animated scene to a folder of frames, an MP4, a WebM or a GIF.

Every check compares bytes or pixels with a reference run of the same small clip (64x48, 12
frames of a vortex particle system, so every frame differs): ``--jobs 2``, ``--frames``,
``--frame K`` stills, a killed run resumed, runs stopped by SIGINT / SIGTERM, the videos
decoded back. The hostile cases must exit 2 before anything is written.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from ggl_cli.cli.entry import parse_fast_render
from ggl_cli.errors import OptionError
from ggl_cli.sequence.folder import is_complete
from ggl_cli.sequence.gif import gif_delays, sample_frames
from ggl_cli.sequence.plan import frame_digits, frame_name, parse_frames

pytestmark = pytest.mark.gpu

FRAMES = 12
SCENE = f"""ggl: 1
output: {{width: 64, height: 48, samples: 1}}
camera: {{position: [0, 2, 6], target: [0, 1.5, 0]}}
particles: [{{preset: vortex, count: 500, seed: 1}}]
animation: {{fps: 24, frames: {FRAMES}}}
"""
STILL = """ggl: 1
output: {width: 32, height: 24, samples: 1}
camera: {position: [0, 1, 4]}
lights: [{type: directional, direction: [-1, -1, -1]}]
objects: [{mesh: cube}]
"""
#: Slows every frame down (in the ggl processes only) so a run can be stopped midway.
HOOK = """import os
if os.environ.get("GGL_TEST_SLOW_FRAME"):
    import time
    import ggl_cli.pipeline as _p
    _orig = _p.Renderer.render
    def _slow(self, scene, frame=0, **kw):
        time.sleep(float(os.environ["GGL_TEST_SLOW_FRAME"]))
        return _orig(self, scene, frame=frame, **kw)
    _p.Renderer.render = _slow
"""


def ggl(*args, cwd: Path, module: str = "ggl_cli.cli.entry", env: dict | None = None,
        timeout: float = 120) -> subprocess.CompletedProcess:
    env = dict(os.environ if env is None else env)
    env.pop("CI", None)
    return subprocess.run([sys.executable, "-m", module, *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, env=env, timeout=timeout)


def start(*args, cwd: Path, slow: float, hook: Path) -> subprocess.Popen:
    env = dict(os.environ, GGL_TEST_SLOW_FRAME=str(slow),
               PYTHONPATH=os.pathsep.join([str(hook)] + [p for p in [os.environ.get("PYTHONPATH")] if p]))
    env.pop("CI", None)
    return subprocess.Popen([sys.executable, "-m", "ggl_cli.cli.entry", *map(str, args)], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def temp_files(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


def pngs(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.glob("frame_*.png"))}


def pixels(data_or_path) -> np.ndarray:
    import io
    src = io.BytesIO(data_or_path) if isinstance(data_or_path, bytes) else data_or_path
    return np.asarray(Image.open(src).convert("RGB"), dtype=np.int16)


def wait_for_frames(folder: Path, n: int, proc: subprocess.Popen, timeout: float = 60) -> None:
    t = time.monotonic()
    while time.monotonic() - t < timeout:
        if folder.is_dir() and len(list(folder.glob("frame_*.png"))) >= n:
            return
        if proc.poll() is not None:
            pytest.fail(f"the run ended before {n} frames existed: {proc.communicate()}")
        time.sleep(0.01)
    pytest.fail(f"no {n} frames after {timeout} s")


@pytest.fixture(scope="module")
def clip(tmp_path_factory):
    """The scene, the slow-frame hook and the reference run (every frame, one job)."""
    root = tmp_path_factory.mktemp("clip")
    (root / "anim.yaml").write_text(SCENE)
    hook = root / "hook"
    hook.mkdir()
    (hook / "sitecustomize.py").write_text(HOOK)
    r = ggl("render", "anim.yaml", "-o", "ref/", cwd=root)
    assert r.returncode == 0, r.stderr
    ref = pngs(root / "ref")
    return root, hook, ref


def test_a_folder_gets_every_frame_atomically_named(clip):
    root, _, ref = clip
    assert list(ref) == [f"frame_{i:04d}.png" for i in range(FRAMES)]
    assert temp_files(root / "ref") == []
    first = pixels(ref["frame_0000.png"])
    assert first.shape == (48, 64, 3)
    assert all(not np.array_equal(first, pixels(ref[n])) for n in list(ref)[1:]), "frames must differ"


def test_jobs_2_equals_jobs_1_byte_for_byte(clip):
    root, _, ref = clip
    r = ggl("render", "anim.yaml", "-o", "j2/", "--jobs", "2", cwd=root, module="ggl_cli.cli.main")
    assert r.returncode == 0, r.stderr
    assert pngs(root / "j2") == ref
    assert "2 jobs" in r.stderr


def test_a_frame_range_equals_those_frames_of_the_full_run(clip):
    root, _, ref = clip
    r = ggl("render", "anim.yaml", "-o", "part/", "--frames", "5:6", cwd=root)
    assert r.returncode == 0, r.stderr
    assert pngs(root / "part") == {"frame_0005.png": ref["frame_0005.png"]}
    r = ggl("render", "anim.yaml", "-o", "part/", "--frames", "10:", cwd=root)
    assert r.returncode == 0, r.stderr
    assert pngs(root / "part") == {k: ref[k] for k in ("frame_0005.png", "frame_0010.png", "frame_0011.png")}


def test_a_still_of_frame_k_equals_frame_k_of_the_sequence(clip):
    root, _, ref = clip
    r = ggl("render", "anim.yaml", "-o", "f7.png", "--frame", "7", cwd=root)
    assert r.returncode == 0, r.stderr
    assert (root / "f7.png").read_bytes() == ref["frame_0007.png"]
    r = ggl("render", "anim.yaml", "-o", "f0.png", cwd=root)
    assert r.returncode == 0, r.stderr
    assert (root / "f0.png").read_bytes() == ref["frame_0000.png"]


def test_a_killed_run_resumes_to_the_same_bytes(clip):
    root, hook, ref = clip
    out = root / "killed"
    proc = start("render", "anim.yaml", "-o", "killed/", cwd=root, slow=0.25, hook=hook)
    wait_for_frames(out, 3, proc)
    proc.kill()
    proc.communicate(timeout=30)
    kept = pngs(out)
    assert 3 <= len(kept) < FRAMES, "the run must be killed midway"
    stamps = {n: (out / n).stat().st_mtime_ns for n in kept}
    r = ggl("render", "anim.yaml", "-o", "killed/", "--resume", cwd=root)
    assert r.returncode == 0, r.stderr
    assert f"resume: {len(kept)} of {FRAMES} frames already complete" in r.stderr
    assert pngs(out) == ref
    assert temp_files(out) == []
    assert {n: (out / n).stat().st_mtime_ns for n in kept} == stamps, "complete frames are not rendered again"


def test_resume_renders_a_truncated_or_wrong_frame_again(clip, tmp_path):
    root, _, ref = clip
    out = root / "damaged"
    out.mkdir()
    (out / "frame_0003.png").write_bytes(ref["frame_0003.png"][:-40])            # truncated pixels
    Image.new("RGB", (10, 10)).save(out / "frame_0004.png")                      # wrong size
    (out / ".frame_0005.png.abc123.tmp").write_bytes(b"partial")                 # a killed write
    assert not is_complete(out / "frame_0003.png", 64, 48)
    r = ggl("render", "anim.yaml", "-o", "damaged/", "--resume", cwd=root)
    assert r.returncode == 0, r.stderr
    assert pngs(out) == ref and temp_files(out) == []


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_stops_cleanly_keeping_complete_frames(clip, sig, code):
    root, hook, ref = clip
    name = f"stop_{sig.name}"
    out = root / name
    proc = start("render", "anim.yaml", "-o", f"{name}/", cwd=root, slow=0.25, hook=hook)
    wait_for_frames(out, 2, proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == code, err
    assert "Traceback" not in err
    last = err.strip().splitlines()[-1]
    assert last.startswith(f"ggl: interrupted by {sig.name}: ") and "--resume" in last, err
    kept = pngs(out)
    assert 2 <= len(kept) < FRAMES
    assert all(ref[n] == data for n, data in kept.items())
    assert temp_files(out) == []


def test_a_signal_during_a_video_leaves_no_file(clip):
    root, hook, _ = clip
    work = root / "video_stop"
    work.mkdir()
    proc = start("render", "../anim.yaml", "-o", "clip.mp4", cwd=work, slow=0.25, hook=hook)
    time.sleep(2.0)
    assert proc.poll() is None
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 143, err
    assert "clip.mp4 not written" in err and "Traceback" not in err
    assert list(work.iterdir()) == []


def _decode(path: Path):
    import imageio_ffmpeg
    gen = imageio_ffmpeg.read_frames(str(path))
    meta = next(gen)
    w, h = meta["size"]
    return meta, [np.frombuffer(f, np.uint8).reshape(h, w, 3).astype(np.int16) for f in gen]


@pytest.mark.parametrize("suffix, codec", [(".mp4", "h264"), (".webm", "vp9")])
def test_a_video_decodes_to_the_frames(clip, suffix, codec):
    root, _, ref = clip
    r = ggl("render", "anim.yaml", "-o", f"clip{suffix}", cwd=root)
    assert r.returncode == 0, r.stderr
    meta, frames = _decode(root / f"clip{suffix}")
    assert meta["codec"] == codec and meta["fps"] == 24 and tuple(meta["size"]) == (64, 48)
    assert len(frames) == FRAMES
    for i, f in enumerate(frames):
        diff = np.abs(f - pixels(ref[f"frame_{i:04d}.png"])).mean()
        assert diff < 4.0, (i, diff)
    assert temp_files(root) == []


def test_mp4_with_jobs_2_equals_jobs_1(clip):
    root, _, _ = clip
    r1 = ggl("render", "anim.yaml", "-o", "v1.mp4", cwd=root)
    r2 = ggl("render", "anim.yaml", "-o", "v2.mp4", "-j", "2", cwd=root, module="ggl_cli.cli.main")
    assert r1.returncode == 0 and r2.returncode == 0, r1.stderr + r2.stderr
    assert (root / "v1.mp4").read_bytes() == (root / "v2.mp4").read_bytes()


def test_an_odd_size_is_padded_to_even_with_a_note(clip, tmp_path):
    (tmp_path / "odd.yaml").write_text(SCENE.replace("width: 64, height: 48", "width: 63, height: 47")
                                       .replace(f"frames: {FRAMES}", "frames: 3"))
    r = ggl("render", "odd.yaml", "-o", "odd.mp4", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "63x47 is padded to 64x48" in r.stderr
    meta, frames = _decode(tmp_path / "odd.mp4")
    assert tuple(meta["size"]) == (64, 48) and len(frames) == 3


def test_a_gif_has_every_frame_one_palette_and_delays_at_fps(clip):
    root, _, ref = clip
    r = ggl("render", "anim.yaml", "-o", "clip.gif", cwd=root)
    assert r.returncode == 0, r.stderr
    im = Image.open(root / "clip.gif")
    assert im.n_frames == FRAMES and im.info["loop"] == 0
    delays = []
    for i in range(FRAMES):
        im.seek(i)
        delays.append(im.info["duration"])
        diff = np.abs(pixels_of(im) - pixels(ref[f"frame_{i:04d}.png"])).mean()
        assert diff < 6.0, (i, diff)
    assert delays == [d * 10 for d in gif_delays(FRAMES, 24)]
    assert sum(delays) == 500                          # 12 frames at 24 fps: 0.5 s


def pixels_of(im: Image.Image) -> np.ndarray:
    return np.asarray(im.convert("RGB"), dtype=np.int16)


def test_plain_progress_lines_when_not_a_terminal_and_quiet_prints_nothing(clip):
    root, _, _ = clip
    r = ggl("render", "anim.yaml", "-o", "progress/", cwd=root)
    assert r.returncode == 0, r.stderr
    lines = r.stderr.strip().splitlines()
    plain = [ln for ln in lines if ln.startswith("frames ")]
    assert plain and all(re.fullmatch(r"frames \d+/12 \(\d+\.\d fps, [\d.]+ s left\)", ln) for ln in plain), lines
    assert plain[-1].startswith("frames 12/12")
    assert lines[-1].startswith("wrote 12 frames to progress/ (frame_0000.png to frame_0011.png)")
    q = ggl("render", "anim.yaml", "-o", "quiet/", "--quiet", cwd=root)
    assert q.returncode == 0 and q.stderr == "" and q.stdout == ""
    assert len(pngs(root / "quiet")) == FRAMES


def test_without_o_an_animated_scene_writes_a_folder_named_after_it(clip, tmp_path):
    _, _, ref = clip
    (tmp_path / "anim.yaml").write_text(SCENE)
    r = ggl("render", "anim.yaml", "-q", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert pngs(tmp_path / "anim") == ref


def test_a_batch_writes_a_folder_per_sequence(clip, tmp_path):
    _, _, ref = clip
    (tmp_path / "anim.yaml").write_text(SCENE)
    (tmp_path / "still.yaml").write_text(STILL)
    r = ggl("render", "anim.yaml", "still.yaml", "--out-dir", "D", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert pngs(tmp_path / "D" / "anim") == ref
    assert Image.open(tmp_path / "D" / "still.png").size == (32, 24)


HOSTILE = {
    "gif_too_long": (SCENE.replace(f"frames: {FRAMES}", "frames: 1000000"), ["-o", "x.gif"], "too many for a GIF"),
    "fps_0": (SCENE.replace("fps: 24", "fps: 0"), ["-o", "o/"], "animation.fps"),
    "frames_negative": (SCENE.replace(f"frames: {FRAMES}", "frames: -1"), ["-o", "o/"], "animation.frames"),
    "parent_missing": (SCENE, ["-o", "no/such/"], "does not exist"),
    "video_parent_missing": (SCENE, ["-o", "no/clip.mp4"], "does not exist"),
    "empty_range": (SCENE, ["-o", "o/", "--frames", "7:3"], "no frames"),
    "range_past_the_end": (SCENE, ["-o", "o/", "--frames", "0:99"], "the clip has 12 frames"),
    "frame_past_the_end": (SCENE, ["-o", "x.png", "--frame", "12"], "the clip has 12 frames"),
    "resume_a_video": (SCENE, ["-o", "x.mp4", "--resume"], "--resume continues a folder"),
    "frame_and_frames": (SCENE, ["-o", "o/", "--frame", "1", "--frames", "1:2"], "not both"),
    "still_scene_to_video": (STILL, ["-o", "x.mp4"], "needs a scene with animation"),
    "still_scene_frames": (STILL, ["-o", "x.png", "--frames", "0:2"], "--frames renders a sequence"),
    "unknown_type": (SCENE, ["-o", "x.avi"], "unsupported output type"),
    "bad_range_text": (SCENE, ["-o", "o/", "--frames", "a:b"], "expected A:B"),
}


@pytest.mark.parametrize("name", sorted(HOSTILE))
def test_hostile_options_exit_2_writing_nothing(tmp_path, name):
    text, args, needle = HOSTILE[name]
    (tmp_path / "s.yaml").write_text(text)
    r = ggl("render", "s.yaml", *args, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert needle in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.yaml"]


def test_a_read_only_output_folder_exits_2(clip, tmp_path):
    out = tmp_path / "ro"
    out.mkdir()
    (tmp_path / "s.yaml").write_text(SCENE)
    if os.geteuid() == 0:          # root writes through permissions: make the folder immutable
        if subprocess.run(["chattr", "+i", str(out)], capture_output=True).returncode != 0:
            pytest.skip("running as root without chattr +i")
    else:
        out.chmod(0o555)
    try:
        for target in ("ro/", "ro/clip.mp4"):
            r = ggl("render", "s.yaml", "-o", target, cwd=tmp_path)
            assert r.returncode == 2, r.stderr
            assert "cannot write in" in r.stderr and "Traceback" not in r.stderr
            assert len(r.stderr.strip().splitlines()) == 1
    finally:
        if os.geteuid() == 0:
            subprocess.run(["chattr", "-i", str(out)])
        out.chmod(0o755)
    assert list(out.iterdir()) == []


def test_frame_ranges_names_and_delays():
    assert parse_frames("5:6", 12) == (5,)
    assert parse_frames("10:", 12) == (10, 11)
    assert parse_frames(":3", 12) == (0, 1, 2)
    assert parse_frames("4", 12) == (4,)
    for bad in ("3:3", "5:2", "-1:3", "0:13", "12", "x", "1:2:3"):
        with pytest.raises(OptionError):
            parse_frames(bad, 12)
    assert frame_digits(48) == 4 and frame_digits(10_000) == 4 and frame_digits(10_001) == 5
    assert frame_name(7, 4) == "frame_0007.png" and frame_name(12345, 5) == "frame_12345.png"
    assert gif_delays(4, 25) == [4, 4, 4, 4]
    assert gif_delays(3, 30) == [3, 4, 3] and sum(gif_delays(30, 30)) == 100
    assert sum(gif_delays(48, 24)) == 200 and set(gif_delays(48, 24)) == {4, 5}
    assert sample_frames(list(range(100)))[0] == 0 and sample_frames(list(range(100)))[-1] == 99
    assert len(sample_frames(list(range(100)))) == 8 and sample_frames([3, 4]) == [3, 4]


def test_the_fast_path_takes_the_sequence_options():
    opts = parse_fast_render(["render", "s.yaml", "-o", "out/", "--frames", "2:5", "--resume", "-q"])
    assert opts is not None and (opts["frames"], opts["resume"], opts["quiet"], opts["output"]) == \
        ("2:5", True, True, "out/")
    assert parse_fast_render(["render", "s.yaml", "--frame=3"])["frame"] == 3  # type: ignore[index]
    for argv in (["render", "s.yaml", "--frame", "x"], ["render", "s.yaml", "--frame", "-1"],
                 ["render", "s.yaml", "--frames", "1:2", "--frames", "2:3"], ["render", "s.yaml", "--jobs", "2"]):
        assert parse_fast_render(argv) is None, argv
