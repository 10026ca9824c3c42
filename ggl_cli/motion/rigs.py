"""Camera rigs (CONTRACT.md, "Animation and sequences"): the camera's position, target and up
at time ``t`` from ``camera.rig``.

- ``orbit``: angle ``a = start + 360 * turns * t / clip_seconds`` degrees, position
  ``target + (radius sin a, height, radius cos a)`` (right-handed about +Y: 0 is on +Z,
  90 on +X), looking at ``target``.
- ``path``: constant speed by arc length. Open: at frame ``i`` of ``N`` the camera has
  covered ``i / (N - 1)`` of the length (time ``t`` covers ``t / ((N - 1) / fps)``, held at 1;
  one frame: the first point). Closed: ``t / clip_seconds`` of the loop (the segment from the
  last point back to the first included), wrapping, so the frame after the last is the
  first point again. Looks along the segment it is on (at a corner, the next one; at the end
  of an open path, the last one), or at ``target`` when given.
- ``follow``: at ``offset`` in the object's world frame (its position and rotation, the scale
  removed), looking at ``look_offset`` in that frame.
- ``first_person``: at ``position``, looking along ``yaw`` (0 down -Z, 90 down -X) and
  ``pitch`` (up from the horizon).

``up`` is +Y; where the view direction is within about 0.06 degrees of +-Y it is the rig's
horizontal heading instead (``-Z`` looking down, ``+Z`` looking up when there is none), so a
camera never has an up parallel to its view. Without ``animation`` the clip is 1 second and
has 1 frame. Without a rig the camera is returned unchanged.
"""

from __future__ import annotations

import math

import numpy as np

from ..schema import models as m

#: Sine of the angle to +-Y below which the view counts as vertical (``up`` then falls back).
VERTICAL = 1e-3
_Y = np.array([0.0, 1.0, 0.0])


def _vec(v) -> np.ndarray:
    return np.asarray(v, np.float64).reshape(3)


def _tuple(v: np.ndarray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def up_for(direction, heading=None) -> np.ndarray:
    """+Y, or, where ``direction`` is (nearly) vertical, ``heading`` (a horizontal direction
    the camera faces; ``-Z`` looking down and ``+Z`` looking up when None or vertical itself)."""
    d = _vec(direction)
    n = float(np.linalg.norm(d))
    if n == 0 or np.linalg.norm(np.cross(d / n, _Y)) >= VERTICAL:
        return _Y.copy()
    if heading is not None:
        h = _vec(heading) * np.array([1.0, 0.0, 1.0])
        hn = float(np.linalg.norm(h))
        if hn > 1e-12:
            return h / hn
    return np.array([0.0, 0.0, -1.0 if d[1] < 0 else 1.0])


def _clip(animation: m.Animation | None) -> tuple[float, int, float]:
    """(clip seconds, frame count, fps)."""
    if animation is None:
        return 1.0, 1, 24.0
    return animation.clip_seconds, animation.frame_count, animation.fps


def orbit(rig: m.OrbitRig, t: float, animation: m.Animation | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    clip, _, _ = _clip(animation)
    a = math.radians(rig.start + 360.0 * rig.turns * t / clip)
    target = _vec(rig.target)
    offset = np.array([rig.radius * math.sin(a), rig.height, rig.radius * math.cos(a)])
    return target + offset, target, up_for(-offset, -offset)


def path_fraction(rig: m.PathRig, t: float, animation: m.Animation | None) -> float:
    """How far along the path (0..1 of its length) the camera is at ``t``."""
    clip, frames, fps = _clip(animation)
    if rig.closed:
        u = t / clip
        return u - math.floor(u)
    if frames <= 1:
        return 0.0
    return min(max(t / ((frames - 1) / fps), 0.0), 1.0)


def path_point(points, closed: bool, u: float) -> tuple[np.ndarray, np.ndarray]:
    """(position, unit direction of motion) at fraction ``u`` of the polyline's length.

    The direction is that of the segment the point lies on: at a corner the next segment's,
    at the end of an open path the last one's; zero-length segments are skipped (a path of
    one repeated point looks down -Z)."""
    pts = np.asarray(points, np.float64).reshape(-1, 3)
    if closed:
        pts = np.concatenate([pts, pts[:1]])
    seg = pts[1:] - pts[:-1]
    lengths = np.linalg.norm(seg, axis=1)
    total = float(lengths.sum())
    if total <= 0:
        return pts[0].copy(), np.array([0.0, 0.0, -1.0])
    s = u * total
    ends = np.cumsum(lengths)
    k = int(np.searchsorted(ends, s, side="right"))       # the segment with start <= s < end
    k = min(k, len(seg) - 1)
    while k < len(seg) - 1 and lengths[k] == 0:           # a point repeated: the next real segment
        k += 1
    while lengths[k] == 0:                                # ... or the last real one before the end
        k -= 1
    start = float(ends[k] - lengths[k])
    f = min(max((s - start) / lengths[k], 0.0), 1.0)
    return pts[k] + f * seg[k], seg[k] / lengths[k]


def path(rig: m.PathRig, t: float, animation: m.Animation | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    pos, ahead = path_point(rig.points, rig.closed, path_fraction(rig, t, animation))
    if rig.target is not None:
        target = _vec(rig.target)
        view = target - pos
        if np.linalg.norm(view) > 1e-9:
            return pos, target, up_for(view, ahead)
    return pos, pos + ahead, up_for(ahead)


def object_frame(table, index: int) -> np.ndarray:
    """(4, 4) the object's world matrix with the scale removed (the nearest rotation: polar
    decomposition, exact when no parent scales unevenly under a rotation)."""
    from ..compile import transforms as tf
    chain = []
    i = index
    while i >= 0:
        chain.append(i)
        i = int(table.parents[i])
    world = np.eye(4)
    for j in reversed(chain):
        world = world @ tf.trs(table.position[j], table.rotation[j], table.scale[j])
    return unscaled(world)


def unscaled(world: np.ndarray) -> np.ndarray:
    """(4, 4) ``world`` with its scale removed: the nearest rotation (polar decomposition) and
    the translation."""
    u, _, vt = np.linalg.svd(world[:3, :3])
    rot = u @ vt
    if np.linalg.det(rot) < 0:          # not with positive scales; kept a rotation all the same
        u[:, -1] *= -1
        rot = u @ vt
    out = np.eye(4)
    out[:3, :3] = rot
    out[:3, 3] = world[:3, 3]
    return out


def find_object(table, name: str) -> int:
    try:
        return table.names.index(name)
    except ValueError:
        from ..errors import SceneError
        known = ", ".join(table.names[:10]) + (", ..." if len(table.names) > 10 else "")
        raise SceneError(f"camera.rig.object: no object named '{name}' (objects: {known or 'none'})") from None


def follow(rig: m.FollowRig, table, frame_of=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``frame_of(name)``: the frame of a glTF node ``<object>.<node>`` (``compile/nodes.py``)."""
    if rig.object not in table.names and frame_of is not None:
        frame = frame_of(rig.object)
    else:
        frame = object_frame(table, find_object(table, rig.object))
    rot, origin = frame[:3, :3], frame[:3, 3]
    pos = origin + rot @ _vec(rig.offset)
    target = origin + rot @ _vec(rig.look_offset)
    forward = rot @ np.array([0.0, 0.0, 1.0])         # the object's +Z: what the default offset looks along
    view = target - pos
    if np.linalg.norm(view) <= 1e-9:
        target, view = pos + forward, forward
    return pos, target, up_for(view, forward)


def first_person_direction(yaw: float, pitch: float) -> np.ndarray:
    """Unit view direction: yaw degrees about +Y (0: -Z, 90: -X), pitch degrees up."""
    y, p = math.radians(yaw), math.radians(pitch)
    return np.array([-math.sin(y) * math.cos(p), math.sin(p), -math.cos(y) * math.cos(p)])


def first_person(rig: m.FirstPersonRig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    pos = _vec(rig.position)
    d = first_person_direction(float(rig.yaw), float(rig.pitch))
    heading = first_person_direction(float(rig.yaw), 0.0)
    return pos, pos + d, up_for(d, heading)


def camera_at(camera: m.Camera, t: float, animation: m.Animation | None, table, frame_of=None) -> m.Camera:
    """``camera`` with ``position``, ``target`` and ``up`` set by its rig at time ``t``
    (seconds); ``table`` is the instant's :class:`~ggl_cli.compile.evaluate.ObjectTable`
    (the follow rig's object; a glTF node's frame comes from ``frame_of``, and without it such
    a rig is left for the compiler, which has the model). Unchanged without a rig."""
    rig = camera.rig
    if rig is None:
        return camera
    if isinstance(rig, m.FollowRig) and frame_of is None and rig.object not in table.names \
            and "." in rig.object:
        return camera
    if isinstance(rig, m.OrbitRig):
        pos, target, up = orbit(rig, t, animation)
    elif isinstance(rig, m.PathRig):
        pos, target, up = path(rig, t, animation)
    elif isinstance(rig, m.FollowRig):
        pos, target, up = follow(rig, table, frame_of)
    else:
        pos, target, up = first_person(rig)
    return camera.model_copy(update={"position": _tuple(pos), "target": _tuple(target), "up": _tuple(up)})
