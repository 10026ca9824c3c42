"""Hostile asset paths in a scene, through the real CLI: symlink loops, FIFOs, devices, paths
too long for the OS, ``~nosuchuser``. Each is exit 2 with a message naming the file (for what
validation catches: the scene's ``file:line``), never a hang (a FIFO blocks a reader forever,
``/dev/zero`` never ends), a traceback or exit 3. See ``tests/hostile/README.md``.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from ggl_cli.assets.files import asset_path_problem, is_regular_file, stat_asset_file
from ggl_cli.errors import AssetError
from ggl_cli.io.paths import resolve_relative

pytestmark = pytest.mark.skipif(not hasattr(os, "mkfifo") or not os.path.exists("/dev/zero"),
                                reason="needs POSIX FIFOs and /dev/zero")

ROOT = Path(__file__).resolve().parents[1]
TRI = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"

MESH_SCENE = ("ggl: 1\noutput: {{width: 32, height: 24, samples: 1}}\ncamera: {{position: [0, 2, 5]}}\n"
              "objects:\n  - {{mesh: '{path}'}}\n")
MESH_LINE = 5
TEXTURE_SCENE = ("ggl: 1\noutput: {{width: 32, height: 24, samples: 1}}\ncamera: {{position: [0, 2, 5]}}\n"
                 "materials:\n  m: {{texture: '{path}'}}\nobjects:\n  - {{mesh: cube, material: m}}\n")
TEXTURE_LINE = 5


def _self_loop(d: Path, name: str) -> str:
    os.symlink(name, d / name)
    return name


def _pair_loop(d: Path, name: str) -> str:
    other = "other" + Path(name).suffix
    os.symlink(other, d / name)
    os.symlink(name, d / other)
    return name


def _fifo(d: Path, name: str) -> str:
    os.mkfifo(d / name)
    return name


def _link_to(target: str):
    def make(d: Path, name: str) -> str:
        os.symlink(target, d / name)
        return name
    return make


def _absolute(target: str):
    return lambda d, name: target


# name: (scene template, file name, how to make it, at the scene's line?, substring(s) of the message:
# one of them must be there)
ASSET_CASES = {
    "mesh_symlink_to_itself": (MESH_SCENE, "loop.obj", _self_loop, True, "loop.obj"),
    "mesh_symlink_loop_of_two": (MESH_SCENE, "a.obj", _pair_loop, True, "a.obj"),
    "mesh_fifo": (MESH_SCENE, "pipe.obj", _fifo, False, "FIFO"),
    "mesh_symlink_to_dev_zero": (MESH_SCENE, "zero.obj", _link_to("/dev/zero"), False,
                                 ("/dev/zero", "character device")),
    "mesh_nosuchuser_home": (MESH_SCENE, "~nosuchuser-ggl/x.obj", _absolute("~nosuchuser-ggl/x.obj"), True,
                             "not found"),
    "texture_symlink_to_itself": (TEXTURE_SCENE, "loop.png", _self_loop, True, "loop.png"),
    "texture_symlink_loop_of_two": (TEXTURE_SCENE, "a.png", _pair_loop, True, "a.png"),
    "texture_fifo": (TEXTURE_SCENE, "pipe.png", _fifo, False, "FIFO"),
    "texture_dev_zero": (TEXTURE_SCENE, "/dev/zero", _absolute("/dev/zero"), False, "character device"),
    "texture_dev_urandom": (TEXTURE_SCENE, "/dev/urandom", _absolute("/dev/urandom"), False, "character device"),
    "texture_symlink_to_dev_zero": (TEXTURE_SCENE, "zero.png", _link_to("/dev/zero"), False, "character device"),
}


def run_ggl(*args: str, cwd: Path, timeout: float = 30) -> subprocess.CompletedProcess:
    env = dict(os.environ, XDG_CACHE_HOME=str(cwd / "cache"))
    try:
        return subprocess.run([sys.executable, "-m", "ggl_cli.cli.main", *args], cwd=cwd, capture_output=True,
                              text=True, env=env, timeout=timeout)
    except subprocess.TimeoutExpired:
        pytest.fail(f"ggl {' '.join(args)} did not finish within {timeout} s (blocked on a hostile file?)")


def make_case(tmp_path: Path, name: str) -> tuple[Path, int, bool, str | tuple[str, ...]]:
    template, file_name, make, at_scene, needle = ASSET_CASES[name]
    path = make(tmp_path, file_name)
    scene = tmp_path / "scene.yaml"
    scene.write_text(template.format(path=path), encoding="utf-8")
    line = MESH_LINE if template is MESH_SCENE else TEXTURE_LINE
    return scene, line, at_scene, needle


@pytest.mark.parametrize("name", sorted(ASSET_CASES))
def test_hostile_asset_path_check(tmp_path, name):
    scene, line, at_scene, needle = make_case(tmp_path, name)
    proc = run_ggl("check", str(scene), cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr and "internal error" not in proc.stderr
    assert any(n in proc.stderr for n in ((needle,) if isinstance(needle, str) else needle)), proc.stderr
    if at_scene:
        assert f"{scene}:{line}:" in proc.stderr, proc.stderr


@pytest.mark.gpu
@pytest.mark.parametrize("name", ["texture_fifo", "texture_dev_zero", "mesh_fifo", "mesh_symlink_loop_of_two"])
def test_hostile_asset_path_render(tmp_path, name):
    scene, _line, _at_scene, needle = make_case(tmp_path, name)
    out = tmp_path / "out.png"
    proc = run_ggl("render", str(scene), "-o", str(out), cwd=tmp_path, timeout=60)
    assert proc.returncode == 2, proc.stderr
    assert isinstance(needle, str) and needle in proc.stderr and "Traceback" not in proc.stderr
    assert not out.exists()


def test_overlong_asset_path_is_exit_2(tmp_path):
    """A path longer than the OS allows (ENAMETOOLONG) is a scene error, not exit 3; the
    message does not repeat 5,000 characters."""
    scene = tmp_path / "scene.yaml"
    scene.write_text(MESH_SCENE.format(path="x" * 5000 + ".obj"), encoding="utf-8")
    proc = run_ggl("check", str(scene), cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr[:500]
    assert f"{scene}:{MESH_LINE}:" in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr) < 1000


def test_mtl_fifo_does_not_block_the_mesh_cache(tmp_path):
    """``mtllib pipe.mtl`` naming a FIFO: neither the MTL reader nor the mesh cache's
    dependency hash may open it."""
    os.mkfifo(tmp_path / "pipe.mtl")
    (tmp_path / "m.obj").write_text("mtllib pipe.mtl\n" + TRI)
    scene = tmp_path / "scene.yaml"
    scene.write_text(MESH_SCENE.format(path="m.obj"), encoding="utf-8")
    for extra in (["--no-cache"], []):
        proc = run_ggl("check", *extra, str(scene), cwd=tmp_path, timeout=20)
        assert proc.returncode == 0, proc.stderr
        assert "pipe.mtl" in proc.stderr and "Traceback" not in proc.stderr


# -- the helpers directly ------------------------------------------------------------------------

def test_stat_asset_file_refuses_specials_without_opening(tmp_path):
    os.mkfifo(tmp_path / "p.png")
    os.symlink("l.png", tmp_path / "l.png")
    words = {"missing": "gone", "unreadable": "cannot read", "directory": "a folder"}
    cases = [(tmp_path / "p.png", "is a FIFO (named pipe), not a regular file"),
             (Path("/dev/zero"), "is a character device, not a regular file"),
             (tmp_path / "l.png", "cannot read: symlink loop"),
             (tmp_path / ("y" * 5000 + ".png"), "cannot read: path too long"),
             (tmp_path / "nope.png", "gone"),
             (tmp_path, "a folder")]
    for p, needle in cases:
        with pytest.raises(AssetError) as e:
            stat_asset_file(p, **words)
        assert needle in e.value.format() and len(e.value.format()) < 400, e.value.format()
    ok = tmp_path / "ok.png"
    ok.write_bytes(b"x")
    assert stat_asset_file(ok, **words).st_size == 1
    assert is_regular_file(ok) and not is_regular_file(tmp_path / "p.png") and not is_regular_file(tmp_path / "l.png")


def test_asset_path_problem_for_validation(tmp_path):
    os.mkfifo(tmp_path / "p.png")
    os.symlink("l.obj", tmp_path / "l.obj")
    (tmp_path / "ok.png").write_bytes(b"x")
    assert asset_path_problem(tmp_path / "ok.png", "texture") is None
    assert asset_path_problem(tmp_path / "no.png", "texture") == f"texture file not found: {tmp_path / 'no.png'}"
    assert "directory" in (asset_path_problem(tmp_path, "mesh") or "")
    assert "FIFO" in (asset_path_problem(tmp_path / "p.png", "texture") or "")
    assert "symlink loop" in (asset_path_problem(tmp_path / "l.obj", "mesh") or "")
    long_msg = asset_path_problem(tmp_path / ("z" * 5000), "mesh") or ""
    assert "too long" in long_msg and len(long_msg) < 400
    assert "NUL" in (asset_path_problem(Path("a\0b"), "mesh") or "")


def test_paths_resolve_without_touching_the_disk(tmp_path):
    assert resolve_relative(tmp_path, "~nosuchuser-ggl/x.obj") == tmp_path / "~nosuchuser-ggl/x.obj"
    assert resolve_relative(tmp_path, "..\\shared\\wood.png") == tmp_path / "../shared/wood.png"
    assert resolve_relative(tmp_path, "/abs/x.png") == Path("/abs/x.png")
