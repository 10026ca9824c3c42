"""Bad input through the real CLI: exit 2, ``file:line`` in the message, no traceback, no output."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

GOOD = """\
ggl: 1
output: {width: 32, height: 24, samples: 1}
camera: {position: [0, 2, 5]}
lights:
  - {type: directional, direction: [0, -1, -1]}
objects:
  - {mesh: cube}
"""

many_lights = "ggl: 1\ncamera: {position: [0, 2, 5]}\nlights:\n" + "".join(
    f"  - {{type: point, position: [{i}, 1, 0]}}\n" for i in range(40))

CASES = {
    # name: (scene text, expected line, substring of the message)
    "yaml_syntax": ("ggl: 1\ncamera: {position: [0, 2, 5]\nobjects: []\n", 3, "YAML syntax error"),
    "bad_indent": ("ggl: 1\ncamera:\n  position: [0, 2, 5]\n   target: [0, 0, 0]\n", 4, "YAML syntax error"),
    "unknown_key": (GOOD.replace("camera: {position", "camera: {positon"), 3, "did you mean 'position'"),
    "unknown_top_key": (GOOD + "lihgts: []\n", 8, "did you mean 'lights'"),
    "wrong_type": (GOOD.replace("direction: [0, -1, -1]", "direction: [0, -1, -1], intensity: fast"), 5,
                   "valid number"),
    "missing_texture": (GOOD + "materials:\n  m: {texture: nope/missing.png}\n", 9, "texture file not found"),
    "missing_mesh": (GOOD.replace("mesh: cube", "mesh: models/none.obj"), 7, "mesh file not found"),
    "zero_width": (GOOD.replace("width: 32", "width: 0"), 2, "greater than or equal to 1"),
    "negative_height": (GOOD.replace("height: 24", "height: -5"), 2, "greater than or equal to 1"),
    "absurd_resolution": (GOOD.replace("width: 32", "width: 100000"), 2, "less than or equal to 16384"),
    "samples_over_gl_limit": (GOOD.replace("samples: 1", "samples: 16"), 2, "exceeds this GL implementation's maximum"),
    "target_memory_budget": (GOOD.replace("width: 32, height: 24", "width: 16384, height: 16384"), 2,
                             "GiB of render targets"),
    "bad_scale": (GOOD.replace("{mesh: cube}", "{mesh: cube, scale: -2}"), 7,
                  "objects[0].scale: should be a positive number or a list [x, y, z]"),
    "short_vector": (GOOD.replace("position: [0, 2, 5]", "position: [0, 2]"), 3,
                     "camera.position: expected a list of 3 numbers, got 2"),
    "unknown_light_type": (GOOD.replace("type: directional", "type: directonal"), 5, "did you mean 'directional'"),
    "too_many_lights": (many_lights, 3, "too many lights"),
    "unknown_material": (GOOD.replace("{mesh: cube}", "{mesh: cube, material: gold}"), 7, "unknown material 'gold'"),
    "unknown_builtin": (GOOD.replace("mesh: cube", "mesh: cubee"), 7, "did you mean 'cube'"),
    "shot_without_length": (GOOD + "shots: [{camera: {position: [0, 1, 5]}}]\n", 8, "a shot needs its length"),
    "nan_number": (GOOD.replace("position: [0, 2, 5]", "position: [0, .nan, 5]"), 3, "finite"),
    "missing_camera": ("ggl: 1\nobjects: []\n", 1, "'camera' is missing"),
    "bad_version": (GOOD.replace("ggl: 1", "ggl: 7"), 1, "Input should be 1"),
    "bad_color": (GOOD + "materials:\n  m: {diffuse: '#12345'}\n", 9, "not a colour"),
    "not_a_mapping": ("- just\n- a list\n", 1, "must be a YAML mapping"),
    "empty_file": ("", 1, "empty"),
    "duplicate_key": (GOOD + "camera: {position: [1, 1, 1]}\n", 8, "duplicate key"),
    # hostile YAML (the whole family, timed and measured: tests/test_hostile_yaml.py)
    "alias_bomb": (GOOD + "".join(f"l{i}: &l{i} [{', '.join([f'*l{i - 1}'] * 9)}]\n" for i in range(1, 10))
                   .replace("*l0", "lol"), 14, "raise it with GGL_YAML_MAX_NODES"),
    "recursive_alias": (GOOD.replace("objects:\n  - {mesh: cube}", "objects: &o\n  - {mesh: cube, children: *o}"), 7,
                        "recursive data is not allowed"),
    "undefined_alias": (GOOD.replace("mesh: cube", "mesh: *cube"), 7, "found undefined alias 'cube'"),
    "too_deep": (GOOD + "x:\n" + "".join(" " * i + "- \n" for i in range(1, 70)), 72, "GGL_YAML_MAX_DEPTH"),
    "too_long_value": (GOOD.replace("mesh: cube", "mesh: " + "c" * 1_100_000), 7, "GGL_YAML_MAX_SCALAR"),
    "bad_tagged_number": (GOOD.replace("samples: 1", "samples: !!int one"), 2, "cannot read 'one' as !!int"),
    "python_tag": (GOOD + "x: !!python/object/apply:os.system [echo]\n", 8, "could not determine a constructor"),
}


def run_ggl(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    return subprocess.run([sys.executable, "-m", "ggl_cli.cli.main", *args], cwd=cwd, capture_output=True,
                          text=True, env=env, timeout=120)


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_scene_exit_2(tmp_path, name):
    text, line, needle = CASES[name]
    scene = tmp_path / "bad.yaml"
    scene.write_text(text, encoding="utf-8")
    out = tmp_path / "out.png"
    proc = run_ggl("render", str(scene), "-o", str(out), cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr and "Traceback" not in proc.stdout
    assert f"{scene}:{line}:" in proc.stderr, proc.stderr
    assert needle in proc.stderr, proc.stderr
    assert not out.exists()
    assert list(tmp_path.iterdir()) == [scene]          # nothing half-written


def test_check_reports_the_same_errors_without_gpu(tmp_path):
    scene = tmp_path / "bad.yaml"
    scene.write_text(CASES["unknown_key"][0])
    proc = run_ggl("check", str(scene), cwd=tmp_path)
    assert proc.returncode == 2
    assert f"{scene}:3:" in proc.stderr and "Traceback" not in proc.stderr


def test_all_errors_collected(tmp_path):
    scene = tmp_path / "bad.yaml"
    scene.write_text(textwrap.dedent("""\
        ggl: 1
        output: {width: 0, color_space: lin}
        camera: {position: [0, 2, 5], fvo: 40}
    """))
    proc = run_ggl("check", str(scene), cwd=tmp_path)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 3, proc.stderr
    assert lines[0].startswith(f"{scene}:2:") and "output.width" in lines[0]
    assert "did you mean 'linear'" in lines[1]
    assert lines[2].startswith(f"{scene}:3:") and "camera.fvo" in lines[2] and "did you mean 'fov'" in lines[2]


def test_missing_scene_file_and_bad_output_type(tmp_path):
    proc = run_ggl("render", str(tmp_path / "nope.yaml"), cwd=tmp_path)
    assert proc.returncode == 2 and "scene file not found" in proc.stderr
    scene = tmp_path / "ok.yaml"
    scene.write_text(GOOD)
    proc = run_ggl("render", str(scene), "-o", str(tmp_path / "x.tiff"), cwd=tmp_path)
    assert proc.returncode == 2 and "unsupported output type" in proc.stderr
    proc = run_ggl("render", str(scene), "-o", str(tmp_path / "no" / "dir" / "x.png"), cwd=tmp_path)
    assert proc.returncode == 2 and "does not exist" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_good_scene_renders(tmp_path):
    scene = tmp_path / "ok.yaml"
    scene.write_text(GOOD)
    proc = run_ggl("render", str(scene), "-o", str(tmp_path / "ok.png"), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    from PIL import Image
    assert Image.open(tmp_path / "ok.png").size == (32, 24)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ok.png", "ok.yaml"]


def test_no_gl_exits_3(tmp_path):
    scene = tmp_path / "ok.yaml"
    scene.write_text(GOOD)
    env = dict(os.environ, GGL_GL_BACKEND="nonexistent-backend")
    proc = subprocess.run([sys.executable, "-m", "ggl_cli.cli.main", "render", str(scene), "-o",
                           str(tmp_path / "o.png")], capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 3, proc.stderr
    assert "no usable OpenGL" in proc.stderr and "apt-get install" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "o.png").exists()


def test_watch_without_gl_exits_3(tmp_path):
    scene = tmp_path / "ok.yaml"
    scene.write_text(GOOD)
    env = dict(os.environ, GGL_GL_BACKEND="nonexistent-backend")
    proc = subprocess.run([sys.executable, "-m", "ggl_cli.cli.main", "watch", str(scene)], capture_output=True,
                          text=True, env=env, timeout=60)
    assert proc.returncode == 3, proc.stderr
    assert "no usable OpenGL" in proc.stderr and "Traceback" not in proc.stderr


def test_check_needs_no_gpu(tmp_path):
    scene = tmp_path / "ok.yaml"
    scene.write_text(GOOD)
    env = dict(os.environ, GGL_GL_BACKEND="nonexistent-backend")
    code = ("import sys, runpy; sys.argv = ['ggl', 'check', sys.argv[1]]; "
            "import ggl_cli.cli.main as m\n"
            "try:\n    m.main()\nexcept SystemExit as e:\n    code = e.code\n"
            "print('moderngl' in sys.modules); sys.exit(code)")
    proc = subprocess.run([sys.executable, "-c", code, str(scene)], capture_output=True, text=True, env=env,
                          timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "False"      # never imported moderngl
    assert "ok" in proc.stderr + proc.stdout


def test_render_stats_report_uploads_reuse_culling_and_draws(tmp_path):
    (tmp_path / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    scene = tmp_path / "s.yaml"
    scene.write_text(GOOD.replace("objects:\n  - {mesh: cube}\n", "objects:\n"
                                  "  - {mesh: cube, position: [-1, 0, 0]}\n"
                                  "  - {mesh: cube, position: [1, 0, 0]}\n"
                                  "  - {mesh: m.obj}\n"
                                  "  - {name: gone, mesh: sphere, position: [0, 0, 50]}\n"))
    env = dict(os.environ, XDG_CACHE_HOME=str(tmp_path / "cache"))
    runs = [subprocess.run([sys.executable, "-m", "ggl_cli.cli.main", "render", str(scene), "-o",
                            str(tmp_path / "o.png"), "--stats"], capture_output=True, text=True, env=env, timeout=120)
            for _ in range(2)]
    for proc in runs:
        assert proc.returncode == 0, proc.stderr
        err = proc.stderr
        assert "drawn      2 draw calls, 3 instances" in err        # two cubes batched, one OBJ
        assert "culled     1 objects (gone)" in err
        assert "meshes     uploaded 2, reused 0" in err
        assert "passes     2 (main, output)" in err
        assert "targets    created 2, reused 0, released 0, resident 2" in err
    assert "disk cache hits 0, misses 1, writes 1" in runs[0].stderr
    assert "disk cache hits 1, misses 0, writes 0" in runs[1].stderr
