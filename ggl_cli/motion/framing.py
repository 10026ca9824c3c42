"""Auto-framing (CONTRACT.md, "Auto-framing and fit"): ``camera: {frame: all}`` (or a list of
object names) moves the camera so the objects fill the view.

1. The objects' world bounding spheres, exactly as the objects producer culls them (fit
   included: :func:`ggl_cli.compile.objects.placement`). A named object brings its children
   (its whole subtree); ``all`` is every object (not the ground, the sky or particles).
2. One sphere around them: centred on the centre of their spheres' bounding box, with the
   radius that reaches the farthest one (deterministic: the file's order does not matter).
   Nothing to frame: a sphere of radius 1 at the camera's target.
3. The view direction: from ``position`` to ``target`` when the camera has a position (or a
   rig, which sets both: the rig gives the direction, framing the distance); otherwise
   :data:`DEFAULT_DIRECTION`, a three-quarter view from the front, right and above.
4. Perspective: the camera sits on that direction, aimed at the sphere's centre, at the
   distance ``d = R / sin(h)`` where ``R = radius * frame_margin`` and ``h`` is the smaller
   of the half vertical fov and the half horizontal fov (from the output's aspect), so the
   sphere's silhouette touches the narrower pair of edges when ``frame_margin`` is 1.
   Orthographic: ``ortho_height`` becomes ``2R`` (``2R / aspect`` when the view is taller
   than wide) and the camera sits ``2R + near`` from the centre.
5. ``near`` and ``far`` are kept, except that ``near`` shrinks to half the gap in front of
   the sphere when it would cut into it, and ``far`` grows to ``1.01 * (d + radius)`` when
   it would.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..schema import models as m
from .rigs import VERTICAL, up_for

#: The view direction of a framed camera without a position: looking left, down and into
#: the screen (-Z), i.e. from the front-right-above of the objects.
DEFAULT_DIRECTION = tuple(float(x) for x in np.array([-0.6, -0.45, -1.0]) / np.linalg.norm([-0.6, -0.45, -1.0]))


def subtree(parents: np.ndarray, roots: list[int]) -> np.ndarray:
    """(n,) bool: the objects ``roots`` and their descendants (pre-order: parents first)."""
    keep = np.zeros(len(parents), bool)
    keep[roots] = True
    for i in range(len(parents)):
        if parents[i] >= 0 and keep[parents[i]]:
            keep[i] = True
    return keep


def enclosing_sphere(spheres: np.ndarray) -> tuple[np.ndarray, float]:
    """(centre, radius) of a sphere around ``spheres`` (k, 4): the centre of their bounding
    box, the radius to the farthest surface."""
    sp = np.asarray(spheres, np.float64).reshape(-1, 4)
    lo = (sp[:, :3] - sp[:, 3:]).min(axis=0)
    hi = (sp[:, :3] + sp[:, 3:]).max(axis=0)
    centre = (lo + hi) * 0.5
    radius = float((np.linalg.norm(sp[:, :3] - centre, axis=1) + sp[:, 3]).max())
    return centre, radius


def framed_camera(camera: m.Camera, centre, radius: float, aspect: float) -> m.Camera:
    """``camera`` moved along its view direction (see the module) so the sphere fills the view."""
    centre = np.asarray(centre, np.float64)
    radius = max(float(radius), 0.0)
    if camera.position is not None:
        d = np.asarray(camera.target, np.float64) - np.asarray(camera.position, np.float64)
        direction = d / np.linalg.norm(d)
    else:
        direction = np.asarray(DEFAULT_DIRECTION)
    r = radius * camera.frame_margin
    if r <= 0:                     # a point (an empty model, one vertex): a small sphere about it that
        r = 1e-3 * max(1.0, float(np.linalg.norm(centre)))     # float32 matrices still resolve
    update: dict = {}
    if camera.type == "perspective":
        half_v = math.radians(camera.fov) / 2
        half_h = math.atan(math.tan(half_v) * aspect)
        dist = r / math.sin(min(half_v, half_h))
    else:
        update["ortho_height"] = 2 * r * max(1.0, 1.0 / aspect)
        dist = 2 * r + camera.near
    near, far = camera.near, camera.far
    gap = dist - radius
    if near >= gap:
        near = gap * 0.5
    if far <= dist + radius:
        far = (dist + radius) * 1.01
    position = centre - direction * dist
    update.update(position=(float(position[0]), float(position[1]), float(position[2])),
                  target=(float(centre[0]), float(centre[1]), float(centre[2])), near=near, far=far)
    up = np.asarray(camera.up, np.float64)
    if np.linalg.norm(np.cross(direction, up)) < VERTICAL * np.linalg.norm(up):
        update["up"] = tuple(float(x) for x in up_for(direction))
    return camera.model_copy(update=update)


def _roots(parsed, table, names) -> list[int]:
    index = {n: i for i, n in enumerate(table.names)}
    out = []
    for k, name in enumerate(names):
        if name not in index:
            from ..errors import Diagnostic, SceneError
            from ..schema.error_map import suggest
            line, col = parsed.marks.find(("camera", "frame", k))
            raise SceneError(Diagnostic(str(parsed.path), line, col, f"camera.frame[{k}]",
                                        f"no object named '{name}'{suggest(name, table.names)}"))
        out.append(index[name])
    return out


def frame_instant(inst, parsed, library):
    """The :class:`~ggl_cli.compile.evaluate.Instant` with its camera framed (``camera.frame``
    set); unchanged otherwise."""
    cam = inst.camera
    if cam.frame is None:
        return inst
    table = inst.objects
    if len(table):
        from ..compile.objects import placement
        spheres = placement(parsed, library, table, inst.time).spheres
        if cam.frame != "all":
            from ..compile.nodes import node_spheres, split_node_ref
            refs = {name: split_node_ref(table, name) for name in cam.frame}
            plain = [name for name in cam.frame if refs[name] is None]
            parts = [spheres[subtree(table.parents, _roots(parsed, table, plain))]] if plain else []
            parts += [node_spheres(parsed, library, inst, ref) for ref in refs.values() if ref is not None]
            spheres = np.concatenate(parts, axis=0) if parts else np.zeros((0, 4))
    else:
        spheres = np.zeros((0, 4))
        if cam.frame != "all":
            _roots(parsed, table, cam.frame)
    if len(spheres):
        centre, radius = enclosing_sphere(spheres)
    else:
        centre, radius = np.asarray(cam.target, np.float64), 1.0
    out = inst.output
    return replace(inst, camera=framed_camera(cam, centre, radius, out.width / out.height))
