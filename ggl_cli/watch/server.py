"""The preview's HTTP server (stdlib ``ThreadingHTTPServer``), loopback by default.

It serves exactly these routes, matched against the raw request path (never decoded, never
joined to a filesystem path; nothing of a request reaches the filesystem):

* ``/``                        - the page (:mod:`.page`);
* ``/frame/<id>.png[?v=N]``    - the newest good frame of scene ``<id>`` (an index), from memory;
* ``/frame/<id>.png?[v=N&]f=K`` - frame ``K`` of an animated scene's newest good version, from
  memory when at hand, else rendered by the render thread while the request waits (404 outside
  the clip, 409 with the diagnostics when that frame does not render, 503 when a newer
  request for the same scene replaced it); headers ``X-Frame-Version`` and ``X-Frame-Index``;
* ``/events``                  - server-sent events: the whole state as JSON on every change;
* ``/state.json``              - the same state, once.

Everything else is 404 (``GET``/``HEAD`` only). When bound to a loopback address, requests whose
``Host`` header is not a loopback name get 403, which stops DNS-rebinding pages from reading
the frames; a tunnel (``ssh -L 8000:127.0.0.1:8000 host``) still works because the browser
then talks to ``localhost``/``127.0.0.1`` on its side.
"""

from __future__ import annotations

import errno
import ipaddress
import json
import re
import socket
import threading
from collections.abc import Callable
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import TYPE_CHECKING

from .page import CONTENT_SECURITY_POLICY, page_html
from .state import WatchState

if TYPE_CHECKING:
    from .worker import FrameReply

FrameFn = Callable[[int, int], "FrameReply"]     # render_frame(scene id, frame)

FRAME_RE = re.compile(r"/frame/(0|[1-9][0-9]{0,5})\.png")
QUERY_RE = re.compile(r"(?:v=[0-9]{1,12})?|(?:v=[0-9]{1,12}&)?f=(0|[1-9][0-9]{0,6})")
LOOPBACK_NAMES = {"localhost", "localhost.", "127.0.0.1", "::1", "[::1]"}
DEFAULT_PORT = 8000
PORT_TRIES = 100
SSE_KEEPALIVE_S = 15.0


def is_loopback(host: str) -> bool:
    h = host.strip("[]")
    if h.lower() in ("localhost", "localhost."):
        return True
    try:
        return ipaddress.ip_address(h).is_loopback
    except ValueError:
        return False


def _host_name(header: str) -> str:
    """The name part of a ``Host`` header (``[::1]:8000`` -> ``::1``, ``a:1`` -> ``a``)."""
    h = header.strip().lower()
    if h.startswith("["):
        return h[1:h.find("]")] if "]" in h else h
    return h.rsplit(":", 1)[0] if h.count(":") == 1 else h


class _Server(ThreadingHTTPServer):
    daemon_threads = True
    allow_reuse_address = True

    def __init__(self, addr, handler, state: WatchState, title: str, frames: FrameFn | None = None):
        if ":" in addr[0]:
            self.address_family = socket.AF_INET6
        self.state = state
        self.frames = frames
        self.title = title
        self.page = page_html(title)
        self.check_host = is_loopback(addr[0])
        self.stopping = threading.Event()
        super().__init__(addr, handler)

    def server_bind(self) -> None:
        # HTTPServer.server_bind calls socket.getfqdn(), a reverse DNS lookup that can stall.
        import socketserver
        socketserver.TCPServer.server_bind(self)
        self.server_name = str(self.server_address[0])
        self.server_port = int(self.server_address[1])


class Handler(BaseHTTPRequestHandler):
    server: _Server
    server_version = "ggl-watch"
    sys_version = ""
    protocol_version = "HTTP/1.1"

    def log_message(self, format, *args):
        pass

    # -- helpers ------------------------------------------------------------------------
    def _send(self, code: int, body: bytes, ctype: str, extra: dict[str, str] | None = None) -> None:
        self.send_response(code)
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        self.send_header("Referrer-Policy", "no-referrer")
        self.send_header("Cross-Origin-Resource-Policy", "same-origin")
        for k, v in (extra or {}).items():
            self.send_header(k, v)
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(body)

    def _not_found(self) -> None:
        self._send(404, b"not found\n", "text/plain; charset=utf-8")

    def _host_ok(self) -> bool:
        if not self.server.check_host:
            return True
        host = self.headers.get("Host")
        if host is None:
            return self.request_version == "HTTP/1.0"
        return _host_name(host) in LOOPBACK_NAMES or is_loopback(_host_name(host))

    # -- routes -------------------------------------------------------------------------
    def do_HEAD(self) -> None:
        self.do_GET()

    def do_GET(self) -> None:
        raw = self.path
        path, _, query = raw.partition("?")
        if "#" in path:
            self._not_found()
            return
        if not self._host_ok():
            self._send(403, b"forbidden: unexpected Host header\n", "text/plain; charset=utf-8")
            return
        if path == "/" and not query:
            self._send(200, self.server.page, "text/html; charset=utf-8",
                       {"Content-Security-Policy": CONTENT_SECURITY_POLICY, "X-Frame-Options": "DENY"})
            return
        if path == "/state.json" and not query:
            body = json.dumps(self.server.state.snapshot()).encode("utf-8")
            self._send(200, body, "application/json")
            return
        if path == "/events" and not query:
            self._events()
            return
        m = FRAME_RE.fullmatch(path)
        q = QUERY_RE.fullmatch(query) if m else None
        if m and q:
            scene_id = int(m.group(1))
            if q.group(1) is not None:
                self._animation_frame(scene_id, int(q.group(1)))
                return
            self._send_image(self.server.state.image(scene_id))
            return
        self._not_found()

    def _send_image(self, image) -> None:
        """A frame from memory (png, version, frame index), or 404 when there is none."""
        if image is None:
            self._not_found()
            return
        png, version, index = image
        self._send(200, png, "image/png", {"X-Frame-Version": str(version), "X-Frame-Index": str(index)})

    def _animation_frame(self, scene_id: int, frame: int) -> None:
        if self.server.frames is None:                  # no render thread: only what is in memory
            self._send_image(self.server.state.image(scene_id, frame))
            return
        reply = self.server.frames(scene_id, frame)
        if reply.status == 200 and reply.png is not None:
            self._send(200, reply.png, "image/png", {
                "X-Frame-Version": str(reply.version), "X-Frame-Index": str(reply.frame),
                "X-Render-Ms": f"{reply.seconds * 1000:.1f}"})
            return
        body = (reply.message or "not found").encode("utf-8", "replace") + b"\n"
        self._send(reply.status, body, "text/plain; charset=utf-8")

    def _events(self) -> None:
        state = self.server.state
        self.send_response(200)
        self.send_header("Content-Type", "text/event-stream; charset=utf-8")
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        self.send_header("Connection", "close")
        self.end_headers()
        self.close_connection = True
        if self.command == "HEAD":
            return
        try:
            self.wfile.write(b"retry: 1000\n\n")
            seq = None
            while not state.closed and not self.server.stopping.is_set():
                snap = state.snapshot()
                if snap["seq"] != seq:
                    seq = snap["seq"]
                    data = json.dumps(snap, separators=(",", ":"))
                    self.wfile.write(f"id: {seq}\ndata: {data}\n\n".encode())
                    self.wfile.flush()
                assert seq is not None                 # the first snapshot always differs from None
                new = state.wait(seq, timeout=SSE_KEEPALIVE_S)
                if new == seq and not state.closed:
                    self.wfile.write(b": keep-alive\n\n")
                    self.wfile.flush()
        except (BrokenPipeError, ConnectionResetError, ConnectionAbortedError, OSError):
            pass


class WatchServer:
    """Binds (``port=None``: 8000 or the next free one; ``0``: any free port) and serves."""

    def __init__(self, state: WatchState, host: str = "127.0.0.1", port: int | None = None,
                 title: str = "", frames: FrameFn | None = None):
        self.state = state
        self.host = host
        self.httpd = _bind(state, host, port, title, frames)
        self.port = int(self.httpd.server_address[1])
        self._thread: threading.Thread | None = None

    @property
    def url(self) -> str:
        h = self.host
        if h in ("", "0.0.0.0", "::"):
            h = "127.0.0.1" if h != "::" else "::1"
        if ":" in h:
            h = f"[{h}]"
        return f"http://{h}:{self.port}/"

    def start(self) -> WatchServer:
        self._thread = threading.Thread(target=self.httpd.serve_forever, kwargs={"poll_interval": 0.2},
                                        name="ggl-watch-http", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self.httpd.stopping.set()
        self.state.close()
        if self._thread is not None:
            self.httpd.shutdown()
            self._thread.join(5)
        self.httpd.server_close()


def _bind(state: WatchState, host: str, port: int | None, title: str, frames: FrameFn | None) -> _Server:
    if port is not None:
        return _Server((host, port), Handler, state, title, frames)
    last: OSError | None = None
    for p in range(DEFAULT_PORT, DEFAULT_PORT + PORT_TRIES):
        try:
            return _Server((host, p), Handler, state, title, frames)
        except OSError as exc:
            if exc.errno not in (errno.EADDRINUSE, errno.EACCES):
                raise
            last = exc
    try:
        return _Server((host, 0), Handler, state, title, frames)
    except OSError:
        raise (last or OSError("no free port")) from None

