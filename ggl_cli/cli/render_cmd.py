"""``ggl render``: one scene to one image, or a batch into --out-dir (optionally in parallel).

Owns the checks of render's options and output, and the single-scene run (warnings,
``--stats`` with the disk cache's line). The render-and-write itself is
:mod:`.render_one`'s (shared with the batch workers of :mod:`.batch`).
"""

from __future__ import annotations

from pathlib import Path

from ..errors import OptionError
from .common import echo, print_warnings
from .render_one import print_stats, render_to


def _disk_stats_line(renderer) -> str | None:
    lib = renderer.library
    if not lib.use_disk_cache:
        return "disk cache off (--no-cache)"
    st = getattr(lib.disk_cache, "stats", None)
    if st is None:
        return "disk cache unused (no mesh files)"
    return (f"disk cache hits {st.hits}, misses {st.misses}, writes {st.writes} "
            f"({lib.disk_cache.root})")


def run_render(scenes: list[Path], output: Path | None, out_dir: Path | None, jobs: int, stats: bool,
               strict: bool, use_cache: bool) -> int:
    from ..writers.image import check_output_path
    if len(scenes) > 1 and out_dir is None:
        raise OptionError("several scenes need --out-dir DIR")
    if out_dir is not None and output is not None:
        raise OptionError("use either -o/--output or --out-dir, not both")
    if out_dir is not None:
        if out_dir.exists() and not out_dir.is_dir():
            raise OptionError(f"{out_dir}: --out-dir is not a directory")
        from .batch import run_batch
        return run_batch(scenes, out_dir, jobs, stats, strict, use_cache)
    scene = scenes[0]
    target = output if output is not None else Path(scene).with_suffix(".png").name
    target = Path(target)
    check_output_path(target)
    from ..pipeline import Renderer, load_scene
    parsed = load_scene(scene)       # validate before creating a GL context
    with Renderer(strict=strict, use_cache=use_cache) as renderer:
        result = render_to(renderer, parsed, target)
        print_warnings(result.warnings)
        if stats:
            print_stats(result)
            line = _disk_stats_line(renderer)
            if line:
                echo(line)
    echo(f"wrote {target}")
    return 0


__all__ = ["run_render"]
