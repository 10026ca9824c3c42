"""``ggl render``: one scene to one image, or a batch into --out-dir (optionally in parallel)."""

from __future__ import annotations

from pathlib import Path

import typer

from ..errors import OptionError


def _names(culled, most: int = 8) -> str:
    names = [c.name for c in culled[:most]]
    return ", ".join(names) + (f", ... {len(culled) - most} more" if len(culled) > most else "")


def _print_stats(result) -> None:
    s = result.stats
    rl = result.renderlist
    lines = [
        f"scene      {result.scene.path}",
        f"output     {rl.width}x{rl.height}, {rl.samples} samples, {rl.color_space}",
        f"drawn      {s.draws} draw calls, {s.instances} instances, {s.triangles} triangles",
        f"culled     {s.culled} objects" + (f" ({_names(rl.culled)})" if rl.culled else ""),
    ]
    for kind in ("programs", "meshes", "textures"):
        lines.append(f"{kind:<10} uploaded {s.uploads.get(kind, 0)}, reused {s.reuses.get(kind, 0)}, "
                     f"released {s.releases.get(kind, 0)}, resident {s.resident.get(kind, 0)}")
    lines.append(f"time       {result.seconds * 1000:.1f} ms")
    for ln in lines:
        typer.echo(ln, err=True)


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
    from ..cli.main import print_warnings
    parsed = load_scene(scene)       # validate before creating a GL context
    with Renderer(strict=strict, use_cache=use_cache) as renderer:
        result = render_to(renderer, parsed, target)
        print_warnings(result.warnings)
        if stats:
            _print_stats(result)
            line = _disk_stats_line(renderer)
            if line:
                typer.echo(line, err=True)
    typer.echo(f"wrote {target}", err=True)
    return 0


def render_to(renderer, scene, target: Path):
    """Render ``scene`` (a path or a parsed scene) and write it to ``target`` with its metadata."""
    from ..pipeline import output_metadata
    from ..writers.image import write_image
    result = renderer.render(scene)
    write_image(target, result.pixels, output_metadata(renderer, result.scene.path))
    return result


def render_one_to(renderer, scene: Path, target: Path, stats: bool) -> list:
    """A batch worker's render: write, print stats if asked, return the warnings."""
    result = render_to(renderer, scene, target)
    if stats:
        _print_stats(result)
    return result.warnings


__all__ = ["run_render", "render_to", "render_one_to"]
