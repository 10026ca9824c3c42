"""A watch session (state + render thread + file watcher + HTTP server) and ``ggl watch``.

:class:`WatchSession` is what tests and the benchmark drive in-process::

    with WatchSession("scene.yaml", port=0) as s:     # port 0: any free port
        print(s.url)

:func:`cli_entry` is the command behind ``ggl watch`` (``ggl_cli/cli/main.py`` only forwards
its options): it prints the URL, the render results and every error, and returns the exit code
(0 after Ctrl-C, 2 for bad options: missing target, busy port, ``--window`` without a display).
"""

from __future__ import annotations

import os
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

from ..errors import OptionError
from .server import WatchServer, is_loopback
from .state import WatchState
from .watcher import SCENE_SUFFIXES, FileWatcher
from .worker import RenderWorker, SceneRenderer


def discover(folder: Path) -> list[Path]:
    """The gallery's scenes: ``*.yaml`` (and ``*.yml``) directly in ``folder``, sorted."""
    return sorted(p for p in folder.iterdir()
                  if p.suffix in SCENE_SUFFIXES and p.is_file() and not p.name.startswith("."))


class WatchSession:
    def __init__(self, target: str | Path, host: str = "127.0.0.1", port: int | None = None,
                 strict: bool = False, use_cache: bool = True, debounce_ms: int = 50,
                 poll_s: float = 1.0, log: Callable[..., None] | None = None,
                 renderer_factory: Callable[[], SceneRenderer] | None = None):
        target = Path(os.path.abspath(Path(target).expanduser()))
        if not target.exists():
            raise OptionError(f"{target}: no such scene file or folder")
        self.target = target
        self.host = host
        self.port = port
        self.log = log or (lambda *a, **k: None)
        mode = "dir" if target.is_dir() else "file"
        self.state = WatchState(target, mode)
        if mode == "dir":
            for p in discover(target):
                self.state.add_scene(p, name=p.name)
        else:
            self.state.add_scene(target, name=target.name)
        if renderer_factory is None:
            def renderer_factory():
                from ..pipeline import Renderer
                return Renderer(strict=strict, use_cache=use_cache)
        self.worker = RenderWorker(self.state, renderer_factory, self.log, on_result=self._on_result)
        self.watcher = FileWatcher(self.state, self.worker.request, self.log, debounce_ms=debounce_ms,
                                   poll_s=poll_s, busy=self.worker.pending)
        self.server: WatchServer | None = None
        self.stop_event = threading.Event()

    @property
    def url(self) -> str:
        return self.server.url if self.server else ""

    def start(self) -> WatchSession:
        title = str(self.target)
        self.server = WatchServer(self.state, self.host, self.port, title=title,   # fail early
                                  frames=self.worker.render_frame)
        self.server.start()
        self.worker.start()
        self.worker.request(range(len(self.state.slots)))
        self.watcher.start()
        return self

    def _on_result(self, scene_id: int) -> None:
        if self.watcher.is_alive():
            self.watcher.refresh()

    def wait_idle(self, timeout: float = 30.0) -> bool:
        return self.worker.wait_idle(timeout)

    def stop(self) -> None:
        self.stop_event.set()
        self.watcher.stop()
        if self.server is not None:
            self.server.stop()
        self.state.close()
        self.worker.stop()

    def __enter__(self) -> WatchSession:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


def _echo(msg: str, error: bool = False) -> None:
    stamp = time.strftime("%H:%M:%S")
    stream = sys.stderr if error else sys.stdout
    for i, line in enumerate(msg.splitlines() or [""]):
        print(f"[{stamp}] {line}" if i == 0 else f"           {line}", file=stream, flush=True)


def _sigterm_as_interrupt() -> None:
    """Stop cleanly on SIGTERM too (``timeout``, service managers), like on Ctrl-C."""
    import signal

    def raise_interrupt(_sig, _frame):
        raise KeyboardInterrupt
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, raise_interrupt)


def _probe_gl():
    """Create and drop a headless context in a throwaway thread (an EGL context made current
    in the main thread would stop a --window GLX context from becoming current there).
    Returns the GpuUnavailable error, or None when OpenGL works."""
    from ..errors import GpuUnavailable
    from ..gpu.context import create_context
    found: list = []

    def probe() -> None:
        try:
            create_context().release()
        except GpuUnavailable as exc:
            found.append(exc)
    t = threading.Thread(target=probe, name="ggl-gl-probe")
    t.start()
    t.join()
    return found[0] if found else None


def cli_entry(target: Path, port: int = 0, host: str = "127.0.0.1", open_browser: bool = False,
              window: bool = False, strict: bool = False, use_cache: bool = True,
              debounce_ms: int = 50) -> int:
    """Run ``ggl watch`` until Ctrl-C (or the window closes); returns the exit code."""
    def err(msg: str) -> int:
        print(msg, file=sys.stderr, flush=True)
        return 2

    if window:
        from . import window as win
        if not win.display_available():
            return err(win.NO_DISPLAY)
        if win.backend() is None:
            return err(win.NO_BACKEND)
    if not 0 <= port <= 65535:
        return err(f"ggl watch: --port {port}: must be 0..65535")
    problem = _probe_gl()                 # no OpenGL at all: say so now (exit 3), not per save
    if problem is not None:
        print(problem.format(), file=sys.stderr, flush=True)
        return problem.exit_code
    try:
        session = WatchSession(target, host=host, port=port or None, strict=strict,
                               use_cache=use_cache, debounce_ms=debounce_ms, log=_echo)
        session.start()
    except OptionError as exc:
        return err(exc.format())
    except OSError as exc:
        where = f"{host}:{port}" if port else f"{host} (ports 8000..8099)"
        return err(f"ggl watch: cannot listen on {where}: {exc.strerror or exc}")

    url = session.url
    server = session.server
    assert server is not None             # start() made it
    n = len(session.state.slots)
    what = (f"{n} scene{'s' if n != 1 else ''} in {session.target}" if session.state.mode == "dir"
            else str(session.target))
    print(f"ggl watch: {url}  (watching {what}; Ctrl-C to stop)", flush=True)
    if not is_loopback(host):
        print(f"warning: --host {host} is not a loopback address: anyone who can reach this port can "
              f"see your renders (no authentication); prefer the default 127.0.0.1 with "
              f"`ssh -L {server.port}:127.0.0.1:{server.port} HOST`", file=sys.stderr,
              flush=True)
    elif os.environ.get("SSH_CONNECTION"):
        p = server.port
        print(f"over SSH: on your machine run `ssh -L {p}:127.0.0.1:{p} <this host>` and open "
              f"http://127.0.0.1:{p}/", flush=True)
    _sigterm_as_interrupt()
    if open_browser:
        import webbrowser
        threading.Thread(target=webbrowser.open, args=(url,), daemon=True).start()
    try:
        if window:
            from .window import run_window
            try:
                run_window(session.state, session.stop_event)
            except Exception as exc:
                print(f"ggl watch --window: {type(exc).__name__}: {exc}; the browser preview is at {url}",
                      file=sys.stderr, flush=True)
                while True:
                    time.sleep(0.5)
        else:
            while True:
                time.sleep(0.5)
    except KeyboardInterrupt:
        pass
    finally:
        session.stop()
    return 0
