"""``ggl doctor``: the report on a working machine (EGL on llvmpipe here), and on machines
where EGL fails or crashes (simulated in the probe processes through sitecustomize)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

GGL = Path(sys.executable).with_name("ggl")

HOOK = """\
import os, signal
mode = os.environ.get("GGL_TEST_BREAK_GL")
if mode:
    import moderngl
    _orig = moderngl.create_standalone_context
    def create_standalone_context(*a, **kw):
        if mode == "crash":
            os.kill(os.getpid(), signal.SIGSEGV)
        if mode == "fail":
            raise Exception("eglInitialize failed (0x3001)")
        return _orig(*a, **kw)
    moderngl.create_standalone_context = create_standalone_context
"""


def doctor(*args, break_gl: str | None = None, tmp_path: Path | None = None, display=None):
    env = dict(os.environ)
    env.pop("GGL_GL_BACKEND", None)
    env.pop("DISPLAY", None)
    if display:
        env["DISPLAY"] = display
    if break_gl:
        assert tmp_path is not None
        hook = tmp_path / "hook"
        hook.mkdir(exist_ok=True)
        (hook / "sitecustomize.py").write_text(HOOK)
        env["GGL_TEST_BREAK_GL"] = break_gl
        env["PYTHONPATH"] = os.pathsep.join([str(hook)] + [p for p in [env.get("PYTHONPATH")] if p])
    cmd = [str(GGL)] if GGL.exists() else [sys.executable, "-m", "ggl_cli.cli.main"]
    return subprocess.run(cmd + ["doctor", *args], capture_output=True, text=True, env=env,
                          timeout=300)


@pytest.fixture(scope="module")
def healthy():
    r = doctor("--json")
    if r.returncode == 3:
        pytest.skip(f"no working EGL on this machine: {r.stdout[-500:]}")
    return r


def test_doctor_reports_a_working_egl(healthy):
    assert healthy.returncode == 0, healthy.stdout + healthy.stderr
    d = json.loads(healthy.stdout)
    egl = d["backends"]["egl"]
    assert d["selected"] == "egl" and d["ok"] and egl["ok"]
    assert egl["renderer"] and egl["version"]
    assert egl["version_code"] >= 330
    assert egl["max_samples"] >= 1 and egl["max_texture_size"] >= 1024
    assert {"gl33_core", "float_targets", "msaa", "render"} <= set(egl["checks"])
    assert all(c["ok"] for c in egl["checks"].values()), egl["checks"]
    assert not [p for p in d["problems"] if p["severity"] == "error"]
    # without DISPLAY the X11 backend is not tried, and that is only a note
    assert d["backends"]["x11"].get("skipped")


def test_doctor_text_report():
    r = doctor()
    if r.returncode == 3:
        pytest.skip("no working EGL on this machine")
    assert r.returncode == 0, r.stdout + r.stderr
    for word in ("backend EGL (used by ggl): ok", "renderer", "GL version", "max samples",
                 "max texture size", "anisotropy", "GL 3.3 core", "float targets", "MSAA",
                 "test render", "ggl can render through EGL"):
        assert word in r.stdout, word
    assert "backend X11" in r.stdout and "DISPLAY is not set" in r.stdout


def test_doctor_when_egl_fails(tmp_path):
    r = doctor("--json", break_gl="fail", tmp_path=tmp_path)
    assert r.returncode == 3, r.stdout + r.stderr
    d = json.loads(r.stdout)
    assert not d["ok"] and d["exit_code"] == 3
    assert "eglInitialize failed" in d["backends"]["egl"]["error"]
    errors = [p for p in d["problems"] if p["severity"] == "error"]
    assert errors and "apt-get install" in errors[0]["fix"]
    text = doctor(break_gl="fail", tmp_path=tmp_path)
    assert text.returncode == 3
    assert "FAILED" in text.stdout and "fix: apt-get install -y" in text.stdout
    assert "ggl cannot render" in text.stdout


def test_doctor_survives_a_crashing_driver(tmp_path):
    r = doctor("--json", "--backend", "egl", break_gl="crash", tmp_path=tmp_path)
    assert r.returncode == 3, r.stdout + r.stderr
    d = json.loads(r.stdout)
    egl = d["backends"]["egl"]
    assert egl.get("crashed") and "signal" in egl["error"]
    assert any("crashed" in p["fix"] for p in d["problems"])


def test_doctor_bad_option():
    r = doctor("--backend", "vulkan")
    assert r.returncode == 2 and "--backend" in r.stderr


def test_doctor_probes_x11_on_a_virtual_display(xvfb_display):
    """With an X server (Xvfb) the X11/GLX backend is probed for real."""
    r = doctor("--json", display=xvfb_display)
    d = json.loads(r.stdout)
    x11 = d["backends"]["x11"]
    assert x11["ok"], x11
    assert x11["checks"]["render"]["ok"] and x11["version_code"] >= 330
    assert r.returncode == 0
