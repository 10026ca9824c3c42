"""``ggl watch --window`` for real: a glfw window on a virtual X display (Xvfb), its pixels
read back through the X server, updated on save, errors in its title."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest
from conftest import require

SCENE = """\
ggl: 1
output: {{width: 64, height: 48, samples: 1, background: {bg}, color_space: linear}}
camera: {{position: [0, 1, 3]}}
"""


@pytest.fixture
def xdisplay(xvfb_display):
    try:
        import glfw  # noqa: F401
        from Xlib import display
    except Exception:
        require(False, "glfw and python-xlib are missing: pip install -e '.[test]'")
    d = display.Display(xvfb_display)
    yield xvfb_display, d
    d.close()


def pixel(d, x: int, y: int) -> tuple[int, int, int]:
    from Xlib import X
    raw = d.screen().root.get_image(x, y, 1, 1, X.ZPixmap, 0xFFFFFFFF).data
    return raw[2], raw[1], raw[0]          # BGRX


def window_titles(d) -> list[str]:
    out = []
    for w in d.screen().root.query_tree().children:
        name = w.get_wm_name()
        if name:
            out.append(name if isinstance(name, str) else name.decode("utf-8", "replace"))
    return out


def wait_for(fn, timeout: float = 20.0):
    deadline = time.monotonic() + timeout
    while True:
        value = fn()
        if value:
            return value
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.1)


def test_window_shows_frames_updates_and_reports_errors(xdisplay, tmp_path):
    # background values chosen so that value * 255 is not a rounding tie
    name, d = xdisplay
    scene = tmp_path / "s.yaml"
    scene.write_text(SCENE.format(bg="[0.2, 0.6, 0.92]"))
    env = dict(os.environ, DISPLAY=name)
    proc = subprocess.Popen([sys.executable, "-m", "ggl_cli.cli.main", "watch", str(scene), "--window",
                             "--port", "0"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        # the window (800x600 at the origin) shows the frame letterboxed: its centre is the background
        wait_for(lambda: pixel(d, 400, 300) == (51, 153, 235))
        scene.write_text(SCENE.format(bg="[0.8, 0.12, 0.32]"))
        wait_for(lambda: pixel(d, 400, 300) == (204, 31, 82))
        scene.write_text(SCENE.format(bg="[0.8, 0.12, 0.32]") + "objects: [{mesh: cubee}]\n")
        title = wait_for(lambda: next((t for t in window_titles(d) if "ERROR" in t), None))
        assert "s.yaml:4:" in title and "cubee" in title
        assert pixel(d, 400, 300) == (204, 31, 82)          # the last good frame stays
        scene.write_text(SCENE.format(bg="[0.12, 0.92, 0.12]"))
        wait_for(lambda: pixel(d, 400, 300) == (31, 235, 31))
        assert proc.poll() is None
    finally:
        proc.terminate()
        _out, err = proc.communicate(timeout=20)
    assert proc.returncode == 0, err
    assert "Traceback" not in err
