"""``ggl watch`` without a browser: the server in-process on a free port, plain HTTP and SSE.

Covers: page/frame/state routes, an SSE event after each save, the error state (with the
line number) after broken YAML / schema errors / missing assets, recovery, delete+recreate
saves, a folder gallery where scenes update on their own, path traversal (404), the Host
check, port selection and the CLI's refusals.
"""

from __future__ import annotations

import http.client
import importlib.util
import io
import json
import os
import queue
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from conftest import watch_scene_text as scene_text
from PIL import Image

from ggl_cli.watch import server as server_mod
from ggl_cli.watch.session import WatchSession

EVENT_TIMEOUT = 20.0


# line 7 is the material; this breaks the YAML there
BROKEN_YAML = scene_text().replace("  m: {diffuse", "  m: diffuse: {diffuse")
BROKEN_LINE = 7
# schema error on line 5
BAD_SCHEMA = scene_text().replace("type: directional", "type: directonal")
BAD_SCHEMA_LINE = 5

TRI_OBJ = "v -1 0 0\nv 1 0 0\nv 0 1.5 0\nf 1 2 3\n"
QUAD_OBJ = "v -1 0 0\nv 1 0 0\nv 1 1 0\nv -1 1 0\nf 1 2 3 4\n"


class SSE:
    """A tiny server-sent-events client: every ``data:`` message, parsed, into a queue."""

    def __init__(self, base: str):
        self.q: queue.Queue = queue.Queue()
        self.last = None
        self.resp = urllib.request.urlopen(base + "events", timeout=60)
        assert self.resp.headers["Content-Type"].startswith("text/event-stream")
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self) -> None:
        data: list[str] = []
        try:
            for raw in self.resp:
                line = raw.decode("utf-8").rstrip("\r\n")
                if line.startswith("data:"):
                    data.append(line[5:].lstrip())
                elif line == "" and data:
                    self.q.put(json.loads("\n".join(data)))
                    data = []
        except Exception:
            pass

    def wait(self, pred, timeout: float = EVENT_TIMEOUT, what: str = "event") -> dict:
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise AssertionError(f"no {what} within {timeout}s; last state: {json.dumps(self.last, indent=1)}")
            try:
                state = self.q.get(timeout=left)
            except queue.Empty:
                continue
            self.last = state
            if pred(state):
                return state

    def close(self) -> None:
        try:
            self.resp.close()
        except Exception:
            pass


def scene(state: dict, i: int = 0) -> dict:
    return state["scenes"][i]


def version_at_least(v: int, i: int = 0):
    return lambda st: len(st["scenes"]) > i and scene(st, i)["version"] >= v and scene(st, i)["status"] == "ok"


def get(base: str, path: str) -> tuple[int, dict, bytes]:
    with urllib.request.urlopen(base + path.lstrip("/"), timeout=10) as r:
        return r.status, dict(r.headers), r.read()


def raw_get(port: int, path: str, host: str | None = None, method: str = "GET") -> tuple[int, bytes]:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    try:
        conn.putrequest(method, path, skip_host=True, skip_accept_encoding=True)
        conn.putheader("Host", host or f"127.0.0.1:{port}")
        conn.endheaders()
        r = conn.getresponse()
        return r.status, r.read()
    finally:
        conn.close()


def png_pixels(data: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))


def write(path: Path, text: str) -> None:
    """Write like an editor: in place (truncate + write)."""
    path.write_text(text, encoding="utf-8")


def write_atomic(path: Path, text: str) -> None:
    """Write like an "atomic save": a temp file renamed over the original."""
    tmp = path.with_name("." + path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


@pytest.fixture
def session_factory():
    made: list[tuple[WatchSession, SSE | None]] = []
    logs: list[str] = []

    def make(target: Path, **kw) -> tuple[WatchSession, SSE]:
        kw.setdefault("port", 0)
        s = WatchSession(target, log=lambda msg, error=False: logs.append(msg), **kw).start()
        sse = SSE(s.url)
        made.append((s, sse))
        return s, sse

    make.logs = logs
    yield make
    for s, sse in made:
        s.stop()
        sse.close()


@pytest.fixture
def scene_file(tmp_path: Path) -> Path:
    p = tmp_path / "scene.yaml"
    p.write_text(scene_text(), encoding="utf-8")
    return p


# -- routes and first frame -------------------------------------------------------------

def test_page_frame_state_and_first_event(session_factory, scene_file, renderer):
    s, sse = session_factory(scene_file)
    assert s.url.startswith("http://127.0.0.1:")
    st = sse.wait(version_at_least(1), what="first frame")
    assert scene(st)["width"] == 96 and scene(st)["height"] == 64
    assert scene(st)["errors"] is None and scene(st)["name"] == "scene.yaml"

    code, headers, body = get(s.url, "/")
    assert code == 200 and headers["Content-Type"].startswith("text/html")
    assert b"EventSource" in body and b"/events" in body
    assert "default-src 'none'" in headers["Content-Security-Policy"]
    assert headers["X-Content-Type-Options"] == "nosniff"

    code, headers, body = get(s.url, "/frame/0.png?v=1")
    assert code == 200 and headers["Content-Type"] == "image/png"
    direct = renderer.render(scene_file).pixels
    np.testing.assert_array_equal(png_pixels(body), direct)

    code, _, body = get(s.url, "/state.json")
    state = json.loads(body)
    assert state["mode"] == "file" and scene(state)["version"] == 1


# -- edits, errors, recovery -------------------------------------------------------------

def test_edit_sends_event_and_new_frame(session_factory, scene_file, renderer):
    s, sse = session_factory(scene_file)
    sse.wait(version_at_least(1))
    _, _, first = get(s.url, "/frame/0.png")

    write(scene_file, scene_text(color=(0.1, 0.2, 0.9)))
    st = sse.wait(version_at_least(2), what="frame after edit")
    assert scene(st)["errors"] is None
    _, headers, second = get(s.url, "/frame/0.png?v=2")
    assert headers["X-Frame-Version"] == "2"
    assert second != first
    np.testing.assert_array_equal(png_pixels(second), renderer.render(scene_file).pixels)


def test_broken_yaml_keeps_last_image_and_recovers(session_factory, scene_file, renderer):
    s, sse = session_factory(scene_file)
    sse.wait(version_at_least(1))
    _, _, good = get(s.url, "/frame/0.png")

    write(scene_file, BROKEN_YAML)
    st = sse.wait(lambda st: scene(st)["errors"] is not None, what="error state")
    errs = scene(st)["errors"]
    assert any(f"{scene_file}:{BROKEN_LINE}:" in e and "YAML" in e for e in errs), errs
    assert scene(st)["version"] == 1 and scene(st)["has_frame"]
    _, _, still = get(s.url, "/frame/0.png")
    assert still == good                          # the last good image stays
    assert any(f"{scene_file}:{BROKEN_LINE}" in m for m in session_factory.logs)   # and the terminal

    write(scene_file, BAD_SCHEMA)
    st = sse.wait(lambda st: scene(st)["errors"] is not None
                  and any(f":{BAD_SCHEMA_LINE}:" in e for e in scene(st)["errors"]), what="schema error")
    assert any("directonal" in e for e in scene(st)["errors"])

    write(scene_file, scene_text(color=(0.2, 0.9, 0.2)))
    st = sse.wait(version_at_least(2), what="recovery")
    assert scene(st)["errors"] is None
    _, _, new = get(s.url, "/frame/0.png")
    np.testing.assert_array_equal(png_pixels(new), renderer.render(scene_file).pixels)


def test_delete_and_recreate_is_followed(session_factory, scene_file):
    _s, sse = session_factory(scene_file)
    sse.wait(version_at_least(1))

    write_atomic(scene_file, scene_text(color=(0.9, 0.9, 0.1)))       # rename over the file
    sse.wait(version_at_least(2), what="frame after atomic save")

    scene_file.unlink()                                                 # vim-style: gone a while
    st = sse.wait(lambda st: scene(st)["errors"] is not None, what="missing-file error")
    assert any("not found" in e for e in scene(st)["errors"])
    scene_file.write_text(scene_text(color=(0.1, 0.9, 0.9)), encoding="utf-8")
    sse.wait(version_at_least(3), what="frame after recreate")

    write(scene_file, scene_text(color=(0.5, 0.5, 0.5)))                # still watched afterwards
    st = sse.wait(version_at_least(4), what="frame after a later edit")
    assert scene(st)["errors"] is None


def test_missing_asset_then_created_then_edited(session_factory, tmp_path):
    p = tmp_path / "obj.yaml"
    p.write_text(scene_text(mesh="sub/tri.obj"), encoding="utf-8")
    s, sse = session_factory(p)
    st = sse.wait(lambda st: scene(st)["errors"] is not None, what="missing asset error")
    assert any(f"{p}:9:" in e and "not found" in e for e in scene(st)["errors"]), scene(st)["errors"]
    assert not scene(st)["has_frame"]

    renders = scene(st)["renders"]
    (tmp_path / "sub").mkdir()                          # the folder did not exist either
    (tmp_path / "sub" / "tri.obj").write_text(TRI_OBJ, encoding="utf-8")
    st = sse.wait(lambda st: scene(st)["renders"] > renders and scene(st)["status"] != "rendering",
                  what="a re-render once the asset exists")
    if importlib.util.find_spec("ggl_cli.assets.registry") is None:
        pytest.skip("the OBJ loader (ggl_cli.assets.registry) is not in this checkout yet")
    st = sse.wait(version_at_least(1), what="frame once the asset exists") if not scene(st)["has_frame"] else st
    _, _, tri = get(s.url, "/frame/0.png")

    (tmp_path / "sub" / "tri.obj").write_text(QUAD_OBJ, encoding="utf-8")    # asset edit
    sse.wait(version_at_least(2), what="frame after the asset changed")
    _, _, quad = get(s.url, "/frame/0.png")
    assert quad != tri

    (tmp_path / "sub" / "tri.obj").write_text("v 1 2\nf 1 2 9\n", encoding="utf-8")   # broken asset
    st = sse.wait(lambda st: scene(st)["errors"] is not None, what="broken asset error")
    assert any("tri.obj" in e for e in scene(st)["errors"]), scene(st)["errors"]
    (tmp_path / "sub" / "tri.obj").write_text(TRI_OBJ, encoding="utf-8")
    st = sse.wait(version_at_least(3), what="recovery from broken asset")


def test_gallery_scenes_update_on_their_own(session_factory, tmp_path):
    (tmp_path / "a.yaml").write_text(scene_text(color=(1, 0, 0)), encoding="utf-8")
    (tmp_path / "b.yaml").write_text(scene_text(color=(0, 1, 0)), encoding="utf-8")
    (tmp_path / "notes.txt").write_text("not a scene", encoding="utf-8")
    s, sse = session_factory(tmp_path)
    st = sse.wait(lambda st: all(x["version"] >= 1 for x in st["scenes"]), what="gallery frames")
    assert st["mode"] == "dir" and [x["name"] for x in st["scenes"]] == ["a.yaml", "b.yaml"]

    write(tmp_path / "a.yaml", scene_text(color=(0, 0, 1)))
    st = sse.wait(version_at_least(2, 0), what="a re-rendered")
    s.wait_idle(5)
    time.sleep(0.3)
    st = json.loads(get(s.url, "/state.json")[2])
    assert scene(st, 1)["version"] == 1 and scene(st, 1)["renders"] == 1      # b untouched

    write(tmp_path / "b.yaml", BROKEN_YAML)
    st = sse.wait(lambda st: scene(st, 1)["errors"] is not None, what="b broken")
    assert scene(st, 0)["errors"] is None

    (tmp_path / "c.yaml").write_text(scene_text(color=(1, 1, 0)), encoding="utf-8")
    st = sse.wait(lambda st: len(st["scenes"]) == 3 and scene(st, 2)["version"] >= 1, what="new scene c")
    assert scene(st, 2)["name"] == "c.yaml"
    code, _, body = get(s.url, "/frame/2.png")
    assert code == 200 and png_pixels(body).shape == (64, 96, 3)


# -- security ------------------------------------------------------------------------------

TRAVERSAL = [
    "/../etc/passwd",
    "/../../../../etc/passwd",
    "/%2e%2e/%2e%2e/etc/passwd",
    "/%2e%2e%2fetc%2fpasswd",
    "/..%2f..%2fetc%2fpasswd",
    "//etc/passwd",
    "/etc/passwd",
    "/frame/../../x",
    "/frame/../../../etc/passwd",
    "/frame/%2e%2e/%2e%2e/etc/passwd",
    "/frame/0.png/../../etc/passwd",
    "/frame/0.png/",
    "/frame/0.png?v=../../etc/passwd",
    "/frame/0.png%00.txt",
    "/frame/00.png",
    "/frame/-1.png",
    "/frame/7.png",
    "/frame/0.PNG",
    "/frame/scene.yaml",
    "/events/../etc/passwd",
    "/state.json/../../etc/passwd",
    "/index.html",
    "/scene.yaml",
    "/.git/config",
    "/\\..\\..\\etc\\passwd",
    "http://127.0.0.1/etc/passwd",
    "*",
]


def test_traversal_and_unknown_paths_are_404(session_factory, scene_file):
    s, sse = session_factory(scene_file)
    sse.wait(version_at_least(1))
    port = s.server.port
    for path in TRAVERSAL + [str(scene_file), "/" + str(scene_file), "/frame/" + str(scene_file)]:
        code, body = raw_get(port, path)
        assert code == 404, (path, code)
        assert b"root:" not in body and b"ggl:" not in body, path
    assert raw_get(port, "/frame/0.png")[0] == 200
    assert raw_get(port, "/frame/0.png", method="HEAD")[0] == 200
    assert raw_get(port, "/", method="POST")[0] in (404, 405, 501)


def test_host_header_is_checked_on_loopback(session_factory, scene_file):
    s, sse = session_factory(scene_file)
    sse.wait(version_at_least(1))
    port = s.server.port
    assert raw_get(port, "/", host="evil.example:80")[0] == 403
    assert raw_get(port, "/frame/0.png", host="attacker.test")[0] == 403
    for ok in (f"localhost:{port}", f"127.0.0.1:{port}", "localhost:9000", "[::1]:8000"):
        assert raw_get(port, "/", host=ok)[0] == 200, ok


def test_default_port_is_8000_or_next_free(monkeypatch, tmp_path, scene_file):
    busy = socket.socket()
    busy.bind(("127.0.0.1", 0))
    busy.listen()
    taken = busy.getsockname()[1]
    monkeypatch.setattr(server_mod, "DEFAULT_PORT", taken)
    from ggl_cli.watch.state import WatchState
    srv = server_mod.WatchServer(WatchState(scene_file, "file"), "127.0.0.1", None)
    try:
        assert taken < srv.port < taken + server_mod.PORT_TRIES
    finally:
        srv.httpd.server_close()
        busy.close()


# -- the CLI -------------------------------------------------------------------------------

def test_cli_refuses_missing_target_and_window_without_display(tmp_path, scene_file, monkeypatch):
    from typer.testing import CliRunner

    from ggl_cli.cli.main import app
    r = CliRunner().invoke(app, ["watch", str(tmp_path / "nope.yaml")])
    assert r.exit_code == 2 and "no such scene file or folder" in r.output
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    r = CliRunner().invoke(app, ["watch", str(scene_file), "--window"])
    assert r.exit_code == 2
    assert "no display: use the browser preview (default)" in r.output


def test_cli_serves_prints_url_warns_and_stops_on_ctrl_c(tmp_path, scene_file):
    ggl = Path(sys.executable).with_name("ggl")
    cmd = [str(ggl)] if ggl.exists() else [sys.executable, "-m", "ggl_cli.cli.main"]
    proc = subprocess.Popen(cmd + ["watch", str(scene_file), "--host", "0.0.0.0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        assert line.startswith("ggl watch: http://127.0.0.1:"), line
        url = line.split()[2]
        deadline = time.monotonic() + EVENT_TIMEOUT
        while True:
            st = json.loads(get(url, "/state.json")[2])
            if scene(st)["version"] >= 1:
                break
            assert time.monotonic() < deadline, st
            time.sleep(0.1)
        # non-loopback bind: no Host check, but a warning on stderr
        assert raw_get(int(url.rsplit(":", 1)[1].strip("/")), "/", host="lan-name:1")[0] == 200
    finally:
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=15)
    assert proc.returncode == 0, err
    assert "is not a loopback address" in err
    assert "scene.yaml: 96x64" in out
