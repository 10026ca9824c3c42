"""Batch rendering (``ggl render a.yaml b.yaml --out-dir DIR --jobs N``): scenes to DIR/<stem>.png,
an animated scene to the folder DIR/<stem>/ of its frames (rendered whole by one worker).

With ``--jobs 1`` the scenes render in this process with one warm renderer. With N > 1 they
render in N *spawned* worker processes (never forked: a GL context must not be shared across
a fork), each with its own warm renderer and GL context, handed one scene at a time so
a slow scene does not hold up a whole share. Each worker's llvmpipe gets its share of the
cores (``LP_NUM_THREADS`` = cores // N unless set). Outputs are byte-identical whatever N is (the
same renderer, metadata and encoder in every process).

A failing scene does not stop the others; a worker that crashes (a GL driver fault) only
costs the scenes it was rendering, which are retried once each in a fresh process. A
summary is printed at the end; exit 0 when every scene rendered, 2 when any failed (3 when
all failed because of the GPU itself).
"""

from __future__ import annotations

import time
from pathlib import Path

import typer

from ..errors import GglError

#: One scene's outcome: (scene, exit code, output path or error text, warnings).
Outcome = tuple[str, int, str, list[str]]

_WORKER: dict = {}


def _init_worker(out_dir: str, stats: bool, strict: bool, use_cache: bool, own_process: bool,
                 lp_threads: int = 0) -> None:
    """Set up this process's warm renderer (its GL context is created on the first render).

    ``lp_threads``: the share of the cores for this worker's llvmpipe rasteriser, unless the
    user set ``LP_NUM_THREADS`` (N workers each running one thread per core would
    oversubscribe the machine N times). Other drivers ignore it; the pixels do not depend on it.
    """
    import os
    if own_process:   # terminated (the pool broke): unwind, so a half-written temp file is removed
        from .common import exit_on_sigterm
        exit_on_sigterm()
    if lp_threads > 0:
        os.environ.setdefault("LP_NUM_THREADS", str(lp_threads))
    from ..pipeline import Renderer
    renderer = Renderer(strict=strict, use_cache=use_cache)
    _WORKER.update(renderer=renderer, out_dir=out_dir, stats=stats)
    if own_process:   # release the GL context when the worker process exits
        from multiprocessing.util import Finalize
        Finalize(renderer, renderer.release, exitpriority=10)


def _release_worker() -> None:
    r = _WORKER.pop("renderer", None)
    if r is not None:
        r.release()


def _render_sequence(renderer, scene: str, aovs: tuple[str, ...] = ()) -> Outcome | None:
    """An animated scene: every frame into DIR/<stem>/ (None for a still scene)."""
    from ..pipeline import load_scene
    from ..sequence.plan import clip_of, plan_output
    from ..sequence.run import Options, run_sequence
    parsed = load_scene(scene)
    if clip_of(parsed.scene) is None:
        return None
    folder = Path(_WORKER["out_dir"]) / Path(scene).stem
    plan = plan_output(parsed.scene, parsed.path, str(folder) + "/")
    opts = Options(progress="quiet", interrupt_as_error=False, print_warnings=False, aovs=aovs)
    outcome = run_sequence(parsed, plan, opts, renderer=renderer)
    if _WORKER["stats"] and outcome.first is not None:
        from .render_one import print_stats
        print_stats(outcome.first)
    return (scene, 0, f"{folder}/ ({outcome.written} frames)", list(outcome.warnings))


def _render_scene(scene: str, aovs: tuple[str, ...] = ()) -> Outcome:
    """Render one scene with this process's renderer; never raises for a scene's problem."""
    from .render_one import render_one_to
    renderer = _WORKER["renderer"]
    target = Path(_WORKER["out_dir"]) / (Path(scene).stem + ".png")
    try:
        sequence = _render_sequence(renderer, scene, aovs)
        if sequence is not None:
            return sequence
        warnings = render_one_to(renderer, Path(scene), target, _WORKER["stats"], aovs)
        return (scene, 0, str(target), [w.format() for w in warnings])
    except GglError as exc:
        return (scene, exc.exit_code, exc.format(), [])
    except Exception as exc:
        return (scene, 3, f"{scene}: internal error: {type(exc).__name__}: {exc}", [])


def _crashed(scene: str, exc: BaseException) -> Outcome:
    return (scene, 3, f"{scene}: the worker process rendering it died ({type(exc).__name__}: {exc}); "
                      f"the GL driver may have crashed: try ggl doctor, or --jobs 1", [])


def _run_pool(names: list[str], jobs: int, initargs: tuple,
              aovs: tuple[str, ...] = ()) -> dict[str, Outcome | BaseException]:
    """Render ``names`` in ``jobs`` spawned workers; a scene lost to a crash maps to the exception."""
    import multiprocessing as mp
    import os
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool
    out: dict[str, Outcome | BaseException] = {}
    lp_threads = max(1, (os.cpu_count() or 1) // jobs)
    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn"),
                               initializer=_init_worker, initargs=initargs + (True, lp_threads))
    try:
        futures = {name: pool.submit(_render_scene, name, aovs) for name in names}
        for name, fut in futures.items():
            try:
                out[name] = fut.result()
            except BrokenProcessPool as exc:
                out[name] = exc
    except KeyboardInterrupt:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    return out


def render_batch(names: list[str], out_dir: str, jobs: int, stats: bool, strict: bool,
                 use_cache: bool, aovs: tuple[str, ...] = ()) -> list[Outcome]:
    """Render every scene into ``out_dir`` (with ``aovs``' files beside each image); outcomes in the order given."""
    initargs = (out_dir, stats, strict, use_cache)
    jobs = max(1, min(jobs, len(names)))
    if jobs == 1:
        _init_worker(*initargs, False)
        try:
            return [_render_scene(n, aovs) for n in names]
        finally:
            _release_worker()
    got = _run_pool(names, jobs, initargs, aovs)
    for name in [n for n in names if isinstance(got[n], BaseException)]:
        retry = _run_pool([name], 1, initargs, aovs)[name]     # alone in a fresh process
        got[name] = _crashed(name, retry) if isinstance(retry, BaseException) else retry
    return [got[n] for n in names]  # type: ignore[misc]


def _sweep_temp_files(out_dir: Path, scenes: list[Path]) -> None:
    """Remove temp files a killed worker left behind (``.<stem>.png.*.tmp``, see writers.atomic,
    and the frames' in ``<stem>/``)."""
    from ..sequence.folder import sweep_temp_files
    from ..writers.aov import AOV_NAMES, aov_paths
    for s in scenes:
        aov_temps = [t for f in aov_paths(out_dir / f"{s.stem}.png", AOV_NAMES)
                     for t in out_dir.glob(f".{f.name}.*.tmp")]
        for tmp in [*out_dir.glob(f".{s.stem}.png.*.tmp"), *aov_temps]:
            try:
                tmp.unlink()
            except OSError:
                pass
        sweep_temp_files(out_dir / s.stem)


def run_batch(scenes: list[Path], out_dir: Path, jobs: int, stats: bool, strict: bool, use_cache: bool,
              quiet: bool = False, aovs: tuple[str, ...] = (), render=None, workers: int | None = None) -> int:
    """``render``: another renderer of the scenes (``--scheduler``: ``cluster.run``), called as
    ``render(names, out_dir)`` for the outcomes; ``workers``: its worker count, for the summary."""
    stems: dict[str, Path] = {}
    for s in scenes:
        if s.stem in stems:
            from ..errors import OptionError
            raise OptionError(f"{s}: same output name as {stems[s.stem]} ({s.stem}.png) in --out-dir")
        stems[s.stem] = s
    created = not out_dir.exists()
    out_dir.mkdir(parents=True, exist_ok=True)
    names = [str(s) for s in scenes]
    t0 = time.perf_counter()
    results = (render_batch(names, str(out_dir), jobs, stats, strict, use_cache, aovs) if render is None
               else render(names, str(out_dir)))
    seconds = time.perf_counter() - t0
    failed = 0
    worst = 0
    for _scene, code, text, warnings in results:
        for w in warnings:
            typer.echo(f"warning: {w}", err=True)
        if code:
            failed += 1
            worst = max(worst, code)
            typer.echo(text, err=True)
    _sweep_temp_files(out_dir, scenes)
    if created and failed == len(results) and not any(out_dir.iterdir()):
        out_dir.rmdir()                  # nothing rendered: leave nothing behind
    workers = max(1, min(jobs, len(names))) if workers is None else workers
    if not quiet or failed:
        typer.echo(f"rendered {len(results) - failed} of {len(results)} scenes into {out_dir}"
                   + (f"; {failed} failed" if failed else "")
                   + f" ({seconds:.1f} s, {workers} worker{'s' if workers > 1 else ''})", err=True)
    if not failed:
        return 0
    if worst == 3:
        typer.echo("(a GL failure: run `ggl doctor` to check this machine's OpenGL)", err=True)
    return 3 if worst == 3 and failed == len(results) else 2
