"""``ggl watch`` never serves a file: whatever the URL (``..``, ``%2e%2e``, double encoding,
backslashes, absolute paths, absolute-form targets), only the page, frames, events and state
answer, and no asset of the scene (inside its folder or reached through ``..``) comes back.

No GPU: a :class:`WatchState` with a frame set by hand behind the real :class:`WatchServer`.
"""

from __future__ import annotations

import builtins
import http.client
import io
import os
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from ggl_cli.watch.server import WatchServer
from ggl_cli.watch.state import WatchState

ROOT = Path(__file__).resolve().parents[1]
SECRET = b"SECRET-ASSET-BYTES-outside"
INSIDE = b"INSIDE-ASSET-BYTES-inside"
SCENE_MARK = "SCENE-TEXT-MARKER"


@pytest.fixture
def served(tmp_path):
    project = tmp_path / "project"
    (project / "scenes").mkdir(parents=True)
    (project / "shared").mkdir()
    secret = project / "shared" / "secret.png"
    secret.write_bytes(SECRET)
    inside = project / "scenes" / "inside.png"
    inside.write_bytes(INSIDE)
    scene = project / "scenes" / "scene.yaml"
    scene.write_text(f"# {SCENE_MARK}\nggl: 1\ncamera: {{position: [0, 0, 5]}}\nmaterials:\n"
                     "  a: {texture: ../shared/secret.png}\n  b: {texture: inside.png}\n")
    state = WatchState(scene, "file")
    slot = state.add_scene(scene)
    pixels = np.zeros((2, 2, 3), np.uint8)
    buf = io.BytesIO()
    Image.fromarray(pixels).save(buf, format="PNG")
    state.set_frame(slot.id, buf.getvalue(), pixels, 0.01, 0.001, [], {secret, inside}, ())
    server = WatchServer(state, port=0, title="t").start()
    try:
        yield server, {"secret": secret, "inside": inside, "scene": scene, "root": tmp_path}
    finally:
        server.stop()


def request(port: int, target: str, method: str = "GET") -> tuple[int, bytes]:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    try:
        conn.putrequest(method, target, skip_host=True, skip_accept_encoding=True)
        conn.putheader("Host", f"127.0.0.1:{port}")
        conn.endheaders()
        r = conn.getresponse()
        return r.status, r.read()
    finally:
        conn.close()


def raw_request(port: int, line: bytes) -> bytes:
    """A request line sent as raw bytes (what http.client refuses to send)."""
    with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
        s.sendall(line + b"\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n")
        out = b""
        while chunk := s.recv(65536):
            out += chunk
    return out


def targets(files: dict[str, Path], port: int) -> list[str]:
    secret, inside, scene = str(files["secret"]), str(files["inside"]), str(files["scene"])
    out = [
        "/secret.png", "/inside.png", "/scene.yaml", "/scenes/scene.yaml", "/scenes/inside.png",
        "/../shared/secret.png", "/scenes/../shared/secret.png", "/../../../../../" + secret.lstrip("/"),
        "/%2e%2e/shared/secret.png", "/%2E%2E/shared/secret.png", "/.%2e/shared/secret.png",
        "/%252e%252e/shared/secret.png", "/%c0%ae%c0%ae/shared/secret.png", "/..%2fshared%2fsecret.png",
        "/..%5cshared%5csecret.png", "/..\\shared\\secret.png", "/%5c..%5cshared%5csecret.png",
        "/frame/../../shared/secret.png", "/frame/0.png/../../../shared/secret.png",
        "/frame/%2e%2e/%2e%2e/shared/secret.png", "/frame/0.png%2f..%2f..%2fsecret.png",
        "/frame/0.png;/../../secret.png", "/frame/0.png?v=1/../../secret.png", "/frame/0%2epng",
        "/frame/../inside.png", "/frame/inside.png", "/frame/" + inside, "/frame/0.png/" + secret,
        "/?../shared/secret.png", "/state.json?../secret.png", "/events?x=../secret.png",
        "/#/../shared/secret.png", secret, "/" + secret, "//" + secret.lstrip("/"), "/" + inside, scene,
        "file://" + secret, f"http://127.0.0.1:{port}{secret}", f"http://127.0.0.1:{port}/../shared/secret.png",
        "*", "/.git/config", "/etc/passwd",
    ]
    return out


def test_no_url_serves_a_scene_asset_or_any_file(served, monkeypatch):
    server, files = served
    port = server.port
    root = str(files["root"])
    opened: list[str] = []
    real_open, real_os_open = builtins.open, os.open

    def spy_open(file, *a, **k):
        if isinstance(file, (str, os.PathLike)) and root in os.fspath(file):
            opened.append(os.fspath(file))
        return real_open(file, *a, **k)

    def spy_os_open(path, *a, **k):
        if root in os.fspath(path):
            opened.append(os.fspath(path))
        return real_os_open(path, *a, **k)

    monkeypatch.setattr(builtins, "open", spy_open)
    monkeypatch.setattr(os, "open", spy_os_open)
    for target in targets(files, port):
        for method in ("GET", "HEAD"):
            code, body = request(port, target, method)
            assert code in (400, 404), (target, method, code)
            assert SECRET not in body and INSIDE not in body and SCENE_MARK.encode() not in body, target
    for line in (b"GET \\..\\shared\\secret.png HTTP/1.1", b"GET ..\\..\\shared\\secret.png HTTP/1.1",
                 b"GET ../shared/secret.png HTTP/1.1", b"GET " + os.fsencode(files["secret"]) + b" HTTP/1.0",
                 b"GET /frame/0.png/../../shared/secret.png HTTP/1.0", b"GET /../shared/secret.png"):
        reply = raw_request(port, line)
        status = reply.split(b" ", 2)[1] if reply.startswith(b"HTTP/") else b"0.9"
        # a request line without a version is HTTP/0.9: no status line, just the 404 body
        assert status in (b"400", b"404") or reply == b"not found\n", (line, reply[:80])
        assert SECRET not in reply and INSIDE not in reply, line
    assert opened == [], opened                      # nothing of a request reached the file system


def test_only_the_four_routes_answer(served):
    server, _files = served
    port = server.port
    for target in ("/", "/state.json", "/frame/0.png", "/frame/0.png?v=1"):
        code, body = request(port, target)
        assert code == 200, target
        assert SECRET not in body and INSIDE not in body and SCENE_MARK.encode() not in body, target
    assert request(port, "/events", "HEAD")[0] == 200
    assert request(port, "/frame/1.png")[0] == 404


WATCH_CHILD = r"""
import json, os, resource, sys, time
resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))
from pathlib import Path
from ggl_cli.watch.session import WatchSession

class ParseOnly:                       # the render thread's renderer, without a GPU: parse, then fail
    def render(self, scene):
        from ggl_cli.pipeline import load_scene
        load_scene(scene)
        raise RuntimeError("a hostile scene parsed")

t = time.perf_counter()
s = WatchSession(Path(sys.argv[1]), port=0, renderer_factory=ParseOnly).start()
slot = None
while time.perf_counter() - t < 20:
    slot = s.state.snapshot()["scenes"][0]
    if slot["status"] == "error":
        break
    time.sleep(0.02)
seconds = time.perf_counter() - t
peak_mb = 0.0                          # VmHWM: this process's own peak (ru_maxrss would include pytest's)
if os.path.exists("/proc/self/status"):
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            peak_mb = int(line.split()[1]) / 1024
print(json.dumps({"slot": slot, "seconds": seconds, "peak_mb": peak_mb}), flush=True)
os._exit(0)                            # a render thread stuck on the bomb must not keep us alive
"""


@pytest.mark.skipif(sys.platform == "win32", reason="resource limits are POSIX")
def test_watch_shows_an_alias_bomb_as_an_error_and_stays_up(tmp_path):
    """``ggl watch`` on a billion-laughs scene that goes through ``objects``/``children``:
    the render thread reports the error (line and limit) at once; neither parsing nor the
    list of files to watch for a broken scene (``referenced_files``) expands the bomb."""
    import json

    fan = 9
    lines = ["ggl: 1", "camera: {position: [0, 0, 5]}", "x0: &o0 [" + ", ".join(["{mesh: m.obj}"] * fan) + "]"]
    lines += [f"x{i}: &o{i} [" + ", ".join([f"{{mesh: cube, children: *o{i - 1}}}"] * fan) + "]" for i in range(1, 10)]
    bomb = tmp_path / "bomb.yaml"
    bomb.write_text("\n".join(lines) + "\nobjects: *o9\n")
    try:
        proc = subprocess.run([sys.executable, "-c", WATCH_CHILD, str(bomb)], cwd=ROOT, capture_output=True,
                              text=True, timeout=60)
    except subprocess.TimeoutExpired:
        pytest.fail("the watch session did not report the alias bomb within 60 s")
    assert proc.returncode == 0, proc.stderr[-2000:]
    r = json.loads(proc.stdout)
    slot = r["slot"]
    assert slot["status"] == "error", r
    assert any(f"{bomb}:9:" in e and "GGL_YAML_MAX_NODES" in e for e in slot["errors"]), slot["errors"]
    assert r["seconds"] < 5.0 and r["peak_mb"] < 150, r


@pytest.mark.skipif(sys.platform == "win32", reason="resource limits are POSIX")
def test_watch_survives_a_nul_byte_in_an_asset_path(tmp_path):
    """``mesh: "a\\0b.obj"``: the path cannot even be stat'ed (ValueError); the render thread
    must report it as the scene's error, not die."""
    import json

    scene = tmp_path / "nul.yaml"
    scene.write_text('ggl: 1\ncamera: {position: [0, 2, 5]}\nobjects:\n  - {mesh: "a\\0b.obj"}\n')
    proc = subprocess.run([sys.executable, "-c", WATCH_CHILD, str(scene)], cwd=ROOT, capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr[-2000:]
    slot = json.loads(proc.stdout)["slot"]
    assert slot["status"] == "error", (slot, proc.stderr[-1500:])
    assert any(f"{scene}:4:" in e for e in slot["errors"]), slot["errors"]
