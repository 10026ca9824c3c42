"""``ggl render``: one scene to one image or, for an animated scene, to a sequence (a folder of
frames, an MP4, a WebM or a GIF); or a batch into --out-dir (optionally in parallel).

Owns the checks of render's options and output, and the single-scene run (warnings,
``--stats`` with the disk cache's line). The render-and-write of a still is
:mod:`.render_one`'s (shared with the batch workers of :mod:`.batch`); a sequence's is
:mod:`ggl_cli.sequence`'s, which decides from the scene and ``-o`` what is written
(:func:`ggl_cli.sequence.plan.plan_output`).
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


def run_render(scenes: list[Path], output: str | Path | None, out_dir: Path | None, jobs: int, stats: bool,
               strict: bool, use_cache: bool, frame: int | None = None, frames: str | None = None,
               resume: bool = False, quiet: bool = False, aov: str | None = None, shot: str | None = None,
               scheduler: str | None = None, shared: tuple[Path, ...] = (), size: str | None = None,
               print_scene: bool = False) -> int:
    from ..io.model_scene import is_model_file, set_model_options
    from ..sequence.plan import check_suffix, is_still_output, plan_output
    from ..writers.aov import aov_option
    from ..writers.image import check_output_path
    models = [s for s in scenes if is_model_file(s)]
    if (size is not None or print_scene) and len(models) != len(scenes):
        raise OptionError("--size and --print-scene apply to model files (.glb .gltf .obj .ply .stl); "
                          "a scene file sets output.width and output.height itself")
    if models and (scheduler is not None or shared):
        raise OptionError("--scheduler renders scene files: save the model's scene first "
                          "(ggl render MODEL --print-scene > scene.yaml) and render that")
    if models:
        animate = output is not None and not is_still_output(str(output))
        set_model_options(size, animate)
        if print_scene:
            from ..io.model_scene import model_scene_text, parse_size
            for s in models:
                echo(model_scene_text(s, parse_size(size), animate).rstrip("\n"))
            return 0
    aovs = aov_option(aov, None if output is None else str(output))     # before the scene is read
    if scheduler is not None or shared:      # --scheduler: the same outputs, rendered on a Dask cluster
        from ..cluster.run import check_options
        check_options(scheduler, shared, jobs)
    if len(scenes) > 1 and out_dir is None:
        raise OptionError("several scenes need --out-dir DIR")
    if out_dir is not None and output is not None:
        raise OptionError("use either -o/--output or --out-dir, not both")
    if out_dir is not None:
        if frame is not None or frames is not None or resume:
            raise OptionError("--frame, --frames and --resume apply to one scene with -o; a batch "
                              "(--out-dir) renders each animated scene whole, into DIR/<scene-stem>/")
        if shot is not None:
            raise OptionError("--shot applies to one scene with -o, not to a batch (--out-dir)")
        if out_dir.exists() and not out_dir.is_dir():
            raise OptionError(f"{out_dir}: --out-dir is not a directory")
        if scheduler is not None:
            from ..cluster.run import batch_on_cluster
            return batch_on_cluster(scenes, out_dir, scheduler, shared, stats, strict, use_cache, quiet, aovs)
        from .batch import run_batch
        return run_batch(scenes, out_dir, jobs, stats, strict, use_cache, quiet=quiet, aovs=aovs)
    scene = scenes[0]
    text = None if output is None else str(output)
    if text is not None and is_still_output(text):
        check_output_path(Path(text))        # before the scene is read, as ever
    else:
        check_suffix(text)
    from ..pipeline import Renderer, load_scene
    parsed = load_scene(scene)       # validate before creating a GL context
    if shot is not None:             # its frames, numbered globally (composition/shots.py)
        from ..composition.shots import shot_option
        frame, frames = shot_option(parsed.scene, shot, frame, frames, text is not None and is_still_output(text))
    plan = plan_output(parsed.scene, parsed.path, text, frame=frame, frames=frames, resume=resume)
    if scheduler is not None:
        from ..cluster.run import render_on_cluster
        return render_on_cluster(parsed, plan, scheduler, shared, stats, strict, use_cache, quiet, aovs)
    if plan.is_sequence:
        from .render_sequence import run_sequence_cmd
        return run_sequence_cmd(parsed, plan, jobs, stats, strict, use_cache, quiet, aovs)
    target = plan.target
    if plan.create_folder:
        target.parent.mkdir()
    check_output_path(target)
    with Renderer(strict=strict, use_cache=use_cache) as renderer:
        result = render_to(renderer, parsed, target, frame=plan.frames[0], aovs=aovs)
        print_warnings(result.warnings)
        if stats:
            print_stats(result)
            line = _disk_stats_line(renderer)
            if line:
                echo(line)
    if not quiet:
        echo(f"wrote {target}" + (f" and its {', '.join(aovs)} outputs" if aovs else ""))
    return 0


__all__ = ["run_render"]
