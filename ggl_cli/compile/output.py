"""Stage 5, building passes: the main colour pass into ``main`` (linear RGBA32F with the
output's MSAA samples and a depth buffer), then the output pass, a full-screen triangle that
resolves MSAA in linear light and encodes to 8 bits (sRGB curve or plain clamp) into
``output``, the target read back. Passes that producers add run before the main pass."""

from __future__ import annotations

from ..renderlist import (
    DrawItem,
    Pass,
    PassData,
    ProgramKey,
    RenderList,
    Target,
    TargetDesc,
    TargetRef,
    TextureBinding,
    fullscreen_item,
    image_keys,
)
from . import batching, fog
from .builder import FrameBuilder
from .lights import light_set

MAIN = "main"
OUTPUT = "output"


def encode_program(samples: int, color_space: str) -> ProgramKey:
    defines: list[tuple[str, str]] = []
    if samples > 1:
        defines.append(("SAMPLES", str(samples)))
    if color_space == "srgb":
        defines.append(("SRGB", "1"))
    return ProgramKey("encode", tuple(defines))


def build(b: FrameBuilder, items: list[DrawItem], culled: tuple) -> RenderList:
    inst = b.instant
    out = inst.output
    targets = [Target(MAIN, TargetDesc(out.width, out.height, color="rgba32f", depth="depth24", samples=out.samples)),
               Target(OUTPUT, TargetDesc(out.width, out.height, color="rgba8", depth=None))]
    opaque, transparent = batching.split(items)    # the producers' items (the sky) go between
    if b.transparent:                              # particles: sorted with the transparent rows
        transparent = sorted(transparent + b.transparent, key=lambda it: it.sort_key)
    all_items = (*opaque, *b.items, *transparent)
    main = Pass(name="main", target=MAIN, items=all_items,
                data=PassData(camera=b.camera, lights=light_set(inst.lights), time=inst.time,
                              fog=fog.fog_params(inst.fog), shadows=tuple(b.shadows)),
                reads=tuple(b.main_reads),
                clear_color=fog.background(inst), clear_depth=1.0)
    encode = Pass(name="output", target=OUTPUT, reads=(MAIN,),
                  items=(fullscreen_item("output", encode_program(out.samples, out.color_space),
                                         textures=(TextureBinding(0, "u_source", TargetRef(MAIN)),)),))
    meshes = {it.mesh.key for it in all_items if it.mesh is not None} | b.meshes
    textures = {k for it in all_items for t in it.textures for k in image_keys(t.source)}
    return RenderList(width=out.width, height=out.height, samples=out.samples, color_space=out.color_space,
                      passes=(*b.passes_before, main, encode), targets=(*b.targets, *targets), output=OUTPUT,
                      culled=(*culled, *b.culled), time=inst.time, frame=inst.frame,
                      meshes=tuple(sorted(meshes)), textures=tuple(sorted(textures)))
