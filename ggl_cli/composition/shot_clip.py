"""The numbering of a scene's ``shots:`` (CONTRACT.md "Composition"): pure functions of the
validated scene, no files, no GPU (the clip's length for the sequence planner, validation and
compile; see :mod:`.shots` for the rules)."""

from __future__ import annotations

from ..schema import models as m

#: fps of a scene without ``animation`` (as compile assumes).
DEFAULT_FPS = 24.0


def fps_of(scene: m.Scene) -> float:
    return float(scene.animation.fps) if scene.animation is not None else DEFAULT_FPS


def shot_length(shot: m.Shot, fps: float) -> int:
    """A shot's frames: ``frames``, or ``round(duration * fps)``."""
    if shot.frames is not None:
        return int(shot.frames)
    assert shot.duration is not None
    return round(shot.duration * fps)


def lengths(scene: m.Scene) -> tuple[int, ...]:
    fps = fps_of(scene)
    return tuple(shot_length(s, fps) for s in scene.shots or ())


def starts(scene: m.Scene) -> tuple[int, ...]:
    """Each shot's first global frame."""
    out, at = [], 0
    for n in lengths(scene):
        out.append(at)
        at += n
    return tuple(out)


def total_frames(scene: m.Scene) -> int:
    """Frames of a scene with shots: the shots' sum."""
    return sum(lengths(scene))


def label(scene: m.Scene, k: int) -> str:
    """Shot ``k`` (0-based) as users name it: its ``name``, or its number from 1."""
    shots = scene.shots or ()
    name = shots[k].name if 0 <= k < len(shots) else None
    return name if name is not None else str(k + 1)


def locate(scene: m.Scene, frame: int) -> tuple[int, int]:
    """Global frame ``frame`` -> (shot index, frame in that shot). Frames past the end belong to
    the last shot (as an animated scene renders frames past its clip), negative ones to the first."""
    ns = lengths(scene)
    at = 0
    for k, n in enumerate(ns):
        if frame < at + n or k == len(ns) - 1:
            return k, frame - at
        at += n
    raise ValueError("a scene without shots")
