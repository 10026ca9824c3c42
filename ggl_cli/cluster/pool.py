"""The frames of a sequence on a Dask cluster, behind :class:`ggl_cli.sequence.pool.FramePool`'s
interface (``run_folder``, ``ordered``, ``close``, ``terminate``), so
:func:`ggl_cli.sequence.run.run_sequence` keeps ``--resume``, ``--frames``, progress, the
writers and the clean stop on Ctrl-C or SIGTERM exactly as for ``--jobs N``.

Each frame is one task (:func:`.worker.render_task`) returning the frame's PNG bytes, exactly
the bytes a local run writes (:func:`ggl_cli.sequence.folder.encode_frame`): for a folder this
process writes them atomically as they arrive (with any ``--aov`` files beside, first); for a
video or GIF it decodes them to pixels and feeds the encoder in frame order, with at most
:data:`WINDOW_PER_WORKER` frames per worker handed out ahead of the next one to encode.
"""

from __future__ import annotations

import io
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from typing import Any

import numpy as np

from ..errors import Diagnostic, GglError, RenderFailure
from ..sequence.plan import Plan
from .client import Session, Task

#: Frames in flight beyond the next one the encoder needs, per worker (videos and GIFs).
WINDOW_PER_WORKER = 2


def raise_failure(got: dict[str, Any], frame: int) -> None:
    """A failed task's error, as a local run raises it (same text, same exit code)."""
    if got.get("killed"):
        raise RenderFailure(f"the Dask workers rendering frame {frame} died each time ({got.get('internal')}); "
                            f"the GL driver may have crashed there: try ggl doctor on the worker machines")
    if got.get("internal"):
        err = GglError([Diagnostic("ggl", message=f"internal error in a frame worker: {got['internal']}")])
        err.exit_code = 3
        raise err
    err = GglError(list(got["diagnostics"]))
    err.exit_code = int(got["code"])
    raise err


def decode_png(data: bytes) -> np.ndarray:
    from PIL import Image
    with Image.open(io.BytesIO(data)) as im:
        im.load()
        return np.array(im.convert("RGB") if im.mode != "RGB" else im)


class ClusterFramePool:
    """Frames of one scene (a :class:`~.worker.TaskSpec`) on ``session``'s cluster; ``folder``:
    the plan whose folder receives the frames (None for a video or GIF)."""

    def __init__(self, session: Session, spec, folder: Plan | None = None,
                 on_warnings: Callable[[list[str]], None] | None = None):
        self.session = session
        self.spec = spec
        self.folder = folder
        self.on_warnings = on_warnings
        self._live: dict[Any, Task] = {}          # future key -> task, not taken yet

    def _task(self, frame: int) -> Task:
        t = Task(self.session, self.spec, frame)
        self._live[t.future.key] = t
        return t

    def _take(self, t: Task) -> dict[str, Any] | None:
        self._live.pop(t.future.key, None)
        got = t.take()
        if got is None:                            # resubmitted (its files were lost)
            self._live[t.future.key] = t
            return None
        t.release()
        if not got["ok"]:
            raise_failure(got, t.frame)
        if got.get("warnings") and self.on_warnings is not None:
            self.on_warnings(list(got["warnings"]))
        return got

    def run_folder(self, frames: Iterable[int], on_done: Callable[[int], None]) -> None:
        """Render every frame and write it into the folder as it comes back; ``on_done`` per frame."""
        from distributed import as_completed

        from ..writers.aov import write_with_aovs
        assert self.folder is not None
        tasks = [self._task(f) for f in frames]
        if not tasks:
            return
        by_key = {t.future.key: t for t in tasks}
        done = as_completed([t.future for t in tasks], loop=self.session.client.loop)
        for fut in done:
            t = by_key.pop(fut.key)
            got = self._take(t)
            if got is None:
                by_key[t.future.key] = t
                done.add(t.future)
                continue
            write_with_aovs(self.folder.frame_path(t.frame), got["data"], got.get("aov") or {})
            on_done(t.frame)

    def ordered(self, frames: list[int]) -> Iterator[tuple[int, np.ndarray]]:
        """Render ``frames`` and yield (frame, pixels) in their order, a window ahead."""
        window = WINDOW_PER_WORKER * max(1, self.session.workers()) + 1
        queue: deque[Task] = deque()
        rest = iter(frames)
        for f in rest:
            queue.append(self._task(f))
            if len(queue) >= window:
                break
        while queue:
            t = queue.popleft()
            got = None
            while got is None:
                got = self._take(t)
            for f in rest:
                queue.append(self._task(f))
                break
            yield t.frame, decode_png(got["data"])

    def close(self) -> None:
        self.terminate()

    def terminate(self) -> None:
        """Cancel every frame not taken yet."""
        live = [t.future for t in self._live.values()]
        self._live.clear()
        self.session.cancel(live)


__all__ = ["WINDOW_PER_WORKER", "ClusterFramePool", "decode_png", "raise_failure"]
