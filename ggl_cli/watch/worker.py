"""The render thread: the only thread that touches OpenGL.

A GL context is bound to the thread that created it, so the :class:`~ggl_cli.pipeline.Renderer`
is created *inside* :meth:`RenderWorker.run` and lives as long as the thread: the GPU context,
uploaded meshes/textures and the asset library stay warm between renders, and the library's
``path@mtime:size`` keys mean only edited assets reload.

Requests are a de-duplicated ordered set of scene ids; a request that arrives while that
scene is rendering queues one more render, so the newest save always wins. Nothing a scene
does can stop the thread: :class:`~ggl_cli.errors.GglError` diagnostics (and, as a last line of
defence, any other exception) become the slot's error state and the last good frame stays.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

from ..errors import GglError
from ..io.scene_files import declared_files
from .state import WatchState, file_signature

if TYPE_CHECKING:
    from ..pipeline import RenderResult

LogFn = Callable[..., None]     # log(message, error=False)


class SceneRenderer(Protocol):
    """What the worker needs of its renderer (a :class:`~ggl_cli.pipeline.Renderer` or a stand-in);
    a ``release()`` method, when it has one, is called as the thread ends."""

    def render(self, scene: Path) -> RenderResult: ...


def referenced_files(scene_path: Path) -> set[Path]:
    """Best effort, for a scene that failed: the files it *names* (meshes, textures, and the
    MTL beside each OBJ), so that creating a missing asset re-renders. Never raises."""
    from ..io.yamlmarks import load_yaml_best_effort
    data = load_yaml_best_effort(scene_path)     # the loader's limits: an alias bomb gives None
    if not isinstance(data, dict):
        return set()
    out: set[Path] = set()
    for f in declared_files(data, scene_path.parent):
        out.add(f.path)
        if f.kind == "mesh":
            out.add(f.path.with_suffix(".mtl"))
    return {Path(_abs(p)) for p in out}


def _abs(p: Path) -> str:
    return os.path.abspath(p)


def _diagnostic_files(exc: GglError) -> set[Path]:
    files: set[Path] = set()
    for d in exc.diagnostics:
        if not d.file or d.file == "ggl":
            continue
        p = Path(d.file)
        if p.is_absolute() or p.parent.exists():
            files.add(Path(_abs(p)))
    return files


class RenderWorker(threading.Thread):
    """Owns the Renderer; renders requested scenes one after another."""

    def __init__(self, state: WatchState, renderer_factory: Callable[[], SceneRenderer] | None = None,
                 log: LogFn | None = None, on_result: Callable[[int], None] | None = None):
        super().__init__(name="ggl-watch-render", daemon=True)
        self.state = state
        self.renderer_factory = renderer_factory
        self.log = log or (lambda *a, **k: None)
        self.on_result = on_result or (lambda scene_id: None)
        self._pending: dict[int, None] = {}       # ordered set
        self._cond = threading.Condition()
        self._stopping = False
        self._busy = False
        self.renderer: SceneRenderer | None = None

    # -- requests ---------------------------------------------------------------------
    def request(self, scene_ids) -> None:
        with self._cond:
            for i in scene_ids:
                self._pending[int(i)] = None
            self._cond.notify_all()

    def pending(self) -> set[int]:
        with self._cond:
            return set(self._pending)

    def idle(self) -> bool:
        with self._cond:
            return not self._pending and not self._busy

    def wait_idle(self, timeout: float = 30.0) -> bool:
        with self._cond:
            return self._cond.wait_for(lambda: not self._pending and not self._busy, timeout=timeout)

    def stop(self, timeout: float = 10.0) -> None:
        with self._cond:
            self._stopping = True
            self._cond.notify_all()
        if self.is_alive() and threading.current_thread() is not self:
            self.join(timeout)

    # -- the thread -------------------------------------------------------------------
    def run(self) -> None:
        if self.renderer_factory is None:
            from ..pipeline import Renderer
            self.renderer = Renderer()
        else:
            self.renderer = self.renderer_factory()
        try:
            while True:
                with self._cond:
                    self._cond.wait_for(lambda: self._pending or self._stopping)
                    if self._stopping:
                        return
                    scene_id = next(iter(self._pending))
                    del self._pending[scene_id]
                    self._busy = True
                try:
                    self.render_one(scene_id)
                finally:
                    with self._cond:
                        self._busy = False
                        self._cond.notify_all()
                try:
                    self.on_result(scene_id)
                except Exception as exc:
                    self.log(f"ggl watch: internal error after render: {exc}", error=True)
        finally:
            release = getattr(self.renderer, "release", None)
            if release is not None:
                try:
                    release()
                except Exception:
                    pass

    def render_one(self, scene_id: int) -> None:
        from ..writers.image import encode_png
        slot = self.state.slot(scene_id)
        if slot is None:
            return
        self.state.mark_rendering(scene_id)
        path = slot.path
        # file versions as they were *before* reading them: a save during the render then
        # shows up as a difference in the watcher's periodic check
        seen = {p: file_signature(p) for p in slot.files}
        try:
            assert self.renderer is not None      # made by run() before the first request
            result = self.renderer.render(path)
            t0 = time.perf_counter()
            png = encode_png(result.pixels)
            enc = time.perf_counter() - t0
        except GglError as exc:
            lines = [d.format() for d in exc.diagnostics] or [str(exc)]
            extra = referenced_files(path) | _diagnostic_files(exc) | slot.asset_files
            files = {path} | extra
            self.state.set_error(scene_id, lines, extra, _signature(files, seen))
            self.log(f"{slot.name}: error (keeping the last good image):\n"
                     + "\n".join("  " + ln for ln in lines), error=True)
            return
        except Exception as exc:
            msg = f"{path}: internal error: {type(exc).__name__}: {exc}"
            extra = referenced_files(path) | slot.asset_files
            self.state.set_error(scene_id, [msg], extra, _signature({path} | extra, seen))
            self.log(f"{slot.name}: error (keeping the last good image):\n  {msg}", error=True)
            return
        assets = {Path(_abs(p)) for p in result.asset_files}
        warnings = [d.format() for d in result.warnings]
        s = self.state.set_frame(scene_id, png, result.pixels, result.seconds, enc, warnings,
                                 assets, _signature({path} | assets, seen))
        self.log(f"{slot.name}: {s.width}x{s.height} in {result.seconds * 1000:.1f} ms "
                 f"(frame {s.version})")
        for w in warnings:
            self.log(f"  warning: {w}", error=True)


def _signature(files: set[Path], seen: dict[Path, tuple]) -> tuple:
    return tuple(seen.get(p) or file_signature(p) for p in sorted(files))
