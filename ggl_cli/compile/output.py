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
from .overlay import layers as overlay_layers

MAIN = "main"
OUTPUT = "output"


#: ``output.tone_mapping`` -> the encode pass's ``TONEMAP`` define (none: no define, a clamp).
TONE_MAPPING = {"pbr_neutral": 1, "aces": 2, "agx": 3}


def encode_program(samples: int, color_space: str, tone_mapping: str = "none", exposure: float = 0.0) -> ProgramKey:
    """The output pass: MSAA resolve, exposure and tone mapping (CONTRACT.md), encoding. The
    defaults add no defines, so scenes without those keys keep their program (and bytes)."""
    defines: list[tuple[str, str]] = []
    if samples > 1:
        defines.append(("SAMPLES", str(samples)))
    if color_space == "srgb":
        defines.append(("SRGB", "1"))
    if exposure != 0.0:
        defines.append(("EXPOSURE", "1"))
    if tone_mapping in TONE_MAPPING:
        defines.append(("TONEMAP", str(TONE_MAPPING[tone_mapping])))
    return ProgramKey("encode", tuple(defines))


def encode_item(name: str, source: str, out) -> DrawItem:
    """The full-screen item encoding ``source`` (a linear colour target) for ``out`` (an
    ``Output``: samples, colour space, tone mapping, exposure)."""
    uniforms: tuple = (("u_exposure_scale", float(2.0 ** out.exposure)),) if out.exposure != 0.0 else ()
    return fullscreen_item(name, encode_program(out.samples, out.color_space, out.tone_mapping, out.exposure),
                           textures=(TextureBinding(0, "u_source", TargetRef(source)),), uniforms=uniforms)


def scene_pass(b: FrameBuilder, items: list[DrawItem], name: str, target: str) -> Pass:
    """The colour pass of a view: opaque items, the producers' items (the sky), then the
    transparent ones (particles sorted in), with the view's camera, lights, fog and shadows.
    It reads the shadow maps and every target its items sample (offscreen views)."""
    inst = b.instant
    opaque, transparent = batching.split(items)    # the producers' items (the sky) go between
    if b.transparent:                              # particles: sorted with the transparent rows
        transparent = sorted(transparent + b.transparent, key=lambda it: it.sort_key)
    all_items = (*opaque, *b.items, *transparent)
    sampled = {t.source.target for it in all_items for t in it.textures if isinstance(t.source, TargetRef)}
    reads = (*b.main_reads, *sorted(sampled - set(b.main_reads)))
    return Pass(name=name, target=target, items=all_items,
                data=PassData(camera=b.camera, lights=light_set(inst.lights), time=inst.time,
                              fog=fog.fog_params(inst.fog), shadows=tuple(b.shadows)),
                reads=reads, clear_color=fog.background(inst), clear_depth=1.0)


def build(b: FrameBuilder, items: list[DrawItem], culled: tuple) -> RenderList:
    inst = b.instant
    out = inst.output
    targets = [Target(MAIN, TargetDesc(out.width, out.height, color="rgba32f", depth="depth24", samples=out.samples)),
               Target(OUTPUT, TargetDesc(out.width, out.height, color="rgba8", depth=None))]
    main = scene_pass(b, items, "main", MAIN)
    encode = Pass(name="output", target=OUTPUT, reads=(MAIN,),
                  items=(encode_item("output", MAIN, out),))
    drawn = [it for p in (*b.passes_before, main, *b.passes_after) for it in p.items]
    meshes = {it.mesh.key for it in drawn if it.mesh is not None} | b.meshes
    textures = {k for it in drawn for t in it.textures for k in image_keys(t.source)}
    return RenderList(width=out.width, height=out.height, samples=out.samples, color_space=out.color_space,
                      passes=(*b.passes_before, main, encode, *b.passes_after), targets=(*b.targets, *targets),
                      output=OUTPUT, culled=(*culled, *b.culled), time=inst.time, frame=inst.frame,
                      meshes=tuple(sorted(meshes)), textures=tuple(sorted(textures)),
                      overlay=overlay_layers(b))
