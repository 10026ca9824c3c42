"""A model file as the scene (CONTRACT.md "A model file as the scene"): ``ggl render MODEL``.

:func:`model_scene_text` writes the scene ggl uses for a model file with no scene file: the
model as the one object, framed (``frame: all``) from a three-quarter view above its front
right, ``shading: pbr`` in a neutral studio (the bundled studio HDR as environment light and
background) with one key light, ``pbr_neutral`` tone mapping, 640x480 unless ``size``
says otherwise, and, when ``animate`` (the output is a video or a folder) and the file has
animations, its animation 0 played once over the clip. The text is real YAML the user can
save and edit (``ggl render MODEL --print-scene``); paths in it are absolute.

The camera's near and far planes follow the model's size (read once here), so a part in
millimetres and a building in metres both fit.
"""

from __future__ import annotations

import math
from pathlib import Path

from ..resources_path import studio_hdr

DEFAULT_SIZE = (640, 480)
#: the view direction (from the model's centre towards the camera)
VIEW_FROM = (0.55, 0.45, 1.0)


#: how the main process tells its workers (``--jobs``) the model scene's options: "WxH:animate"
OPTIONS_ENV = "GGL_MODEL_SCENE"


def parse_size(text: str | None) -> tuple[int, int] | None:
    """``--size WxH``: (width, height); OptionError when malformed or out of range."""
    if text is None:
        return None
    from ..errors import OptionError
    from ..schema.models import MAX_DIMENSION
    parts = text.lower().split("x")
    try:
        w, h = (int(p) for p in parts)
    except ValueError:
        raise OptionError(f"--size {text!r}: give WIDTHxHEIGHT in pixels, e.g. 1280x720") from None
    if not (1 <= w <= MAX_DIMENSION and 1 <= h <= MAX_DIMENSION):
        raise OptionError(f"--size {text!r}: width and height must be 1 to {MAX_DIMENSION}")
    return w, h


def set_model_options(size: str | None, animate: bool, views: int = 1) -> None:
    """Remember the model scene's options for this process and the workers it starts."""
    import os
    parsed = parse_size(size) or DEFAULT_SIZE
    os.environ[OPTIONS_ENV] = f"{parsed[0]}x{parsed[1]}:{int(animate)}:{int(views)}"


def model_options() -> tuple[tuple[int, int] | None, bool, int]:
    import os
    text = os.environ.get(OPTIONS_ENV)
    if not text:
        return None, False, 1
    try:
        dims, anim, views = text.split(":")
        w, h = (int(x) for x in dims.split("x"))
        return (w, h), anim == "1", max(1, int(views))
    except ValueError:
        return None, False, 1


def is_model_file(path: str | Path) -> bool:
    """``path`` names a model file (not a YAML scene)."""
    from ..assets.registry_names import MODEL_EXTENSIONS
    return Path(str(path)).suffix.lower() in MODEL_EXTENSIONS


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _model_extent(path: Path) -> tuple[tuple[float, float, float], float, float]:
    """(box centre, bounding radius, first animation's duration or 0) of the model file."""
    from ..assets.library import AssetLibrary
    from ..errors import Warnings
    lib = AssetLibrary(warnings=Warnings())
    key = lib.mesh_key(str(path), path.parent)
    if path.suffix.lower() in (".gltf", ".glb"):
        from ..compile.models import standin
        from ..schema.models import SceneObject
        doc = lib.gltf(key)
        box = standin(lib, key, SceneObject(mesh=str(path)))
        duration = doc.animations[0].duration if doc.animations else 0.0
        centre, radius = box.bounding_sphere()
        return (float(centre[0]), float(centre[1]), float(centre[2])), float(radius), duration
    mesh = lib.mesh(key)
    centre, radius = mesh.bounding_sphere()
    return (float(centre[0]), float(centre[1]), float(centre[2])), float(radius), 0.0


def model_scene_text(path: str | Path, size: tuple[int, int] | None = None, animate: bool = False,
                     views: int = 1) -> str:
    """The scene (YAML text) for model file ``path``; ``views`` > 1: a turntable of that many
    views (frame k turns the model by 360 k / views degrees about +Y), the golden frames of
    ``ggl test --views``."""
    p = Path(path).resolve()
    if size is None and not animate and views == 1:
        size, animate, views = model_options()
    w, h = size or DEFAULT_SIZE
    centre, radius, duration = _model_extent(p)
    r = radius if radius > 0 and math.isfinite(radius) else 1.0
    d = math.sqrt(sum(c * c for c in VIEW_FROM))
    eye = [centre[i] + 3.0 * r * VIEW_FROM[i] / d for i in range(3)]
    near, far = max(r * 1e-3, 1e-6), r * 100.0
    fmt = "[" + ", ".join(f"{c:.6g}" for c in eye) + "]"
    target = "[" + ", ".join(f"{c:.6g}" for c in centre) + "]"
    lines = [
        f"# The scene ggl uses for {p.name} (ggl render {p.name}): save it and edit.",
        "ggl: 1",
        f"output: {{width: {w}, height: {h}, tone_mapping: pbr_neutral}}",
        f"camera: {{position: {fmt}, target: {target}, fov: 40, near: {near:.6g}, far: {far:.6g}, frame: all}}",
        f"environment: {{source: {_quote(str(studio_hdr()))}, intensity: 1, background: true}}",
        "lights:",
        "  - {type: directional, direction: [-0.6, -1.0, -0.5], intensity: 3.14}",
        "objects:",
    ]
    obj = f"  - {{name: model, mesh: {_quote(str(p))}"          # glTF: pbr by default (and its unlit materials)
    if p.suffix.lower() not in (".gltf", ".glb"):
        obj += ", shading: pbr"
    if animate and duration > 0:
        obj += ", clip: 0"
    lines.append(obj + "}")
    if views > 1:
        lines.append(f"animation: {{fps: 1, frames: {views}, tracks: [{{target: objects.model.rotation, "
                     f"keys: [[0, [0, 0, 0]], [{views}, [0, 360, 0]]]}}]}}")
        lines.append("test: {frames: [" + ", ".join(str(k) for k in range(views)) + "]}")
    elif animate and duration > 0:
        lines.append(f"animation: {{fps: 24, duration: {max(duration, 1.0 / 24):.6g}}}")
    return "\n".join(lines) + "\n"
