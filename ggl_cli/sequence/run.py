"""Running a sequence: the frames of a :class:`~.plan.Plan` rendered and written, with progress,
``--resume``, ``--jobs`` and a clean stop on Ctrl-C or SIGTERM.

With one job the frames render in this process (one warm renderer) while a writer pipeline
(:mod:`.encode`) encodes and writes the previous ones; with N jobs they render in a
:class:`~.pool.FramePool`. Either way:

* a folder gets every frame atomically; ``--resume`` first skips the frames already complete;
* a video (MP4, WebM) or GIF gets the frames in order and appears only when complete;
* SIGINT (Ctrl-C) and SIGTERM stop the run: the frames written so far stay, queued ones are
  dropped, no temp file is left, a video is not written at all, and the run ends with
  :class:`Interrupted` (exit 130 for SIGINT, 143 for SIGTERM, one line naming what was kept).
  SIGTERM is seen as ``SystemExit(143)`` (``cli.common.exit_on_sigterm`` installs that).
"""

from __future__ import annotations

import signal
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import GglError
from .encode import FolderWriter, OrderedWriter, Sink
from .folder import complete_frames, sweep_temp_files
from .plan import Plan, frame_name
from .progress import Progress, choose_mode, seconds_text


class Interrupted(GglError):
    """The run was stopped by a signal; ``exit_code`` is 128 + the signal's number."""

    def __init__(self, message: str, exit_code: int):
        super().__init__(message)
        self.exit_code = exit_code


@dataclass
class Options:
    jobs: int = 1
    strict: bool = False
    use_cache: bool = True
    quiet: bool = False
    progress: str | None = None          # rich | plain | quiet; None: from the terminal and --quiet
    #: True: a signal ends in :class:`Interrupted`; False: the signal's exception is re-raised
    #: after the clean-up (a batch worker, which must stop too).
    interrupt_as_error: bool = True
    #: False: asset warnings are only collected in :attr:`Outcome.warnings` (a batch prints them).
    print_warnings: bool = True
    #: ``--aov``: extra outputs written beside each frame of a folder (``writers/aov.py``).
    aovs: tuple[str, ...] = ()
    #: Another frame pool (``--scheduler``: ``cluster.pool.ClusterFramePool``): called as
    #: ``pool(folder_plan_or_None, on_warnings)``, used whatever ``jobs`` is.
    pool: Callable | None = None


@dataclass
class Outcome:
    plan: Plan
    written: int = 0                     # frames written this run
    skipped: int = 0                     # frames already complete (--resume)
    seconds: float = 0.0
    render_seconds: float = 0.0          # one job: time in Renderer.render
    encode_seconds: float = 0.0          # summed over the writer threads
    first: object = None                 # one job: the first frame's RenderResult (for --stats)
    shot_stats: object = None            # one job, a scene with shots: composition.shots.ShotStats
    warnings: list[str] = field(default_factory=list)
    summary: str = ""


def _describe(plan: Plan, count: int) -> str:
    if plan.kind == "folder":
        frames = sorted(plan.frames)
        names = (f"{frame_name(frames[0], plan.digits)}" if count == 1 else
                 f"{frame_name(frames[0], plan.digits)} to {frame_name(frames[-1], plan.digits)}")
        return f"{count} frame{'s' if count != 1 else ''} to {plan.target}/ ({names})"
    secs = count / plan.fps
    codec = {"mp4": "H.264", "webm": "VP9", "gif": "GIF"}[plan.kind]
    return f"{plan.target} ({count} frames, {secs:.2f} s at {plan.fps:g} fps, {codec})"


class _Signals:
    """Ignore SIGINT and SIGTERM while cleaning up after the first one (restored after)."""

    def __enter__(self):
        self.saved = {}
        for s in (signal.SIGINT, signal.SIGTERM):
            try:
                self.saved[s] = signal.signal(s, signal.SIG_IGN)
            except ValueError:           # not the main thread: nothing to do
                pass
        return self

    def __exit__(self, *exc):
        for s, h in self.saved.items():
            signal.signal(s, h)


def run_sequence(parsed, plan: Plan, opts: Options, renderer=None) -> Outcome:
    """Render ``plan``'s frames of ``parsed`` (a :class:`~ggl_cli.schema.validate.ParsedScene`)
    and write them; ``renderer``: a warm renderer to use with one job (else one is made)."""
    out = parsed.scene.output
    width, height = out.width, out.height
    outcome = Outcome(plan)
    mode = opts.progress or choose_mode(opts.quiet)
    created = False
    todo = list(plan.frames)
    if plan.kind == "folder":
        if plan.create_folder and not plan.target.exists():
            plan.target.mkdir()
            created = True
        sweep_temp_files(plan.target)
        if plan.resume:
            done = complete_frames(plan, width, height, aovs=opts.aovs)
            todo = [f for f in todo if f not in done]
            outcome.skipped = len(plan.frames) - len(todo)
    else:
        parent = plan.target.parent if str(plan.target.parent) else Path(".")
        sweep_temp_files(parent, [plan.target.name])

    progress = Progress(len(todo), mode)
    if plan.resume and mode != "quiet":
        progress.say(f"resume: {outcome.skipped} of {len(plan.frames)} frames already complete in {plan.target}/"
                     + ("" if todo else "; nothing to render"))
    if not todo:
        outcome.summary = f"all {len(plan.frames)} frames complete in {plan.target}/"
        return outcome

    jobs = max(1, min(opts.jobs, len(todo)))
    warned: set[str] = set()

    def warn(lines: list[str]) -> None:
        for w in lines:
            if w not in warned:
                warned.add(w)
                outcome.warnings.append(w)
                if not opts.print_warnings:
                    continue
                if mode == "quiet":              # warnings are problems: printed even so
                    sys.stderr.write(f"warning: {w}\n")
                    sys.stderr.flush()
                else:
                    progress.say(f"warning: {w}")

    writer: FolderWriter | _CachedWriter | None = None
    pool = None
    own_renderer = None
    t0 = time.perf_counter()
    progress.start()
    try:
        if jobs == 1 and opts.pool is None:
            if renderer is None:
                from ..pipeline import Renderer
                renderer = own_renderer = Renderer(strict=opts.strict, use_cache=opts.use_cache)

            aov_data: dict[int, tuple] = {}       # --aov: a frame's arrays and id names, for its writer

            def render(frame: int) -> np.ndarray:
                t = time.perf_counter()
                result = renderer.render(parsed, frame=frame, aovs=opts.aovs)
                outcome.render_seconds += time.perf_counter() - t
                if outcome.first is None:
                    outcome.first = result
                if getattr(result, "shot", None) is not None:      # --stats per shot
                    if outcome.shot_stats is None:
                        from ..composition.shots import ShotStats
                        outcome.shot_stats = ShotStats()
                    outcome.shot_stats.add(result, frame)  # type: ignore[attr-defined]
                warn([w.format() for w in result.warnings])
                if opts.aovs:
                    aov_data[frame] = (result.aovs, dict(result.renderlist.aov_ids))
                return result.pixels

            if plan.kind == "folder":
                from ..pipeline import output_metadata
                meta = output_metadata(renderer, parsed.path)
                writer = folder_writer = FolderWriter(plan, meta, threads=2, on_written=progress.frame_done)
                for f in todo:
                    folder_writer.put(f, render(f), aov_data.pop(f, None))
                folder_writer.close()
            else:
                writer = ordered = _ordered_writer(plan, width, height, todo, render, None, progress)
                for f, px in _frames_in_order(todo, render, None, ordered.cache):
                    ordered.put(f, px)
                ordered.close()
        else:
            if opts.pool is not None:
                pool = opts.pool(plan if plan.kind == "folder" else None, warn)
            else:
                from .pool import FramePool
                pool = FramePool(jobs, str(parsed.path), opts.strict, opts.use_cache,
                                 folder=plan if plan.kind == "folder" else None, on_warnings=warn, aovs=opts.aovs)
            if plan.kind == "folder":
                pool.run_folder(todo, progress.frame_done)
            else:
                writer = ordered = _ordered_writer(plan, width, height, todo, None, pool, progress)
                for f, px in _frames_in_order(todo, None, pool, ordered.cache):
                    ordered.put(f, px)
                ordered.close()
            pool.close()
            pool = None
    except BaseException as exc:
        with _Signals():
            if writer is not None:
                writer.abort()
            if pool is not None:
                pool.terminate()
            if plan.kind == "folder":
                sweep_temp_files(plan.target)
                if created and not any(plan.target.iterdir()):
                    plan.target.rmdir()
            progress.stop()
            if own_renderer is not None:
                own_renderer.release()
        signame = ("SIGINT" if isinstance(exc, KeyboardInterrupt) else
                   "SIGTERM" if isinstance(exc, SystemExit) and exc.code == 128 + signal.SIGTERM else None)
        if signame is None or not opts.interrupt_as_error:
            raise
        code = 130 if signame == "SIGINT" else 143
        if plan.kind == "folder":
            kept = progress.done + outcome.skipped
            msg = (f"interrupted by {signame}: {kept} of {len(plan.frames)} frames complete in {plan.target}/ "
                   f"(--resume renders the rest)")
        else:
            msg = f"interrupted by {signame}: {plan.target} not written (no partial file is left)"
        raise Interrupted(msg, code) from None
    progress.stop()
    if own_renderer is not None:
        own_renderer.release()
    if plan.kind == "folder":
        sweep_temp_files(plan.target)
    outcome.seconds = time.perf_counter() - t0
    outcome.written = progress.done
    outcome.encode_seconds = writer.encode_seconds if writer is not None else 0.0
    rate = outcome.written / outcome.seconds if outcome.seconds > 0 else 0.0
    outcome.summary = (f"wrote {_describe(plan, outcome.written)} in {seconds_text(outcome.seconds)} "
                       f"({rate:.1f} fps" + (f", {jobs} jobs" if jobs > 1 else "") + ")"
                       + (f"; {outcome.skipped} were already complete" if outcome.skipped else ""))
    return outcome


class _CachedWriter:
    """An :class:`~.encode.OrderedWriter` and the frames rendered ahead for it (a GIF's
    palette sample), which the frame loop takes instead of rendering them again."""

    def __init__(self, inner: OrderedWriter, cache: dict[int, np.ndarray]):
        self.inner = inner
        self.cache = cache

    def put(self, frame: int, pixels: np.ndarray) -> None:
        self.inner.put(frame, pixels)

    def close(self):
        return self.inner.close()

    def abort(self) -> None:
        self.inner.abort()

    @property
    def encode_seconds(self) -> float:
        return self.inner.encode_seconds


def _ordered_writer(plan: Plan, width: int, height: int, todo: list[int], render, pool,
                    progress: Progress) -> _CachedWriter:
    cache: dict[int, np.ndarray] = {}
    sink: Sink
    if plan.kind == "gif":
        from .gif import GifSink, build_palette, gif_delays, sample_frames
        samples = sample_frames(todo)
        for f, px in _frames_in_order(samples, render, pool, {}):
            cache[f] = px
        sink = GifSink(plan.target, width, height, gif_delays(len(todo), plan.fps),
                       build_palette([cache[f] for f in samples]))
    else:
        from .video import VideoSink
        sink = VideoSink(plan.target, plan.kind, width, height, plan.fps, note=progress.say)
    return _CachedWriter(OrderedWriter(sink, depth=4, on_written=progress.frame_done), cache)


def _frames_in_order(frames: list[int], render: Callable[[int], np.ndarray] | None, pool,
                     cache: dict[int, np.ndarray]) -> Iterator[tuple[int, np.ndarray]]:
    """(frame, pixels) in the order of ``frames``: from ``cache`` (taken out) or rendered."""
    rest = [f for f in frames if f not in cache]
    source: Iterator[tuple[int, np.ndarray]]
    if pool is not None:
        source = pool.ordered(rest)
    else:
        assert render is not None
        source = ((f, render(f)) for f in rest)
    for f in frames:
        if f in cache:
            yield f, cache.pop(f)
        else:
            got, px = next(source)
            assert got == f
            yield f, px


__all__ = ["Interrupted", "Options", "Outcome", "run_sequence"]
