"""Stage 7: offscreen views (CONTRACT.md "Composition"): ``targets:`` and ``insets:``.

Each view is the scene seen by a named camera (``cameras:``) at its own size: the instant
with that camera and output size (:func:`view_instant`), compiled through stages 3 to 6
again (``frame.compile_view``, handed to :func:`produce`; its targets and passes named with a
prefix), then

* a **target** ``T``: its colour pass into ``view:T.msaa`` (linear RGBA32F, the target's
  samples, depth) and a resolve pass (the output pass's shader without the sRGB curve) into
  ``target:T`` (linear RGBA16F, mipmapped after each frame's resolve, so a material sampling
  it minified filters trilinearly). Materials with ``texture: "target:T"`` sample it
  (``materials.target_name``). Targets run before the passes that sample them, in dependency
  order; a target whose camera sees (after culling) an object textured with that same target,
  directly or through other targets, is a :class:`SceneError` naming the cycle at its
  ``targets.<name>`` line. Only the targets that the main view or an inset sample (directly
  or through others) are rendered; every declared target is checked for cycles.
* an **inset** ``i``: its colour pass into ``inset<i>.main`` and the output encode into
  ``inset<i>`` (8-bit, the output's colour space), so the rectangle holds exactly the image
  the camera would give as a still of the rect's size; then, after the output pass, its border
  (a clear of the rect grown by the border's width) and a texel-exact copy into the output at
  the rect (``composite`` with ``EXACT``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from itertools import pairwise

from ..errors import Diagnostic, SceneError
from ..renderlist import (
    DrawItem,
    Pass,
    ProgramKey,
    Target,
    TargetDesc,
    TargetRef,
    TextureBinding,
    fullscreen_item,
)
from ..schema import models as m
from .builder import FrameBuilder
from .evaluate import Instant
from .materials import target_name
from .output import OUTPUT, encode_item, encode_program, scene_pass
from .overlay import encode_color

TARGET_PREFIX = "target:"     # the resolved image of target T is "target:T"; its own passes "view:T...."


def _named(scene: m.Scene, name: str) -> m.Camera:
    """A named camera: one of ``cameras:``, else a glTF file's (resolved by :func:`view_instant`)."""
    cam = scene.cameras.get(name)
    return cam if cam is not None else m.Camera(use=name)


def view_instant(b: FrameBuilder, camera: m.Camera, width: int, height: int, samples: int,
                 background) -> Instant:
    """The main view's instant seen by ``camera`` (its rig placed, its framing applied) at
    ``width`` x ``height`` with ``samples`` and ``background``."""
    inst = b.instant
    if camera.use is not None:
        from .gltf_cameras import resolve
        camera = resolve(camera, b.parsed, b.library, inst.time)
    if camera.rig is not None:
        from ..motion.rigs import camera_at
        from .nodes import frame_reader
        camera = camera_at(camera, inst.time, b.parsed.scene.animation, inst.objects,
                           frame_reader(b.parsed, b.library, inst))
    output = inst.output.model_copy(update={"width": width, "height": height, "samples": samples,
                                            "background": inst.output.background if background is None
                                            else background})
    view = replace(inst, camera=camera, output=output)
    if camera.frame is not None:
        from ..motion.framing import frame_instant
        view = frame_instant(view, b.parsed, b.library)
    return view


def _all_items(b: FrameBuilder, items: list[DrawItem]) -> list[DrawItem]:
    return [*items, *b.items, *b.transparent]


def sampled_targets(b: FrameBuilder, items: list[DrawItem]) -> dict[str, str]:
    """The offscreen targets (scene names) the view's items sample, each with the first
    object that samples it."""
    out: dict[str, str] = {}
    for it in _all_items(b, items):
        for t in it.textures:
            src = t.source
            if isinstance(src, TargetRef) and src.target.startswith(TARGET_PREFIX):
                out.setdefault(src.target[len(TARGET_PREFIX):], it.names[0])
    return out


def _error(b: FrameBuilder, loc: tuple, message: str) -> SceneError:
    line, col = b.parsed.marks.find(loc, prefer_key=True)
    return SceneError(Diagnostic(str(b.parsed.path), line, col, ".".join(str(x) for x in loc), message))


#: ``frame.compile_view``: stages 3 to 6 of one view (passed in: frame.py imports this module).
CompileView = Callable[..., tuple[FrameBuilder, list[DrawItem], tuple]]


def _compile(b: FrameBuilder, compile_view: CompileView, camera: m.Camera, width: int, height: int,
             samples: int, background, prefix: str) -> tuple[FrameBuilder, list[DrawItem]]:
    inst = view_instant(b, camera, width, height, samples, background)
    vb, items, _culled = compile_view(b.parsed, b.library, inst, prefix=prefix)
    return vb, items


View = tuple[FrameBuilder, list[DrawItem]]


def _target_views(b: FrameBuilder, compile_view: CompileView) -> tuple[list[str], dict[str, View],
                                                                       dict[str, dict[str, str]]]:
    """Every declared target compiled, in dependency order (what a target samples first), and
    what each samples; a cycle is a scene error."""
    scene = b.parsed.scene
    out = b.instant.output
    views: dict[str, View] = {}
    deps: dict[str, dict[str, str]] = {}
    order: list[str] = []
    visiting: list[str] = []

    def visit(name: str) -> None:
        if name in views and name not in visiting:
            return
        if name in visiting:
            cycle = [*visiting[visiting.index(name):], name]
            steps = "; ".join(f"the camera '{scene.targets[a].camera}' of '{a}' sees '{deps[a][c]}', "
                              f"textured with target:{c}" for a, c in pairwise(cycle))
            raise _error(b, ("targets", name), f"target cycle {' -> '.join(cycle)}: {steps} "
                         f"(a target cannot show itself; move its camera or the object)")
        t = scene.targets[name]
        samples = t.samples if t.samples is not None else out.samples
        visiting.append(name)
        vb, items = _compile(b, compile_view, _named(scene, t.camera), t.width, t.height, samples, t.background,
                             f"view:{name}.")
        views[name] = (vb, items)
        deps[name] = sampled_targets(vb, items)
        for dep in deps[name]:
            visit(dep)
        visiting.pop()
        order.append(name)

    for name in scene.targets:
        visit(name)
    return order, views, deps


def _add_view(b: FrameBuilder, vb: FrameBuilder, items: list[DrawItem], name: str, color_target: str,
              desc: TargetDesc, passes: list[Pass]) -> None:
    """The view's own shadow targets and passes, its colour target and pass, into ``passes``."""
    b.targets.extend(vb.targets)
    b.targets.append(Target(color_target, desc))
    b.meshes |= vb.meshes
    passes.extend(vb.passes_before)
    passes.append(scene_pass(vb, items, name, color_target))


def produce(b: FrameBuilder, items: list[DrawItem], compile_view: CompileView) -> None:
    """Add the passes of the targets that are sampled and of the insets to ``b``; ``compile_view``
    compiles a view (``frame.compile_view``)."""
    scene = b.parsed.scene
    out = b.instant.output
    order, views, deps = _target_views(b, compile_view) if scene.targets else ([], {}, {})

    insets = []
    for i, inset in enumerate(scene.insets):
        x, y, w, h = inset.rect
        vb, vitems = _compile(b, compile_view, _named(scene, inset.camera), w, h, out.samples, inset.background,
                              f"inset{i}.")
        insets.append((i, inset, vb, vitems))

    needed: set[str] = set()
    todo = list(sampled_targets(b, items)) + [t for _i, _s, vb, vi in insets for t in sampled_targets(vb, vi)]
    while todo:
        name = todo.pop()
        if name not in needed:
            needed.add(name)
            todo.extend(deps[name])
    for name in order:
        if name not in needed:
            continue
        vb, vitems = views[name]
        inst = vb.instant.output
        msaa = f"view:{name}.msaa"
        resolved = target_name(name)
        _add_view(b, vb, vitems, resolved, msaa,
                  TargetDesc(inst.width, inst.height, color="rgba32f", depth="depth24", samples=inst.samples),
                  b.passes_before)
        b.targets.append(Target(resolved, TargetDesc(inst.width, inst.height, color="rgba16f", depth=None,
                                                     mipmaps=True)))
        b.passes_before.append(Pass(
            name=f"{resolved}.resolve", target=resolved, reads=(msaa,),
            items=(fullscreen_item(resolved, encode_program(inst.samples, "linear"),
                                   textures=(TextureBinding(0, "u_source", TargetRef(msaa)),)),)))

    for i, inset, vb, vitems in insets:
        x, y, w, h = inset.rect
        prefix = f"inset{i}"
        main, encoded = f"{prefix}.main", prefix
        _add_view(b, vb, vitems, prefix, main,
                  TargetDesc(w, h, color="rgba32f", depth="depth24", samples=out.samples), b.passes_after)
        b.targets.append(Target(encoded, TargetDesc(w, h, color="rgba8", depth=None)))
        b.passes_after.append(Pass(
            name=f"{prefix}.encode", target=encoded, reads=(main,),
            items=(encode_item(prefix, main, out),)))      # tone mapped and exposed like the frame
        gl_y = out.height - y - h                  # the rect from the bottom-left (GL)
        if inset.border is not None:
            bw = inset.border.width
            x0, y0 = max(0, x - bw), max(0, gl_y - bw)
            x1, y1 = min(out.width, x + w + bw), min(out.height, gl_y + h + bw)
            b.passes_after.append(Pass(name=f"{prefix}.border", target=OUTPUT, items=(),
                                       clear_color=tuple(k / 255.0 for k in   # a clear stores k exactly
                                                         encode_color(inset.border.color, out.color_space)),
                                       clear_rect=(x0, y0, x1 - x0, y1 - y0)))
        b.passes_after.append(Pass(
            name=f"{prefix}.composite", target=OUTPUT, reads=(encoded,), viewport=(x, gl_y, w, h),
            items=(fullscreen_item(prefix, ProgramKey("composite", (("EXACT", "1"),)),
                                   textures=(TextureBinding(0, "u_source", TargetRef(encoded)),),
                                   uniforms=(("u_origin", (x, gl_y)), ("u_tint", (1.0, 1.0, 1.0)))),)))

