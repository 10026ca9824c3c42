"""The render thread: the only thread that touches OpenGL.

A GL context is bound to the thread that created it, so the :class:`~ggl_cli.pipeline.Renderer`
is created *inside* :meth:`RenderWorker.run` and lives as long as the thread: the GPU context,
uploaded meshes/textures and the asset library stay warm between renders, and the library's
``path@mtime:size`` keys mean only edited assets reload.

Requests are a de-duplicated ordered set of scene ids; a request that arrives while that
scene is rendering queues one more render, so the newest save always wins. Nothing a scene
does can stop the thread: :class:`~ggl_cli.errors.GglError` diagnostics (and, as a last line of
defence, any other exception) become the slot's error state and the last good frame stays.

Animated scenes: a save re-renders the frame the slot shows (its position, clamped to the
new clip), and :meth:`RenderWorker.render_frame` renders one frame a page asks for, from the
parsed scene of the newest good render (so frames share its time-independent work), and
waits for it. Saves go first; at most one frame job waits per scene, a newer ask replacing
it (the replaced asker gets 503), so a page that plays faster than frames render drops
frames instead of queueing work.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from ..errors import GglError
from ..io.scene_files import declared_files
from .state import WatchState, file_signature

if TYPE_CHECKING:
    from ..pipeline import RenderResult

LogFn = Callable[..., None]     # log(message, error=False)


class SceneRenderer(Protocol):
    """What the worker needs of its renderer (a :class:`~ggl_cli.pipeline.Renderer` or a stand-in);
    a ``release()`` method, when it has one, is called as the thread ends. Still scenes are
    rendered as ``render(path)``, so a stand-in for them needs no ``frame``; ``frame`` (and a
    parsed scene for ``scene``) only come with animated scenes, whose result's ``.scene`` says so."""

    def render(self, scene: Any, frame: int = 0) -> RenderResult: ...


#: How long an HTTP request waits for the frame it asked for.
FRAME_WAIT_S = 60.0


@dataclass
class FrameReply:
    """The answer to one frame request: ``status`` 200 (``png`` of frame ``frame`` of scene
    version ``version``), 404 (no such scene, no good render yet, or a frame outside the
    clip), 409 (that frame did not render: ``message`` holds the diagnostics), 500 (an
    internal error) or 503 (replaced by a newer request, timed out, or stopping)."""

    status: int
    png: bytes | None = None
    version: int = 0
    frame: int = 0
    seconds: float = 0.0
    message: str = ""


@dataclass(eq=False)
class _FrameJob:
    scene_id: int
    frame: int
    done: threading.Event = field(default_factory=threading.Event)
    reply: FrameReply | None = None

    def finish(self, reply: FrameReply) -> None:
        if self.reply is None:
            self.reply = reply
            self.done.set()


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
        self._frame_jobs: dict[int, _FrameJob] = {}   # scene id -> the one waiting frame job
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
            return not self._pending and not self._frame_jobs and not self._busy

    def wait_idle(self, timeout: float = 30.0) -> bool:
        with self._cond:
            return self._cond.wait_for(lambda: not self._pending and not self._frame_jobs and not self._busy,
                                       timeout=timeout)

    def stop(self, timeout: float = 10.0) -> None:
        with self._cond:
            self._stopping = True
            jobs = list(self._frame_jobs.values())
            self._frame_jobs.clear()
            self._cond.notify_all()
        for job in jobs:
            job.finish(FrameReply(503, message="stopping"))
        if self.is_alive() and threading.current_thread() is not self:
            self.join(timeout)

    # -- frames of animated scenes (called from HTTP threads) --------------------------
    def render_frame(self, scene_id: int, frame: int, timeout: float = FRAME_WAIT_S) -> FrameReply:
        """Frame ``frame`` of the scene's newest good version: from memory when at hand, else
        rendered on this thread (waiting up to ``timeout``). See :class:`FrameReply`."""
        src = self.state.frame_source(scene_id)
        if src is None:
            return FrameReply(404, message="no image yet")
        _version, _parsed, frames = src
        if not 0 <= frame < (frames or 1):
            return FrameReply(404, message=f"frame {frame} is outside the clip (0..{(frames or 1) - 1})")
        hit = self.state.image(scene_id, frame)
        if hit is not None:
            self.state.set_position(scene_id, hit[1], hit[2])
            return FrameReply(200, png=hit[0], version=hit[1], frame=hit[2])
        with self._cond:
            if self._stopping:
                return FrameReply(503, message="stopping")
            job = self._frame_jobs.get(scene_id)
            replaced = None
            if job is None or job.frame != frame:
                replaced = job
                job = _FrameJob(scene_id, frame)
                self._frame_jobs[scene_id] = job
                self._cond.notify_all()
        if replaced is not None:
            replaced.finish(FrameReply(503, message=f"replaced by a request for frame {frame}"))
        if not job.done.wait(timeout):
            return FrameReply(503, message="timed out")
        assert job.reply is not None              # set together with done
        return job.reply

    def _run_frame_job(self, job: _FrameJob) -> FrameReply:
        from ..writers.image import encode_png
        src = self.state.frame_source(job.scene_id)
        if src is None:
            return FrameReply(404, message="no image yet")
        version, parsed, frames = src
        if not 0 <= job.frame < (frames or 1):
            return FrameReply(404, message=f"frame {job.frame} is outside the clip (0..{(frames or 1) - 1})")
        hit = self.state.image(job.scene_id, job.frame)
        if hit is not None:
            self.state.set_position(job.scene_id, hit[1], hit[2])
            return FrameReply(200, png=hit[0], version=hit[1], frame=hit[2])
        if parsed is None:
            return FrameReply(404, message="no parsed scene to render frames from")
        try:
            assert self.renderer is not None
            result = self.renderer.render(parsed, frame=job.frame)
            t0 = time.perf_counter()
            png = encode_png(result.pixels)
            enc = time.perf_counter() - t0
        except GglError as exc:
            lines = [d.format() for d in exc.diagnostics] or [str(exc)]
            return FrameReply(409, message=f"frame {job.frame}:\n" + "\n".join(lines))
        except Exception as exc:
            return FrameReply(500, message=f"frame {job.frame}: internal error: {type(exc).__name__}: {exc}")
        self.state.set_frame_image(job.scene_id, version, job.frame, png, result.pixels, result.seconds, enc)
        return FrameReply(200, png=png, version=version, frame=job.frame, seconds=result.seconds)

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
                    self._cond.wait_for(lambda: self._pending or self._frame_jobs or self._stopping)
                    if self._stopping:
                        return
                    job = None
                    if self._pending:                 # saves before frames
                        scene_id = next(iter(self._pending))
                        del self._pending[scene_id]
                    else:
                        scene_id = next(iter(self._frame_jobs))
                        job = self._frame_jobs.pop(scene_id)
                    self._busy = True
                if job is not None:
                    try:
                        reply = self._run_frame_job(job)
                    except Exception as exc:           # never leave an asker waiting
                        reply = FrameReply(500, message=f"internal error: {type(exc).__name__}: {exc}")
                    finally:
                        with self._cond:
                            self._busy = False
                            self._cond.notify_all()
                    job.finish(reply)
                    continue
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
        frame, frames, fps, parsed = slot.position, None, None, None
        try:
            assert self.renderer is not None      # made by run() before the first request
            # an animated scene re-renders the frame it shows (a still: plain render(path))
            result = (self.renderer.render(path) if frame == 0
                      else self.renderer.render(path, frame=frame))
            parsed = getattr(result, "scene", None)
            from ..sequence.plan import clip_of
            sc = getattr(parsed, "scene", None)
            animated = getattr(sc, "animation", None) is not None or getattr(sc, "shots", None)
            clip = clip_of(sc) if sc is not None and animated else None          # a scene with shots too
            if clip is not None:
                frames, fps = int(clip.frames), float(clip.fps)
            if frame >= (frames or 1):            # the clip got shorter, or is a still now
                frame = (frames or 1) - 1
                result = self.renderer.render(parsed if parsed is not None else path,
                                              frame=frame)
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
                                 assets, _signature({path} | assets, seen), frame=frame,
                                 frames=frames, fps=fps, parsed=parsed if frames is not None else None)
        at = f", animation frame {frame} of 0..{frames - 1}" if frames is not None else ""
        self.log(f"{slot.name}: {s.width}x{s.height} in {result.seconds * 1000:.1f} ms "
                 f"(frame {s.version}{at})")
        for w in warnings:
            self.log(f"  warning: {w}", error=True)


def _signature(files: set[Path], seen: dict[Path, tuple]) -> tuple:
    return tuple(seen.get(p) or file_signature(p) for p in sorted(files))
