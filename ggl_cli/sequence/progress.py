"""Progress of a sequence on stderr.

* ``rich``: a progress bar (frames done/total, frames per second, time left) when stderr is a
  terminal, ``CI`` is not set and ``TERM`` is not ``dumb``.
* ``plain``: otherwise, one line every tenth of the frames (at least every frame for short
  clips, and at least every 15 seconds): ``frames 24/48 (9.8 fps, 2.4 s left)``.
* ``quiet`` (``--quiet``): nothing; errors are printed by the caller as ever.

:meth:`Progress.advance` may be called from writer threads (it takes a lock).
"""

from __future__ import annotations

import math
import os
import sys
import threading
import time
from typing import Any, TextIO

PLAIN_EVERY_SECONDS = 15.0


def choose_mode(quiet: bool, stream: TextIO | None = None) -> str:
    if quiet:
        return "quiet"
    stream = stream or sys.stderr
    tty = hasattr(stream, "isatty") and stream.isatty()
    if tty and not os.environ.get("CI") and os.environ.get("TERM", "") != "dumb":
        return "rich"
    return "plain"


def seconds_text(s: float) -> str:
    if s < 60:
        return f"{s:.1f} s"
    m, sec = divmod(round(s), 60)
    if m < 60:
        return f"{m} min {sec:02d} s"
    h, m = divmod(m, 60)
    return f"{h} h {m:02d} min"


class Progress:
    """Frames written out of ``total`` this run."""

    def __init__(self, total: int, mode: str = "plain", stream: TextIO | None = None, label: str = "frames"):
        self.total = total
        self.mode = mode
        self.stream = stream or sys.stderr
        self.label = label
        self.done = 0
        self.t0 = time.perf_counter()
        self._lock = threading.Lock()
        self._every = max(1, math.ceil(total / 10))
        self._last_line = self.t0
        self._rich: Any = None
        self._task: Any = None

    def start(self) -> Progress:
        self.t0 = self._last_line = time.perf_counter()
        if self.mode == "rich" and self.total > 0:
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeRemainingColumn
            from rich.progress import Progress as RichProgress
            bar = RichProgress(
                TextColumn(f"[bold]{self.label}"), BarColumn(), MofNCompleteColumn(),
                TextColumn("{task.fields[rate]}"), TimeRemainingColumn(), TextColumn("left"),
                console=Console(file=self.stream, stderr=self.stream is sys.stderr),
                transient=True, refresh_per_second=8)
            bar.start()
            self._task = bar.add_task(self.label, total=self.total, rate="")
            self._rich = bar
        return self

    @property
    def elapsed(self) -> float:
        return time.perf_counter() - self.t0

    def rate(self) -> float:
        e = self.elapsed
        return self.done / e if e > 0 else 0.0

    def line(self) -> str:
        r = self.rate()
        left = (self.total - self.done) / r if r > 0 else float("nan")
        left_text = seconds_text(left) if math.isfinite(left) else "?"
        return f"{self.label} {self.done}/{self.total} ({r:.1f} fps, {left_text} left)"

    def advance(self, n: int = 1) -> None:
        with self._lock:
            self.done += n
            if self.mode == "rich" and self._rich is not None:
                self._rich.update(self._task, completed=self.done, rate=f"{self.rate():.1f} fps")
            elif self.mode == "plain":
                now = time.perf_counter()
                if (self.done % self._every == 0 or self.done == self.total
                        or now - self._last_line >= PLAIN_EVERY_SECONDS):
                    self._last_line = now
                    self.stream.write(self.line() + "\n")
                    self.stream.flush()

    def frame_done(self, frame: int) -> None:
        """A writer's ``on_written`` callback: one more frame."""
        self.advance(1)

    def stop(self) -> None:
        with self._lock:
            if self._rich is not None:
                self._rich.stop()
                self._rich = None

    def say(self, text: str) -> None:
        """A line of its own (not in quiet mode), above a rich bar."""
        if self.mode == "quiet":
            return
        with self._lock:
            if self._rich is not None:
                self._rich.console.print(text, markup=False, highlight=False)
            else:
                self.stream.write(text + "\n")
                self.stream.flush()


__all__ = ["Progress", "choose_mode", "seconds_text"]
