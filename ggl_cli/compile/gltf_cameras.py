"""A glTF file's cameras as named cameras (CONTRACT.md "Model files"): ``<object>/<camera>``,
the camera's name in the file or its index, for shots, targets, insets and the main camera
(``camera: {use: helmet/0}``).

The camera is placed where its node is at the instant (the object's matrix times the node's
world matrix, the object's clip applied): it looks along the node's -Z with the node's +Y
up. A perspective camera keeps its ``yfov`` and draws at the output's (or the view's) aspect
ratio; a file's ``aspectRatio`` is not forced on the image, as the glTF Sample Viewer draws at
its canvas's aspect. ``zfar`` absent (an infinite projection) becomes a far plane 10^5
times ``znear``. An orthographic camera's ``ymag`` is half the view's height.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import Diagnostic, SceneError
from ..schema import models as m


def split_name(name: str) -> tuple[str, str] | None:
    """(object, camera) of a ``<object>/<camera>`` name, None for a plain name."""
    if "/" not in name:
        return None
    obj, cam = name.rsplit("/", 1)
    return (obj, cam) if obj and cam else None


def file_camera(parsed, library, name: str, t: float) -> m.Camera:
    """The camera ``<object>/<camera>`` at scene time ``t`` as a scene camera."""
    from .evaluate import collect
    from .models import is_model, model_info, model_pose
    from .objects import placement
    parts = split_name(name)
    table = collect(parsed)
    index = {n: i for i, n in enumerate(table.names)}

    def fail(message: str) -> SceneError:
        return SceneError(Diagnostic(str(parsed.path), 0, 0, "", f"camera '{name}': {message}"))

    if parts is None or parts[0] not in index or not is_model(table.objects[index[parts[0]]]):
        raise fail("not a camera of a glTF object (write <object>/<camera name or index>)")
    i = index[parts[0]]
    obj = table.objects[i]
    p = placement(parsed, library, table, t)
    key = p.mesh_keys[int(table.kind_index[i])]
    info = model_info(parsed, library, obj, key)
    doc = info.doc
    want = parts[1]
    cam_index = None
    for k, c in enumerate(doc.cameras):
        if c.name == want:
            cam_index = k
            break
    if cam_index is None and want.isdigit() and int(want) < len(doc.cameras):
        cam_index = int(want)
    if cam_index is None:
        known = ", ".join(c.name or str(k) for k, c in enumerate(doc.cameras)) or "none"
        raise fail(f"{doc.path} has no such camera (cameras: {known})")
    nodes = [n for n, node in enumerate(doc.nodes) if node.camera == cam_index]
    ps = model_pose(info, obj, t)
    drawn = [n for n in ps.order if n in set(nodes)]
    if not drawn:
        raise fail(f"no node of {doc.path}'s scene holds camera {cam_index}")
    w = p.frames[i] @ ps.world[drawn[0]]       # the object's frame (no fit: cameras keep their place)
    eye = w[:3, 3]
    forward = w[:3, :3] @ np.array([0.0, 0.0, -1.0])
    up = w[:3, :3] @ np.array([0.0, 1.0, 0.0])
    forward = forward / max(float(np.linalg.norm(forward)), 1e-30)
    up = up / max(float(np.linalg.norm(up)), 1e-30)
    c = doc.cameras[cam_index]
    near = float(c.znear)
    far = float(c.zfar) if c.zfar is not None else near * 1e5
    common = {"position": tuple(float(x) for x in eye), "target": tuple(float(x) for x in eye + forward),
              "up": tuple(float(x) for x in up), "near": near, "far": max(far, near * 1.0001)}
    if c.type == "orthographic":
        return m.Camera(type="orthographic", ortho_height=2.0 * abs(float(c.ymag)), **common)
    return m.Camera(type="perspective", fov=min(179.0, math.degrees(float(c.yfov))), **common)


def resolve(camera: m.Camera, parsed, library, t: float) -> m.Camera:
    """``camera`` with its ``use`` resolved: a named camera (``cameras:``) or a file's camera."""
    if camera.use is None:
        return camera
    named = parsed.scene.cameras.get(camera.use)
    if named is not None:
        return named
    return file_camera(parsed, library, camera.use, t)
