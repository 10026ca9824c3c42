"""The encoder pipeline: rendering (the caller's thread), encoding and writing overlap.

* :class:`FolderWriter`: PNG frames encoded and written in a small thread pool (zlib and
  Pillow's encoder release the GIL, so the pool encodes while the next frame renders), at most
  ``depth`` frames in flight (a bounded queue: memory stays at a few frames).
* :class:`OrderedWriter`: one thread feeding a :class:`Sink` (a video: ffmpeg's pipe, or the
  GIF encoder) from a bounded queue, strictly in the order the frames were put.

Both report each written frame through ``on_written`` (from their threads) and re-raise the
first error of a writer thread in the caller's thread, on the next ``put`` or at ``close``.
``abort`` stops them: queued frames are dropped, a frame being written finishes (atomically)
or, for a sink, the sink is aborted first so a blocked write ends.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable, Mapping
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import Protocol

import numpy as np

from .folder import write_frame
from .plan import Plan

OnWritten = Callable[[int], None]


def _noop(frame: int) -> None:
    pass


class FolderWriter:
    """Frames to ``plan``'s folder as PNG, ``threads`` encoders, ``depth`` frames in flight."""

    def __init__(self, plan: Plan, metadata: Mapping[str, str], threads: int = 2, depth: int | None = None,
                 on_written: OnWritten = _noop):
        self.plan = plan
        self.metadata = dict(metadata)
        self.on_written = on_written
        self._pool = ThreadPoolExecutor(max_workers=max(1, threads), thread_name_prefix="ggl-png")
        self._slots = threading.BoundedSemaphore(depth or 2 * max(1, threads))
        self._error: BaseException | None = None
        self._futures: set[Future] = set()
        self._lock = threading.Lock()
        self.encode_seconds = 0.0            # summed over the threads

    def _job(self, frame: int, pixels: np.ndarray, aov: tuple | None = None) -> None:
        try:
            t0 = time.perf_counter()
            write_frame(self.plan.frame_path(frame), pixels, self.metadata, frame, aov)
            with self._lock:
                self.encode_seconds += time.perf_counter() - t0
            self.on_written(frame)
        except BaseException as exc:
            with self._lock:
                if self._error is None:
                    self._error = exc
        finally:
            self._slots.release()

    def _raise(self) -> None:
        if self._error is not None:
            raise self._error

    def put(self, frame: int, pixels: np.ndarray, aov: tuple | None = None) -> None:
        """Queue a frame; ``aov``: its ``--aov`` arrays and id names (``writers.aov.aov_files``'
        arguments), written beside it."""
        self._raise()
        self._slots.acquire()
        fut = self._pool.submit(self._job, frame, pixels, aov)
        self._futures.add(fut)
        fut.add_done_callback(self._futures.discard)

    def close(self) -> None:
        self._pool.shutdown(wait=True)
        self._raise()

    def abort(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


class Sink(Protocol):
    """A whole-clip output written frame by frame, in order."""

    target: Path

    def write(self, frame: int, pixels: np.ndarray) -> None: ...

    def finish(self) -> Path: ...

    def abort(self) -> None: ...


_STOP = object()


class OrderedWriter:
    """Feeds ``sink`` from a bounded queue in one thread, in the order of :meth:`put`."""

    def __init__(self, sink: Sink, depth: int = 4, on_written: OnWritten = _noop):
        self.sink = sink
        self.on_written = on_written
        self._queue: queue.Queue = queue.Queue(maxsize=max(1, depth))
        self._error: BaseException | None = None
        self._stop = threading.Event()
        self.encode_seconds = 0.0
        self._thread = threading.Thread(target=self._run, name="ggl-encoder", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while True:
            item = self._queue.get()
            if item is _STOP or self._stop.is_set():
                return
            frame, pixels = item
            try:
                t0 = time.perf_counter()
                self.sink.write(frame, pixels)
                self.encode_seconds += time.perf_counter() - t0
                self.on_written(frame)
            except BaseException as exc:
                self._error = exc
                self._stop.set()
                return

    def _raise(self) -> None:
        if self._error is not None:
            raise self._error

    def put(self, frame: int, pixels: np.ndarray) -> None:
        while True:
            self._raise()
            try:
                self._queue.put((frame, pixels), timeout=0.25)
                return
            except queue.Full:
                continue

    def close(self) -> Path:
        """Wait for every queued frame, then finish the sink (its file appears only now)."""
        while self._thread.is_alive():
            try:
                self._queue.put(_STOP, timeout=0.25)
                break
            except queue.Full:
                self._raise()
        self._thread.join()
        self._raise()
        return self.sink.finish()

    def abort(self) -> None:
        self._stop.set()
        self.sink.abort()                  # ends a write blocked on the sink (a pipe to ffmpeg)
        while True:                        # drop queued frames, wake the thread
            try:
                self._queue.get_nowait()
            except queue.Empty:
                break
        try:
            self._queue.put_nowait(_STOP)
        except queue.Full:
            pass
        self._thread.join(timeout=10)
        self.sink.abort()                  # idempotent: removes what the thread may have added


__all__ = ["FolderWriter", "OrderedWriter", "Sink"]
