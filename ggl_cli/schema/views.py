"""Semantic checks of the offscreen views (CONTRACT.md "Composition"): named cameras, ``targets:``,
``insets:`` and materials sampling ``target:<name>``. Cycles between targets depend on what
each camera sees, so they are found when a frame compiles (``compile/views.py``)."""

from __future__ import annotations

from collections.abc import Callable

from ..io.yamlmarks import Loc
from ..renderlist import TargetDesc
from . import models as m

#: GPU memory all offscreen targets of a scene may take (their multisampled colour and depth
#: and the resolved, mipmapped image: the targets ``compile/views.py`` declares).
MAX_TARGET_BYTES = 2 * 2 ** 30


def _target_bytes(t: m.RenderTarget, samples: int) -> int:
    msaa = TargetDesc(t.width, t.height, color="rgba32f", depth="depth24", samples=samples)
    resolved = TargetDesc(t.width, t.height, color="rgba16f", depth=None, mipmaps=True)
    return msaa.bytes() + resolved.bytes()


def _gib(n: int) -> str:
    return f"{n / 2 ** 30:.1f} GiB" if n >= 2 ** 30 else f"{n / 2 ** 20:.0f} MiB"


def problems(scene: m.Scene, add: Callable[..., None], check_object: Callable[[str, Loc, str], None]) -> None:
    """Report every problem with ``add(loc, message)``."""
    from .error_map import suggest
    cameras = scene.cameras

    models = {o.name for o, _ in m.iter_objects(scene.objects)
              if o.name is not None and o.mesh.lower().endswith((".gltf", ".glb"))}

    def check_camera(name: str, loc: Loc, what: str) -> None:
        if "/" in name and name.rsplit("/", 1)[0] in models:     # a glTF file's camera: checked when compiled
            return
        if name not in cameras:
            known = ", ".join(sorted(cameras)) or "none defined"
            add(loc, f"{what}: unknown camera '{name}'{suggest(name, cameras)} (cameras: {known})")

    for name, cam in cameras.items():
        if cam.rig is not None and cam.rig.type == "follow":
            check_object(cam.rig.object, ("cameras", name, "rig", "object"), "follow rig")
        if isinstance(cam.frame, list):
            for i, obj in enumerate(cam.frame):
                check_object(obj, ("cameras", name, "frame", i), "frame")

    if len(scene.targets) > m.MAX_TARGETS:
        add(("targets",), f"too many targets: {len(scene.targets)} (at most {m.MAX_TARGETS})", prefer_key=True)
    total = 0
    one_too_large = False
    for name, t in scene.targets.items():
        check_camera(t.camera, ("targets", name, "camera"), f"target '{name}'")
        samples = t.samples if t.samples is not None else scene.output.samples
        need = _target_bytes(t, samples)
        total += need
        if need > MAX_TARGET_BYTES:
            one_too_large = True
            add(("targets", name), f"target '{name}' is too large: {t.width}x{t.height} with {samples} sample(s) "
                f"needs about {_gib(need)} of GPU memory (at most {_gib(MAX_TARGET_BYTES)} for all targets): "
                f"lower its width, height or samples", prefer_key=True)
    if total > MAX_TARGET_BYTES and not one_too_large:
        add(("targets",), f"the targets together need about {_gib(total)} of GPU memory "
            f"(at most {_gib(MAX_TARGET_BYTES)}): lower their sizes or samples", prefer_key=True)

    for name, mat in scene.materials.items():
        tex = mat.texture
        if tex is not None and tex.startswith(m.TARGET_PREFIX):
            ref = tex[len(m.TARGET_PREFIX):]
            if ref not in scene.targets:
                known = ", ".join(sorted(scene.targets)) or "none defined"
                add(("materials", name, "texture"),
                    f"unknown target '{ref}'{suggest(ref, scene.targets)} (targets: {known})")

    out = scene.output
    if len(scene.insets) > m.MAX_INSETS:
        add(("insets",), f"too many insets: {len(scene.insets)} (at most {m.MAX_INSETS})", prefer_key=True)
    for i, inset in enumerate(scene.insets):
        check_camera(inset.camera, ("insets", i, "camera"), f"insets[{i}]")
        x, y, w, h = inset.rect
        if x + w > out.width or y + h > out.height:
            add(("insets", i, "rect"), f"the rect [{x}, {y}, {w}, {h}] reaches ({x + w}, {y + h}), outside the "
                f"{out.width}x{out.height} output: it must lie inside (x + width <= {out.width}, "
                f"y + height <= {out.height})")
