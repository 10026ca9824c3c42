"""Batch rendering (``ggl render a b --out-dir DIR --jobs N``) as users run it: subprocesses.

--jobs 2 writes byte-identical files to --jobs 1; a bad scene fails alone (exit 2, the others
are written, a summary names it); a worker process that dies takes only its scene with it.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

GGL = Path(sys.executable).with_name("ggl")


def ggl(*args, env=None, cwd=None) -> subprocess.CompletedProcess:
    cmd = [str(GGL)] if GGL.exists() else [sys.executable, "-m", "ggl_cli.cli.main"]
    return subprocess.run(cmd + [str(a) for a in args], capture_output=True, text=True,
                          timeout=300, env=env, cwd=cwd)


def small_scene(i: int) -> dict:
    return {
        "ggl": 1,
        "output": {"width": 64, "height": 48, "samples": 4},
        "camera": {"position": [0.3 * i, 1.0, 3.0]},
        "lights": [{"type": "point", "position": [1, 2, 2]}],
        "materials": {"m": {"diffuse": [0.2 + 0.1 * i, 0.4, 0.6], "specular": [1, 1, 1]}},
        "ground": {"size": 6},
        "objects": [{"mesh": ["sphere", "cube", "torus", "cone"][i % 4], "material": "m"}],
    }


@pytest.fixture
def scenes(tmp_path) -> list[Path]:
    out = []
    for i in range(5):
        p = tmp_path / "in" / f"s{i}.yaml"
        p.parent.mkdir(exist_ok=True)
        p.write_text(yaml.safe_dump(small_scene(i)), encoding="utf-8")
        out.append(p)
    return out


def test_jobs_2_is_byte_identical_to_jobs_1(tmp_path, scenes):
    one, two = tmp_path / "one", tmp_path / "two"
    r1 = ggl("render", *scenes, "--out-dir", one, "--jobs", "1")
    assert r1.returncode == 0, r1.stderr
    r2 = ggl("render", *scenes, "--out-dir", two, "--jobs", "2")
    assert r2.returncode == 0, r2.stderr
    names = sorted(p.name for p in one.iterdir())
    assert names == [f"s{i}.png" for i in range(5)]
    assert sorted(p.name for p in two.iterdir()) == names
    for n in names:
        assert (one / n).read_bytes() == (two / n).read_bytes(), n
    assert "rendered 5 of 5 scenes" in r2.stderr and "2 workers" in r2.stderr


def test_a_bad_scene_does_not_stop_the_batch(tmp_path, scenes):
    bad = tmp_path / "in" / "bad.yaml"
    bad.write_text("ggl: 1\ncamera: {position: [0, 0, 3]}\nobjects:\n  - {mesh: cub}\n")
    out = tmp_path / "out"
    for jobs in ("1", "2"):
        r = ggl("render", scenes[0], bad, scenes[1], tmp_path / "missing.yaml",
                "--out-dir", out / jobs, "--jobs", jobs)
        assert r.returncode == 2, r.stderr
        assert sorted(p.name for p in (out / jobs).iterdir()) == ["s0.png", "s1.png"]
        assert "bad.yaml:4" in r.stderr and "cub" in r.stderr
        assert "missing.yaml" in r.stderr
        assert "rendered 2 of 4 scenes" in r.stderr and "2 failed" in r.stderr
    assert (out / "1" / "s0.png").read_bytes() == (out / "2" / "s0.png").read_bytes()


def test_same_stem_twice_is_bad_input(tmp_path, scenes):
    other = tmp_path / "other" / "s0.yaml"
    other.parent.mkdir()
    other.write_text(scenes[0].read_text())
    r = ggl("render", scenes[0], other, "--out-dir", tmp_path / "out")
    assert r.returncode == 2 and "same output name" in r.stderr


@pytest.mark.slow
def test_a_crashing_worker_costs_only_its_scene(tmp_path, scenes):
    """A scene whose render kills the worker (a stand-in for a GL driver crash, injected
    through sitecustomize in the workers only) fails; the other scenes are still written."""
    hook = tmp_path / "hook"
    hook.mkdir()
    (hook / "sitecustomize.py").write_text(
        "import os, signal\n"
        "if os.environ.get('GGL_TEST_CRASH_SCENE'):\n"
        "    import ggl_cli.cli.render_one as rc\n"
        "    _orig = rc.render_one_to\n"
        "    def render_one_to(renderer, scene, target, stats, *args):\n"
        "        if scene.name == os.environ['GGL_TEST_CRASH_SCENE']:\n"
        "            os.kill(os.getpid(), signal.SIGKILL)\n"
        "        return _orig(renderer, scene, target, stats, *args)\n"
        "    rc.render_one_to = render_one_to\n")
    env = dict(os.environ, GGL_TEST_CRASH_SCENE="s2.yaml",
               PYTHONPATH=os.pathsep.join([str(hook)] + [p for p in [os.environ.get("PYTHONPATH")] if p]))
    out = tmp_path / "out"
    r = ggl("render", *scenes, "--out-dir", out, "--jobs", "2", env=env)
    assert r.returncode == 2, r.stderr
    assert sorted(p.name for p in out.iterdir()) == ["s0.png", "s1.png", "s3.png", "s4.png"]
    assert "s2.yaml" in r.stderr and "died" in r.stderr
    assert "rendered 4 of 5 scenes" in r.stderr
