"""Shots (CONTRACT.md "Composition"): a scene's ``shots:`` played one after another as one sequence.

Rules (docs/composition.md, "Shots"):

* fps is the scene's ``animation.fps`` (24 without ``animation``). A shot lasts ``frames``, or
  ``round(duration * fps)`` frames. The clip is the shots' sum, so ``animation.frames`` and
  ``animation.duration`` must not be given beside ``shots``.
* Global frame ``F`` is frame ``j`` of shot ``k`` (:func:`locate`): the shots' frames follow one
  another in one numbering and each shot's time starts at 0 (its frame ``j`` is at ``j / fps``).
* A shot renders its scene: this one (``shots`` removed), or ``scene:`` (relative to this file),
  at this scene's output width, height, samples and colour space, with the shot's camera: a
  name in that scene's ``cameras``, an inline camera mapping, or that scene's ``camera``. A
  replaced camera drops that scene's ``camera.*`` tracks (the new camera may have its own rig).
  The shot's clip (for rigs and for the tracks) is the shot's length, unless the shot's scene
  file gives its own ``animation.frames`` / ``duration`` (then frame ``F`` equals that file
  rendered alone at frame ``j``). One :class:`ParsedScene` per shot, built once and memoised
  on the master's ``memo`` (:func:`shot_scene`).
* Overlay: a shot's texts get ``{frame}`` (global), ``{time}`` (global frame / fps) and ``{shot}``
  (its name, or its number from 1). This scene's ``overlay`` is drawn over every shot: a shot
  from another file draws that file's overlay, then this scene's.
* Resources: when a renderer moves to another shot it first frees the meshes and textures (GPU
  objects and the asset library's CPU copies) that no shot from this one on uses, those the
  previous frame still holds included (:func:`render_shot`); what consecutive shots share stays
  resident. A shot's keys are its frame 0's meshes and textures (compiled only, memoised) and
  the meshes of every object of its scene.

Split for the package's no-import-cycles rule: the numbering is :mod:`.shot_clip` (imported by
the planner, compile and validation), the checks :mod:`.shot_checks` (called by
``schema/validate.py``); this module renders (``pipeline.Renderer.render`` dispatches here) and
serves ``--shot`` and ``--stats``; it never imports the pipeline.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import OptionError
from ..schema import models as m
from ..schema.validate import ParsedScene
from .shot_clip import fps_of, label, lengths, locate, shot_length, starts, total_frames

if TYPE_CHECKING:
    from ..assets.library import AssetLibrary

#: ``pipeline.Renderer`` and its ``RenderResult`` (not imported: the pipeline imports this module).
Renderer = Any
RenderResult = Any

_SCENES = "shots.scenes"     # memo keys on the master ParsedScene
_FILES = "shots.files"
_KEYS = "shots.keys"
_WATCHED = "shots.watched"


# -- --shot ---------------------------------------------------------------------------------

def resolve_shot(scene: m.Scene, text: str, where: str = "--shot") -> int:
    """``--shot K``: a shot's name, or its number from 1 -> its 0-based index (OptionError otherwise)."""
    shots = scene.shots or ()
    if not shots:
        raise OptionError(f"{where} {text}: this scene has no shots")
    names = [label(scene, k) for k in range(len(shots))]
    for k, s in enumerate(shots):
        if s.name == text:
            return k
    if text.strip().isdigit() and 1 <= int(text) <= len(shots):
        return int(text) - 1
    from ..schema.error_map import suggest
    listing = ", ".join(f"{k + 1} ({n})" if n != str(k + 1) else n for k, n in enumerate(names))
    raise OptionError(f"{where} {text}: no such shot{suggest(text, [s.name for s in shots if s.name])}; "
                      f"the shots are {listing} (a name, or a number from 1 to {len(shots)})")


def shot_option(scene: m.Scene, shot: str, frame: int | None, frames: str | None,
                still: bool) -> tuple[int | None, str | None]:
    """``--shot K`` with ``--frame`` / ``--frames`` (counted from the shot's start) as the global
    ``frame`` and ``frames`` the sequence planner takes: for a still output (``still``) the
    shot's frame ``--frame`` (default 0); for a sequence the shot's frames (all, ``--frame`` or
    ``--frames``), numbered globally."""
    k = resolve_shot(scene, shot)
    start, n = starts(scene)[k], lengths(scene)[k]
    what = f"shot {label(scene, k)!r} has {n:,} frames (0 to {n - 1})"
    if frame is not None and frames is not None:
        raise OptionError("use either --frame K (one frame) or --frames A:B, not both")
    if frame is not None and not 0 <= frame < n:
        raise OptionError(f"--frame {frame}: with --shot, frames count from the shot's start; {what}")
    if still:
        return start + (frame or 0), frames
    if frame is not None:
        return start + frame, None
    if frames is not None:
        from ..sequence.plan import parse_frames
        try:
            todo = parse_frames(frames, n)
        except OptionError as exc:
            raise OptionError(f"{exc.diagnostics[0].message} (with --shot, frames count from the shot's "
                              f"start; {what})") from None
        return None, f"{start + todo[0]}:{start + todo[-1] + 1}"
    return None, f"{start}:{start + n}"


# -- one scene per shot ---------------------------------------------------------------------

def _shot_file(master: ParsedScene, rel: str) -> ParsedScene:
    files = master.memo.setdefault(_FILES, {})
    p = master.resolve(rel)
    hit = files.get(p)
    if hit is None:
        from ..schema.validate import parse_scene_file
        hit = files[p] = parse_scene_file(p)
    return hit


def _drop_camera_tracks(tracks: Sequence[m.Track]) -> list[m.Track]:
    return [t for t in tracks if not (t.target == "camera" or t.target.startswith("camera."))]


def build_shot_scene(master: ParsedScene, k: int) -> ParsedScene:
    """Shot ``k``'s scene (not memoised; see :func:`shot_scene`)."""
    scene = master.scene
    assert scene.shots is not None
    shot = scene.shots[k]
    src = _shot_file(master, shot.scene) if shot.scene is not None else master
    base = src.scene
    out = scene.output
    update: dict[str, Any] = {"shots": None, "output": base.output.model_copy(update={
        "width": out.width, "height": out.height, "samples": out.samples, "color_space": out.color_space})}
    replaced = shot.camera is not None
    if isinstance(shot.camera, str):
        named = base.cameras.get(shot.camera)      # else a glTF file's camera, resolved when compiled
        update["camera"] = named if named is not None else m.Camera(use=shot.camera)
    elif shot.camera is not None:
        update["camera"] = shot.camera
    anim = base.animation
    tracks = list(anim.tracks) if anim is not None else []
    if replaced:
        tracks = _drop_camera_tracks(tracks)
    if shot.scene is not None and anim is not None and (anim.frames is not None or anim.duration is not None):
        update["animation"] = anim.model_copy(update={"tracks": tracks})       # its own clip
    else:
        update["animation"] = m.Animation(fps=fps_of(scene), frames=lengths(scene)[k], tracks=tracks)
    if shot.scene is not None and scene.overlay:        # this scene's overlay over every shot
        update["overlay"] = [*base.overlay, *(_absolute_layer(master, layer) for layer in scene.overlay)]
    return ParsedScene(scene=base.model_copy(update=update), path=src.path, marks=src.marks, text=src.text)


def _absolute_layer(master: ParsedScene, layer):
    """An overlay layer of the master scene with its files made absolute (the shot's scene may
    live in another folder)."""
    import os
    update = {key: os.path.abspath(master.resolve(getattr(layer, key)))
              for key in ("image", "font") if getattr(layer, key, None) is not None}
    return layer.model_copy(update=update) if update else layer


def shot_scene(master: ParsedScene, k: int) -> ParsedScene:
    """Shot ``k``'s scene, built once per master scene (each with its own ``memo``)."""
    scenes = master.memo.setdefault(_SCENES, {})
    hit = scenes.get(k)
    if hit is None:
        hit = scenes[k] = build_shot_scene(master, k)
    return hit


def shot_files(master: ParsedScene) -> list[Path]:
    """The scene files the shots name and the files every shot's scene declares (absolute), once
    per master scene: what ``ggl watch`` watches besides the frame's own assets."""
    hit = master.memo.get(_WATCHED)
    if hit is None:
        import os

        from ..io.scene_files import declared_files
        seen = {Path(os.path.abspath(master.resolve(s.scene))) for s in master.scene.shots or () if s.scene}
        for k in range(len(master.scene.shots or ())):
            sp = shot_scene(master, k)
            seen.update(Path(os.path.abspath(f.path)) for f in declared_files(sp.scene, sp.base_dir))
        hit = master.memo[_WATCHED] = sorted(seen)
    return hit


def _compile(parsed: ParsedScene, library, frame: int):
    from ..compile.frame import compile_frame as compile_
    return compile_(parsed, library, frame=frame)


def shot_keys(renderer: Renderer, master: ParsedScene, k: int) -> tuple[frozenset[str], frozenset[str]]:
    """(mesh keys, image keys) shot ``k`` uses: its frame 0's (compiled only) and every object's mesh."""
    memo = master.memo.setdefault(_KEYS, {})
    hit = memo.get(k)
    if hit is None:
        from ..compile.evaluate import collect
        sp = shot_scene(master, k)
        rl = _compile(sp, renderer.library, frame=0)
        meshes = set(rl.meshes) | {renderer.library.mesh_key(o.mesh, sp.base_dir) for o in collect(sp).kind_objects}
        from ..renderlist import overlay_image_keys
        hit = memo[k] = (frozenset(meshes), frozenset(rl.textures) | frozenset(overlay_image_keys(rl.overlay)))
    return hit


def release_for_shot(renderer: Renderer, master: ParsedScene, k: int) -> dict[str, int]:
    """Free what no shot from ``k`` on uses: GPU meshes and textures (held by the last frame or
    idle) and the library's CPU copies. Returns counts: meshes, textures (GPU), cpu_meshes,
    cpu_images."""
    keep_m: set[str] = set()
    keep_t: set[str] = set()
    for i in range(k, len(master.scene.shots or ())):
        ms, ts = shot_keys(renderer, master, i)
        keep_m |= ms
        keep_t |= ts
    out = dict(renderer.executor.release_unused(keep_m, keep_t))
    cpu = renderer.library.release_unused(keep_m, keep_t)
    out["cpu_meshes"], out["cpu_images"] = cpu.get("meshes", 0), cpu.get("images", 0)
    return out


def render_shot(renderer: Renderer, master: ParsedScene, frame: int, aovs: tuple[str, ...] = (),
                overlay_values: Mapping[str, object] | None = None) -> RenderResult:
    """``Renderer.render`` of a scene with shots: global ``frame`` is frame ``j`` of shot ``k``,
    rendered from shot ``k``'s scene (after freeing what no shot from ``k`` on uses, when the
    renderer comes from another shot of this scene)."""
    t0 = time.perf_counter()
    scene = master.scene
    k, j = locate(scene, frame)
    from ..gpu.context import check_output_limits
    check_output_limits(master, renderer.executor.info)   # at this file's output.* keys
    sp = shot_scene(master, k)
    state = (master.path, master.text)
    last = renderer._shot
    released = None
    if last is not None and last[0] == state and last[1] != k:
        released = release_for_shot(renderer, master, k)
    renderer._shot = (state, k)
    values = {**(overlay_values or {}), "frame": frame, "time": frame / fps_of(scene), "shot": label(scene, k)}
    result = renderer.render(sp, j, aovs=aovs, overlay_values=values)
    result.shot = k
    result.released = released
    result.scene = master
    result.asset_files = sorted(set(result.asset_files) | set(shot_files(master)) | {master.path.absolute()})
    result.seconds = time.perf_counter() - t0
    return result


def check_shots(parsed: ParsedScene, library: AssetLibrary) -> None:
    """``ggl check``: every shot's frame 0 compiled and its images decoded (assets on the CPU)."""
    for k in range(len(parsed.scene.shots or ())):
        rl = _compile(shot_scene(parsed, k), library, frame=0)
        for key in rl.textures:
            library.any_image(key)


# -- --stats --------------------------------------------------------------------------------

KINDS = ("programs", "meshes", "textures")


@dataclass
class ShotTotals:
    frames: list[int] = field(default_factory=list)
    uploads: dict[str, int] = field(default_factory=dict)
    reuses: dict[str, int] = field(default_factory=dict)
    releases: dict[str, int] = field(default_factory=dict)
    released_at_start: dict[str, int] | None = None


@dataclass
class ShotStats:
    """``--stats`` of a shots sequence: per shot, its frames and the executor's uploads, reuses
    and releases summed over them, and what was freed at its start."""

    scene: m.Scene | None = None
    shots: dict[int, ShotTotals] = field(default_factory=dict)

    def add(self, result: RenderResult, frame: int) -> None:
        if self.scene is None:
            self.scene = result.scene.scene
        k = result.shot
        assert k is not None
        t = self.shots.setdefault(k, ShotTotals())
        t.frames.append(frame)
        s: Any = result.stats
        for name in ("uploads", "reuses", "releases"):
            acc = getattr(t, name)
            for kind, n in getattr(s, name, {}).items():
                acc[kind] = acc.get(kind, 0) + n
        if result.released is not None:
            acc = t.released_at_start or {}
            for kind, n in result.released.items():
                acc[kind] = acc.get(kind, 0) + n
            t.released_at_start = acc

    def lines(self) -> list[str]:
        out = []
        assert self.scene is not None or not self.shots
        for k in sorted(self.shots):
            t = self.shots[k]
            fr = sorted(t.frames)
            span = f"frame {fr[0]}" if len(fr) == 1 else f"frames {fr[0]} to {fr[-1]}"
            name = label(self.scene, k) if self.scene is not None else str(k + 1)
            head = f"shot {k + 1}" + (f" ({name})" if name != str(k + 1) else "")
            rel = t.released_at_start
            if rel is None:
                freed = "nothing released at its start"
            else:
                gpu = f"meshes {rel.get('meshes', 0)}, textures {rel.get('textures', 0)}"
                cpu = f"meshes {rel.get('cpu_meshes', 0)}, images {rel.get('cpu_images', 0)}"
                freed = f"released at its start: GPU {gpu}; CPU copies {cpu}"
            out.append(f"{head:<10} {len(fr)} frames ({span}); {freed}")
            for kind in KINDS:
                out.append(f"  {kind:<10} uploaded {t.uploads.get(kind, 0)}, reused {t.reuses.get(kind, 0)}, "
                           f"released {t.releases.get(kind, 0)}")
        return out


def shot_stats_lines(stats: object) -> list[str]:
    """The per-shot ``--stats`` lines of a :class:`ShotStats`."""
    assert isinstance(stats, ShotStats)
    return stats.lines()


__all__ = ["ShotStats", "check_shots", "fps_of", "label", "lengths", "locate", "render_shot", "resolve_shot",
           "shot_keys", "shot_length", "shot_option", "shot_scene", "shot_stats_lines", "starts", "total_frames"]
