"""``ggl render ... --scheduler ADDRESS``: a still, a sequence or a batch rendered on a Dask
cluster, written here byte for byte as a local run writes it.

* A sequence (``-o DIR/``, ``.mp4``, ``.webm``, ``.gif``): one task per frame, through
  :func:`ggl_cli.sequence.run.run_sequence` with a :class:`~.pool.ClusterFramePool` (so
  ``--frames``, ``--resume``, ``--aov``, progress and Ctrl-C behave as with ``--jobs``).
* A still (``-o x.png``/``.jpg``): one task.
* A batch (``--out-dir``): each still scene one task, each animated scene one task per frame
  into ``DIR/<stem>/``; the summary, the messages and the exit codes of
  :func:`ggl_cli.cli.batch.run_batch` (a failing scene does not stop the others).

Scene and asset errors found while collecting a scene's files (on this machine, before
anything is sent) and those found on a worker read as a local run's, with the same exit
codes. The connection is made before anything is written: an unreachable scheduler leaves
nothing behind.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..errors import GglError, OptionError
from .bundle import check_shared, make_bundle
from .client import Session, Task, parse_address
from .pool import ClusterFramePool, raise_failure


def check_options(scheduler: str | None, shared: tuple[Path, ...], jobs: int) -> None:
    """``--scheduler``, ``--shared`` and ``--jobs`` together (before the scene is read)."""
    if scheduler is None:
        if shared:
            raise OptionError("--shared names a folder the workers of --scheduler share: it needs --scheduler")
        return
    parse_address(scheduler)
    if jobs != 1:
        raise OptionError("--jobs starts local processes; with --scheduler the cluster's workers render "
                          "(--scheduler local:N starts N local workers)")
    check_shared(shared)


def _announce(session: Session, quiet: bool) -> None:
    if not quiet:
        from ..cli.common import echo
        n = session.workers()
        echo(f"rendering on {n} Dask worker{'s' if n != 1 else ''} at {session.where}")


def render_on_cluster(parsed, plan, scheduler: str, shared: tuple[Path, ...], stats: bool, strict: bool,
                      use_cache: bool, quiet: bool, aovs: tuple[str, ...] = ()) -> int:
    """One scene (a still or a sequence, as ``plan`` says) on the cluster."""
    from .worker import TaskSpec
    session = Session(parse_address(scheduler), quiet)
    session.spawn()                          # local:N: the workers start while the files are collected
    try:
        sources: dict[str, Path] = {}
        bundle = make_bundle(parsed, check_shared(shared), strict, use_cache, frame=plan.frames[0], sources=sources)
        session.open()
        session.warm_up(strict, use_cache)
        session.sources.update(sources)
        _announce(session, quiet)
        if plan.is_sequence:
            from ..cli.render_sequence import run_sequence_cmd
            spec = TaskSpec(bundle, strict, use_cache, "frame", tuple(aovs))

            def pool(folder, on_warnings):
                return ClusterFramePool(session, spec, folder, on_warnings)
            return run_sequence_cmd(parsed, plan, 1, stats, strict, use_cache, quiet, aovs, pool=pool)
        return _still(session, bundle, plan, stats, strict, use_cache, quiet, aovs)
    finally:
        session.close()


def _still(session: Session, bundle, plan, stats: bool, strict: bool, use_cache: bool, quiet: bool,
           aovs: tuple[str, ...]) -> int:
    from ..cli.common import echo
    from ..writers.aov import check_aov_paths, write_with_aovs
    from ..writers.image import check_output_path
    from .worker import TaskSpec
    target = plan.target
    if not plan.create_folder:
        check_output_path(target)
    check_aov_paths(target, aovs)
    spec = TaskSpec(bundle, strict, use_cache, target.suffix.lower(), tuple(aovs), stats)
    got = Task(session, spec, plan.frames[0], "still").result()
    if not got["ok"]:
        raise_failure(got, plan.frames[0])
    for w in got["warnings"]:
        echo(f"warning: {w}")
    for line in got.get("stats") or ():
        echo(line)
    if plan.create_folder:
        target.parent.mkdir(exist_ok=True)
    write_with_aovs(target, got["data"], got.get("aov") or {})
    if not quiet:
        echo(f"wrote {target}" + (f" and its {', '.join(aovs)} outputs" if aovs else ""))
    return 0


def batch_on_cluster(scenes: list[Path], out_dir: Path, scheduler: str, shared: tuple[Path, ...], stats: bool,
                     strict: bool, use_cache: bool, quiet: bool, aovs: tuple[str, ...] = ()) -> int:
    """A batch (``--out-dir``) on the cluster, through :func:`ggl_cli.cli.batch.run_batch`."""
    from ..cli.batch import run_batch
    addr = parse_address(scheduler)
    shared_dirs = check_shared(shared)
    with Session(addr, quiet) as session:          # closed (local workers stopped) whatever happens
        session.warm_up(strict, use_cache)
        _announce(session, quiet)

        def render(names: list[str], folder: str) -> list:
            return _batch(session, names, Path(folder), shared_dirs, stats, strict, use_cache, tuple(aovs))
        return run_batch(scenes, out_dir, 1, stats, strict, use_cache, quiet=quiet, aovs=aovs, render=render,
                         workers=session.workers())


def _failure_text(name: str, got: dict[str, Any]) -> str:
    if got.get("killed"):
        return (f"{name}: the Dask workers rendering it died each time ({got.get('internal')}); the GL driver "
                f"may have crashed: try ggl doctor on the worker machines")
    if got.get("internal"):
        return f"{name}: internal error: {got['internal']}"
    return "\n".join(d.format() for d in got["diagnostics"])


def _batch(session: Session, names: list[str], out_dir: Path, shared, stats: bool, strict: bool, use_cache: bool,
           aovs: tuple[str, ...]) -> list:
    """Every scene of a batch: outcomes (scene, exit code, output or error text, warnings) in order."""
    from ..cli.common import echo
    from ..pipeline import load_scene
    from ..sequence.plan import clip_of, plan_output
    from ..sequence.run import Options, run_sequence
    from ..writers.aov import write_with_aovs
    from .worker import TaskSpec
    outcomes: dict[str, tuple] = {}
    stills: dict[str, tuple[Task, Path]] = {}
    sequences = []
    for name in names:                       # stills first: their tasks run while sequences are sent
        try:
            parsed = load_scene(name)
            sources: dict[str, Path] = {}
            bundle = make_bundle(parsed, shared, strict, use_cache, frame=0, sources=sources)
            session.sources.update(sources)
            if clip_of(parsed.scene) is None:
                spec = TaskSpec(bundle, strict, use_cache, ".png", aovs, stats)
                stills[name] = (Task(session, spec, 0, "still"), out_dir / (Path(name).stem + ".png"))
            else:
                sequences.append((name, parsed, bundle))
        except GglError as exc:
            outcomes[name] = (name, exc.exit_code, exc.format(), [])
        except Exception as exc:
            outcomes[name] = (name, 3, f"{name}: internal error: {type(exc).__name__}: {exc}", [])
    for name, parsed, bundle in sequences:
        folder = out_dir / Path(name).stem
        spec = TaskSpec(bundle, strict, use_cache, "frame", aovs)

        def pool(plan, on_warnings, spec=spec):
            return ClusterFramePool(session, spec, plan, on_warnings)
        try:
            plan = plan_output(parsed.scene, parsed.path, str(folder) + "/")
            opts = Options(progress="quiet", interrupt_as_error=False, print_warnings=False, aovs=aovs, pool=pool)
            outcome = run_sequence(parsed, plan, opts)
            outcomes[name] = (name, 0, f"{folder}/ ({outcome.written} frames)", list(outcome.warnings))
        except GglError as exc:
            outcomes[name] = (name, exc.exit_code, exc.format(), [])
    for name, (task, target) in stills.items():
        try:
            got = task.result()
        except GglError as exc:
            outcomes[name] = (name, exc.exit_code, exc.format(), [])
            continue
        if not got["ok"]:
            outcomes[name] = (name, int(got["code"]), _failure_text(name, got), [])
            continue
        for line in got.get("stats") or ():
            echo(line)
        write_with_aovs(target, got["data"], got.get("aov") or {})
        outcomes[name] = (name, 0, str(target), list(got["warnings"]))
    return [outcomes[n] for n in names]


__all__ = ["batch_on_cluster", "check_options", "render_on_cluster"]
