"""Batch rendering: scenes to DIR/<stem>.png, in N worker processes each with its own GL context.

A failing scene does not stop the others; a summary is printed at the end; exit 2 when any
scene failed (3 when the failure was the GPU itself)."""

from __future__ import annotations

from pathlib import Path

import typer

from ..errors import GglError


def _render_chunk(args) -> list[tuple[str, int, str, list[str]]]:
    scenes, out_dir, stats, strict, use_cache = args
    from ..pipeline import Renderer
    from .render_cmd import render_one_to
    results = []
    renderer = Renderer(strict=strict, use_cache=use_cache)
    try:
        for scene in scenes:
            target = Path(out_dir) / (Path(scene).stem + ".png")
            try:
                warnings = render_one_to(renderer, Path(scene), target, stats)
                results.append((scene, 0, str(target), [w.format() for w in warnings]))
            except GglError as exc:
                results.append((scene, exc.exit_code, exc.format(), []))
            except Exception as exc:  # noqa: BLE001
                results.append((scene, 3, f"{scene}: internal error: {type(exc).__name__}: {exc}", []))
    finally:
        renderer.release()
    return results


def run_batch(scenes: list[Path], out_dir: Path, jobs: int, stats: bool, strict: bool, use_cache: bool) -> int:
    stems: dict[str, Path] = {}
    for s in scenes:
        if s.stem in stems:
            from ..errors import OptionError
            raise OptionError(f"{s}: same output name as {stems[s.stem]} ({s.stem}.png) in --out-dir")
        stems[s.stem] = s
    out_dir.mkdir(parents=True, exist_ok=True)
    names = [str(s) for s in scenes]
    jobs = max(1, min(jobs, len(names)))
    if jobs == 1:
        results = _render_chunk((names, str(out_dir), stats, strict, use_cache))
    else:
        import multiprocessing as mp
        chunks = [names[i::jobs] for i in range(jobs)]
        ctx = mp.get_context("spawn")
        with ctx.Pool(jobs) as pool:
            parts = pool.map(_render_chunk, [(c, str(out_dir), stats, strict, use_cache) for c in chunks])
        by_scene = {r[0]: r for part in parts for r in part}
        results = [by_scene[n] for n in names]
    failed = 0
    worst = 0
    for scene, code, text, warnings in results:
        for w in warnings:
            typer.echo(f"warning: {w}", err=True)
        if code:
            failed += 1
            worst = max(worst, code)
            typer.echo(text, err=True)
    typer.echo(f"rendered {len(results) - failed} of {len(results)} scenes into {out_dir}"
               + (f"; {failed} failed" if failed else ""), err=True)
    if not failed:
        return 0
    return 3 if worst == 3 and failed == len(results) else 2
