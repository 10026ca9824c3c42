"""Rendering one scene to one image file: the render-and-write path that ``ggl render`` and
every batch worker share, and the ``--stats`` lines printed after a render.

Imported by :mod:`.render_cmd` (one scene) and :mod:`.batch` (a worker's scene), so neither
of those imports the other for it. The pipeline and the image writer are imported inside
the functions (a batch worker pays for them on its first scene, ``--help`` never).
"""

from __future__ import annotations

from pathlib import Path

from .common import echo


def _names(culled, most: int = 8) -> str:
    names = [c.name for c in culled[:most]]
    return ", ".join(names) + (f", ... {len(culled) - most} more" if len(culled) > most else "")


def _size(n: int) -> str:
    if n >= 2 ** 20:
        return f"{n / 2 ** 20:.1f} MB"
    return f"{n / 2 ** 10:.1f} KB" if n else "0 B"


def print_stats(result) -> None:
    """The ``--stats`` lines of one render (passes, draws, culling, uploads and reuse per resource
    kind and for render targets, what stays resident and idle and its estimated bytes, evictions,
    time) to stderr."""
    s = result.stats
    rl = result.renderlist
    lines = [
        f"scene      {result.scene.path}",
        f"output     {rl.width}x{rl.height}, {rl.samples} samples, {rl.color_space}",
        f"passes     {s.passes} ({', '.join(p.name for p in rl.passes)})",
        f"drawn      {s.draws} draw calls, {s.instances} instances, {s.triangles} triangles",
        f"culled     {s.culled} objects" + (f" ({_names(rl.culled)})" if rl.culled else ""),
    ]
    idle, size, idle_size = getattr(s, "idle", {}), getattr(s, "bytes", {}), getattr(s, "idle_bytes", {})
    evicted = getattr(s, "evictions", {})

    def memory(kind: str) -> str:
        return (f", evicted {evicted.get(kind, 0)}, idle {idle.get(kind, 0)}; "
                f"{_size(size.get(kind, 0))} ({_size(idle_size.get(kind, 0))} idle)")
    for kind in ("programs", "meshes", "textures"):
        lines.append(f"{kind:<10} uploaded {s.uploads.get(kind, 0)}, reused {s.reuses.get(kind, 0)}, "
                     f"released {s.releases.get(kind, 0)}, resident {s.resident.get(kind, 0)}" + memory(kind))
    t = s.targets
    lines.append(f"{'targets':<10} created {t.get('created', 0)}, reused {t.get('reused', 0)}, "
                 f"released {t.get('released', 0)}, resident {t.get('resident', 0)}" + memory("targets"))
    if size:
        lines.append(f"{'gpu cache':<10} {_size(sum(size.values()))} resident, {_size(sum(idle_size.values()))} "
                     f"idle of a {_size(getattr(s, 'budget', 0))} budget (GGL_GPU_CACHE_MB), "
                     f"{sum(evicted.values())} evicted this frame")
    lines.append(f"time       {result.seconds * 1000:.1f} ms")
    for ln in lines:
        echo(ln)


def render_to(renderer, scene, target: Path, frame: int = 0, aovs: tuple[str, ...] = ()):
    """Render frame ``frame`` of ``scene`` (a path or a parsed scene) and write it to ``target``
    with its metadata. A PNG still of an animated scene is written as the frames of a sequence
    are (its frame number recorded, the frames' zlib level), so ``--frame K -o x.png`` has the
    bytes of the sequence's frame K. ``aovs``: the extra outputs written beside ``target``
    (``writers/aov.py``), every file encoded before any is written."""
    from ..pipeline import output_metadata
    from ..writers.aov import check_aov_paths, result_aov_files, write_with_aovs
    from ..writers.image import check_output_path
    check_aov_paths(target, aovs)
    result = renderer.render(scene, frame=frame, aovs=aovs)
    meta = output_metadata(renderer, result.scene.path)
    from ..sequence.folder import encode_still
    from ..sequence.plan import clip_of
    check_output_path(target)
    data = encode_still(result.pixels, meta, target.suffix, frame, clip_of(result.scene.scene) is not None)
    write_with_aovs(target, data, result_aov_files(result))
    return result


def render_one_to(renderer, scene: Path, target: Path, stats: bool, aovs: tuple[str, ...] = ()) -> list:
    """A batch worker's render: write, print stats if asked, return the warnings."""
    result = render_to(renderer, scene, target, aovs=aovs)
    if stats:
        print_stats(result)
    return result.warnings


__all__ = ["print_stats", "render_one_to", "render_to"]
