"""Validation of a scene's ``shots:`` (called from ``schema/validate.py``): each shot's scene file
exists, is a valid scene (its own errors keep its own file:line), has no shots of its own and
the same fps; its camera name exists in that scene's ``cameras`` (did-you-mean and the list of
names on a miss); an inline camera's follow rig and framing name objects of that scene; its
length is at least one frame; ``animation.frames``/``duration`` are not given beside ``shots``."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..errors import Diagnostic, SceneError
from ..io.yamlmarks import Loc, Marks, dotted_path
from ..schema import models as m
from .shot_clip import fps_of, shot_length

#: ``validate_scene(data, marks, path, text)`` -> a parsed scene (with ``.scene``).
Validate = Callable[[Any, Marks, Path, str], Any]


def _object_names(scene: m.Scene) -> list[str]:
    return [o.name for o, _ in m.iter_objects(scene.objects) if o.name is not None]


def _read_shot_file(p: Path) -> tuple[Any, Marks, str]:
    from ..io.yamlmarks import load_yaml_with_marks
    return load_yaml_with_marks(p)


def problems(scene: m.Scene, marks: Marks, path: Path, validate: Validate) -> list[Diagnostic]:
    """Every problem of ``scene.shots`` (diagnostics of a shot's own scene file name that file);
    ``validate``: ``schema.validate.validate_scene`` (passed in: no import cycle)."""
    file = str(path)
    diags: list[Diagnostic] = []

    def add(loc: Loc, msg: str, prefer_key: bool = False) -> None:
        line, col = marks.find(loc, prefer_key=prefer_key)
        diags.append(Diagnostic(file, line, col, dotted_path(loc), msg))

    shots = scene.shots or []
    anim = scene.animation
    for key in ("frames", "duration"):
        if anim is not None and getattr(anim, key) is not None:
            add(("animation", key), f"a scene with shots takes its length from them (each shot's frames or "
                f"duration): remove animation.{key}", prefer_key=True)
    fps = fps_of(scene)
    from ..assets.files import asset_path_problem
    from ..io.paths import resolve_relative
    from ..schema.error_map import suggest
    parsed_files: dict[Path, m.Scene | None] = {}
    names: dict[str, int] = {}
    total = 0
    for i, shot in enumerate(shots):
        here: Loc = ("shots", i)
        if shot.name is not None:
            if shot.name in names:
                add(here + ("name",), f"duplicate shot name '{shot.name}' (first used at shots[{names[shot.name]}])")
            else:
                names[shot.name] = i
        n = shot_length(shot, fps)
        total += n
        if n < 1:
            add(here + ("duration",), f"duration {shot.duration:g} s is less than one frame at {fps:g} fps")
        target: m.Scene = scene
        where = "this scene"
        if shot.scene is not None:
            where = shot.scene
            p = resolve_relative(path.parent, shot.scene)
            if p not in parsed_files:
                parsed_files[p] = None
                problem = asset_path_problem(p, "scene")
                if problem:
                    add(here + ("scene",), problem)
                    continue
                try:
                    data, sub_marks, text = _read_shot_file(p)
                    if isinstance(data, dict) and "shots" in data:
                        add(here + ("scene",), f"{shot.scene} has shots itself: a shot's scene must be "
                            f"a scene without shots")
                        continue
                    parsed_files[p] = validate(data, sub_marks, p, text).scene
                except SceneError as exc:
                    diags.extend(exc.diagnostics)        # at the shot scene's own file:line
                    continue
            sub = parsed_files[p]
            if sub is None:                              # reported at its first shot
                continue
            target = sub
            if target.animation is not None and float(target.animation.fps) != fps:
                add(here + ("scene",), f"{shot.scene} runs at {target.animation.fps:g} fps, this scene at "
                    f"{fps:g}: a shot's scene must have the same animation.fps")
        cam = shot.camera
        objects = _object_names(target)
        if isinstance(cam, str):
            if cam not in target.cameras:
                known = ", ".join(sorted(target.cameras)) or "none defined"
                add(here + ("camera",), f"unknown camera '{cam}'{suggest(cam, target.cameras)} "
                    f"(cameras of {where}: {known})")
        elif cam is not None:
            wanted: list[tuple[str, Loc, str]] = []
            if cam.rig is not None and cam.rig.type == "follow":
                wanted.append((cam.rig.object, here + ("camera", "rig", "object"), "follow rig"))
            if isinstance(cam.frame, list):
                wanted += [(o, here + ("camera", "frame", j), "frame") for j, o in enumerate(cam.frame)]
            for obj, loc, what in wanted:
                if obj not in objects:
                    add(loc, f"{what}: unknown object '{obj}'{suggest(obj, objects)} "
                        f"(named objects of {where}: {', '.join(sorted(objects)) or 'none'})")
    if total > m.MAX_FRAMES:
        add(("shots",), f"the shots add up to {total:,} frames (at most {m.MAX_FRAMES:,})", prefer_key=True)
    return diags
