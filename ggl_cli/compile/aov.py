"""Extra outputs (AOVs, ``--aov depth,normal,id``): one pass per requested AOV after the main
view's passes, each into its own single-sample ``rgba32f`` target with a depth buffer, so edges
are never blended and ids stay exact. ``writers/aov.py`` describes the values and encodes them.

The passes draw the main view's opaque and alpha-cutoff draw items again (same camera, same
culling, same face culling; cut-outs discard where the surface program does) with
``shaders/aov.*`` and a define per AOV (``AOV_DEPTH``, ``AOV_NORMAL``, ``AOV_ID``). The sky,
particles and transparent surfaces are not drawn: where nothing is, depth is far (1),
the normal 0, 0, 0 and the id black. They show the main camera only: insets, offscreen
targets' own views and overlay layers are not in them.

Ids: every object name of the scene (and ``ground``) gets a colour once per parsed scene
(:func:`~ggl_cli.writers.aov.id_colors`, so colours never change between frames); an
instanced item keeps one draw, its instances' colours carried in the bottom row of their
model matrices (see ``shaders/aov.vert``). ``RenderList.aovs`` names each AOV's target, which
the executor reads back as float32; ``RenderList.aov_ids`` maps the colours drawn to names.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..renderlist import (
    MAX_LIGHTS,
    DrawItem,
    Pass,
    PassData,
    ProgramKey,
    RenderList,
    RenderState,
    Target,
    TargetDesc,
    TargetRef,
)
from ..writers.aov import AOV_NAMES, color_hex, id_colors
from . import batching
from .builder import FrameBuilder

GROUND = "ground"
#: Target (and pass) of each AOV.
TARGETS = {name: f"aov.{name}" for name in AOV_NAMES}
DEFINES = {"depth": "AOV_DEPTH", "normal": "AOV_NORMAL", "id": "AOV_ID"}
#: Uniforms and textures of a cut-out surface the AOV program keeps (the alpha test's).
ALPHA_UNIFORMS = ("u_opacity", "u_alpha_cutoff", "u_alpha_weights", "u_uv_scale", "u_uv_offset")
ALPHA_TEXTURES = ("u_texture", "u_alpha_map")


def scene_colors(b: FrameBuilder, drawn: set[str]) -> dict[str, tuple[int, int, int]]:
    """Name -> id colour for every object of the scene and the ground, once per parsed scene
    (names drawn that are neither, from a later producer, join the table)."""
    memo = b.parsed.memo
    hit = memo.get("aov_ids")
    if hit is None or not drawn <= hit.keys():
        names = {*b.instant.objects.names, GROUND, *drawn, *(hit or ())}
        hit = memo["aov_ids"] = id_colors(names)
    return hit


#: what the vertex stage of a draw needs in every pass (compile/gltf_objects.py)
VERTEX_DEFINES = ("SKINNED", "JOINT_COUNT", "POINTS")
VERTEX_UNIFORMS = ("u_joints", "u_point_size")


def _program(aov: str, item: DrawItem) -> ProgramKey:
    defines = {"MAX_LIGHTS": str(MAX_LIGHTS), DEFINES[aov]: "1"}
    source = item.program.define_dict()
    for key in VERTEX_DEFINES:             # skinned meshes and points are placed as in the colour pass
        if key in source:
            defines[key] = source[key]
    if "ALPHA_CUTOFF" in source:
        defines["ALPHA_CUTOFF"] = "1"
        for key in ("HAS_TEXTURE", "HAS_ALPHA_MAP"):
            if key in source:
                defines[key] = "1"
    return ProgramKey("aov", tuple(sorted(defines.items())))


def _item(aov: str, item: DrawItem, near: float, far: float, transforms: np.ndarray | None) -> DrawItem:
    program = _program(aov, item)
    cutoff = ("ALPHA_CUTOFF", "1") in program.defines
    uniforms = tuple((n, v) for n, v in item.uniforms if n in ALPHA_UNIFORMS) if cutoff else ()
    uniforms += tuple((n, v) for n, v in item.uniforms if n in VERTEX_UNIFORMS)
    if aov == "depth":
        uniforms += (("u_near", float(near)), ("u_far", float(far)))
    textures = tuple(t for t in item.textures if t.uniform in ALPHA_TEXTURES) if cutoff else ()
    return replace(item, program=program, state=RenderState(cull=item.state.cull), uniforms=uniforms,
                   textures=textures, transforms=item.transforms if transforms is None else transforms,
                   sort_key=(batching.OPAQUE, program.defines))


def _with_ids(item: DrawItem, colors: dict[str, tuple[int, int, int]]) -> np.ndarray:
    """The item's model matrices with each instance's id colour in the bottom row."""
    t = np.array(item.transforms, np.float32)
    t[:, 3, :3] = np.array([colors[n] for n in item.names], np.float32).reshape(-1, 3)
    t.setflags(write=False)
    return t


def add(rl: RenderList, b: FrameBuilder, items: list[DrawItem], aovs: tuple[str, ...]) -> RenderList:
    """``rl`` with a pass and a target per AOV in ``aovs`` (names of ``AOV_NAMES``), drawing
    the opaque and cut-out ones of the main view's batched ``items``."""
    if not aovs:
        return rl
    opaque = [it for it in batching.split(items)[0] if it.mesh is not None and it.instance_data is None]
    cam = b.instant.camera
    out = b.instant.output
    data = PassData(camera=b.camera, time=b.instant.time)
    drawn_names = {n for it in opaque for n in it.names}
    colors = scene_colors(b, drawn_names) if "id" in aovs else {}
    passes, targets = [], []
    for aov in (a for a in AOV_NAMES if a in aovs):
        if aov == "id":
            drawn = [_item(aov, it, cam.near, cam.far, _with_ids(it, colors)) for it in opaque]
        else:
            drawn = [_item(aov, it, cam.near, cam.far, None) for it in opaque]
        reads = sorted({t.source.target for it in drawn for t in it.textures if isinstance(t.source, TargetRef)})
        name = TARGETS[aov]
        targets.append(Target(name, TargetDesc(out.width, out.height, color="rgba32f", depth="depth24")))
        passes.append(Pass(name=name, target=name, items=tuple(drawn), data=data, reads=tuple(reads),
                           clear_color=(1.0, 0.0, 0.0, 1.0) if aov == "depth" else (0.0, 0.0, 0.0, 0.0),
                           clear_depth=1.0))
    ids: tuple[tuple[str, str], ...] = ()
    if "id" in aovs:
        ids = tuple(sorted((color_hex(colors[n]), n) for n in drawn_names))
    return replace(rl, passes=(*rl.passes, *passes), targets=(*rl.targets, *targets),
                   aovs=tuple((a, TARGETS[a]) for a in AOV_NAMES if a in aovs), aov_ids=ids)
