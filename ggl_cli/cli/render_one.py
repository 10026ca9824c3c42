"""Rendering one scene to one image file: the render-and-write path that ``ggl render`` and
every batch worker share, and the ``--stats`` lines printed after a render.

Imported by :mod:`.render_cmd` (one scene) and :mod:`.batch` (a worker's scene), so neither
of those imports the other for it. The pipeline and the image writer are imported inside
the functions (a batch worker pays for them on its first scene, ``--help`` never).
"""

from __future__ import annotations

from pathlib import Path

import typer


def _names(culled, most: int = 8) -> str:
    names = [c.name for c in culled[:most]]
    return ", ".join(names) + (f", ... {len(culled) - most} more" if len(culled) > most else "")


def print_stats(result) -> None:
    """The ``--stats`` lines of one render (passes, draws, culling, uploads and reuse per resource
    kind and for render targets, time) to stderr."""
    s = result.stats
    rl = result.renderlist
    lines = [
        f"scene      {result.scene.path}",
        f"output     {rl.width}x{rl.height}, {rl.samples} samples, {rl.color_space}",
        f"passes     {s.passes} ({', '.join(p.name for p in rl.passes)})",
        f"drawn      {s.draws} draw calls, {s.instances} instances, {s.triangles} triangles",
        f"culled     {s.culled} objects" + (f" ({_names(rl.culled)})" if rl.culled else ""),
    ]
    for kind in ("programs", "meshes", "textures"):
        lines.append(f"{kind:<10} uploaded {s.uploads.get(kind, 0)}, reused {s.reuses.get(kind, 0)}, "
                     f"released {s.releases.get(kind, 0)}, resident {s.resident.get(kind, 0)}")
    t = s.targets
    lines.append(f"{'targets':<10} created {t.get('created', 0)}, reused {t.get('reused', 0)}, "
                 f"released {t.get('released', 0)}, resident {t.get('resident', 0)}")
    lines.append(f"time       {result.seconds * 1000:.1f} ms")
    for ln in lines:
        typer.echo(ln, err=True)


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
        print_stats(result)
    return result.warnings


__all__ = ["print_stats", "render_one_to", "render_to"]
