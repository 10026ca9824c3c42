"""``--jobs N`` for a sequence: frames rendered in N *spawned* worker processes (never forked:
a GL context must not cross a fork), each with its own :class:`~ggl_cli.pipeline.Renderer`,
parsing the scene file itself. A frame's pixels are a pure function of the scene and the frame
number, so the bytes equal ``--jobs 1`` whatever worker renders which frame.

Frames are handed out one at a time from a shared queue (a slow frame does not hold up a
fixed share). For a folder the workers write their frames themselves (each with its own PNG
threads) and report them; for a video or GIF they send the pixels back and the parent feeds
the encoder in frame order, with at most a small window of frames handed out ahead of the
next one to encode (memory stays at a few frames). Each worker's llvmpipe gets its share of
the cores (``LP_NUM_THREADS`` = cores // N unless set), as for batches.

Workers ignore SIGINT (a Ctrl-C in the terminal reaches the whole process group: the parent
alone decides) and turn SIGTERM into a clean exit (their temp files removed); a worker whose
parent has died stops after its current frame. A worker that dies (a GL driver crash) stops the
run with exit 3; the frames already written stay (``--resume`` continues).
"""

from __future__ import annotations

import os
import queue
import signal
from collections.abc import Callable, Iterable, Iterator
from dataclasses import replace
from typing import Any

import numpy as np

from ..errors import Diagnostic, GglError, RenderFailure
from .plan import Plan

#: Frames handed out beyond the next one the encoder needs, per worker.
WINDOW_PER_JOB = 2


def _sigterm_exit(signum, frame):
    raise SystemExit(128 + signum)


def _fatal(exc: BaseException) -> tuple[int, list[Diagnostic]]:
    if isinstance(exc, GglError):
        return exc.exit_code, list(exc.diagnostics)
    return 3, [Diagnostic("ggl", message=f"internal error in a frame worker: {type(exc).__name__}: {exc}")]


def _worker_main(scene_path: str, strict: bool, use_cache: bool, lp_threads: int, folder: Plan | None,
                 tasks, results, parent_pid: int, aovs: tuple[str, ...] = ()) -> None:
    """A worker: render the frames taken from ``tasks``; report on ``results``. ``aovs``
    (folders only): the ``--aov`` files it writes beside each frame."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _sigterm_exit)
    if lp_threads > 0:
        os.environ.setdefault("LP_NUM_THREADS", str(lp_threads))
    pid = os.getpid()
    renderer = None
    writer = None
    current = None
    try:
        from ..pipeline import Renderer, load_scene, output_metadata
        parsed = load_scene(scene_path)
        renderer = Renderer(strict=strict, use_cache=use_cache)
        if folder is not None:
            from .encode import FolderWriter
            meta = output_metadata(renderer, parsed.path)
            writer = FolderWriter(folder, meta, threads=2, on_written=lambda f: results.put(("done", pid, f)))
        warned = False
        while True:
            try:
                current = tasks.get(timeout=1.0)
            except queue.Empty:
                if os.getppid() != parent_pid:       # orphaned: the parent was killed
                    return
                continue
            if current is None:
                break
            if os.getppid() != parent_pid:           # orphaned: stop at once, not after the queue
                return
            result = renderer.render(parsed, frame=current, aovs=aovs)
            if not warned:
                results.put(("warnings", pid, [w.format() for w in result.warnings]))
                warned = True
            if writer is not None:
                writer.put(current, result.pixels, (result.aovs, dict(result.renderlist.aov_ids)) if aovs else None)
            else:
                results.put(("pixels", pid, (current, result.pixels)))
        if writer is not None:
            writer.close()
            writer = None
        results.put(("exit", pid, None))
    except SystemExit:
        results.cancel_join_thread()         # terminated: do not wait to flush frames nobody reads
        raise
    except BaseException as exc:
        results.put(("fatal", pid, (current, *_fatal(exc))))
    finally:
        if writer is not None:
            writer.abort()
        if renderer is not None:
            renderer.release()


class FramePool:
    """N spawned frame workers for one scene file (see the module's docstring)."""

    def __init__(self, jobs: int, scene_path: str, strict: bool, use_cache: bool, folder: Plan | None = None,
                 on_warnings: Callable[[list[str]], None] | None = None, aovs: tuple[str, ...] = ()):
        import multiprocessing as mp
        ctx = mp.get_context("spawn")
        self.jobs = jobs
        self.tasks = ctx.Queue()
        self.results = ctx.Queue()
        self.tasks.cancel_join_thread()        # never block this process's exit on the task pipe
        self.on_warnings = on_warnings
        self._warned: set[str] = set()
        lp_threads = max(1, (os.cpu_count() or 1) // jobs)
        folder_plan = replace(folder, frames=()) if folder is not None else None
        args = (str(scene_path), strict, use_cache, lp_threads, folder_plan, self.tasks, self.results, os.getpid(),
                tuple(aovs))
        self.procs = [ctx.Process(target=_worker_main, args=args, daemon=True, name=f"ggl-frames-{i}")
                      for i in range(jobs)]
        old = signal.signal(signal.SIGINT, signal.SIG_IGN)   # children start with SIGINT ignored
        try:
            for p in self.procs:
                p.start()
        finally:
            signal.signal(signal.SIGINT, old)

    def submit(self, frame: int) -> None:
        self.tasks.put(frame)

    def _check_alive(self) -> None:
        for p in self.procs:
            code = p.exitcode
            if code is not None and code != 0:
                how = f"signal {-code}" if code < 0 else f"exit code {code}"
                raise RenderFailure(f"a frame worker process died ({how}); the GL driver may have crashed: "
                                    f"try ggl doctor, or --jobs 1")
        if all(p.exitcode is not None for p in self.procs):
            raise RenderFailure("every frame worker process stopped before the frames were done")

    def get(self) -> tuple[str, int, Any]:
        """The next message from a worker: ('done', pid, frame) or ('pixels', pid, (frame, pixels));
        a worker's error is raised here, as is a worker's death."""
        while True:
            try:
                kind, pid, payload = self.results.get(timeout=0.5)
            except queue.Empty:
                self._check_alive()
                continue
            if kind == "warnings":
                new = [w for w in payload if w not in self._warned]
                self._warned.update(new)
                if new and self.on_warnings is not None:
                    self.on_warnings(new)
                continue
            if kind == "exit":
                continue
            if kind == "fatal":
                _frame, code, diags = payload
                err = GglError(diags)
                err.exit_code = code
                raise err
            return kind, pid, payload

    def run_folder(self, frames: Iterable[int], on_done: Callable[[int], None]) -> None:
        """Render and write every frame (the workers write them); ``on_done`` per frame written."""
        todo = list(frames)
        for f in todo:
            self.submit(f)
        left = set(todo)
        while left:
            kind, _pid, payload = self.get()
            if kind == "done" and payload in left:
                left.discard(payload)
                on_done(payload)

    def ordered(self, frames: list[int]) -> Iterator[tuple[int, np.ndarray]]:
        """Render ``frames`` and yield (frame, pixels) in their order, a window ahead."""
        window = WINDOW_PER_JOB * self.jobs + 1
        pending: dict[int, np.ndarray] = {}
        submitted = 0
        while submitted < min(window, len(frames)):
            self.submit(frames[submitted])
            submitted += 1
        for want in frames:
            while want not in pending:
                kind, _pid, payload = self.get()
                if kind == "pixels":
                    pending[payload[0]] = payload[1]
            px = pending.pop(want)
            if submitted < len(frames):
                self.submit(frames[submitted])
                submitted += 1
            yield want, px

    def close(self, timeout: float = 30.0) -> None:
        """Let the workers finish and exit (after the work is done)."""
        for _ in self.procs:
            self.tasks.put(None)
        for p in self.procs:
            p.join(timeout)
        self.terminate()

    def terminate(self) -> None:
        """Stop every worker now: SIGTERM (they unwind, removing temp files), then SIGKILL."""
        for p in self.procs:
            if p.is_alive():
                p.terminate()
        for p in self.procs:
            p.join(3.0)
            if p.is_alive():
                p.kill()
                p.join(3.0)
        for q in (self.tasks, self.results):
            q.close()


__all__ = ["FramePool"]
