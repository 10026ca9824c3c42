"""Producer: particle systems (CONTRACT.md, "Particles"), one instanced draw item each.

Each system's state at the frame's time comes from ``particles/simulate.py`` in one
vectorised numpy step: a float32 row per live particle (centre, size, linear RGBA), drawn as
camera-facing quads by ``shaders/particles.*`` (six corners per instance made in the vertex
shader: no vertex buffer, no 255-pixel point-size limit). They are depth-tested against the
opaque surfaces and write no depth, are fogged, and are drawn with the transparent surfaces:
every system is one item sorted far to near with the transparent objects by the distance from
the camera to the centre of its particles' bounding box. An ``alpha`` system's particles are
sorted far to near within it; ``additive`` ones need no order (addition commutes). A system
whose reachable sphere (``emitter.reach``) is outside the view is culled like an object.

The sprite image, when given, is decoded here, so a bad file fails compiling (``ggl check``
too) at the scene line that names it.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from ..errors import AssetError, Diagnostic, SceneError
from ..renderlist import (
    MAX_LIGHTS,
    NO_INSTANCES,
    PARTICLE_LAYOUT,
    CulledObject,
    DrawItem,
    ProgramKey,
    RenderState,
    TextureBinding,
    TextureRef,
)
from .batching import DISTANCE_DECIMALS, TRANSPARENT
from .builder import FrameBuilder
from .culling import frustum_planes, spheres_visible

if TYPE_CHECKING:
    from ..particles.emitter import Emitter

#: How each blend mode draws: depth-tested, no depth writes, both faces.
STATES = {"additive": RenderState(depth_test=True, depth_write=False, cull="none", blend="additive"),
          "alpha": RenderState(depth_test=True, depth_write=False, cull="none", blend="alpha")}
SPRITE_SLOT = 0


def program(e: Emitter) -> ProgramKey:
    defines = {"MAX_LIGHTS": str(MAX_LIGHTS)}
    if e.blend == "additive":
        defines["ADDITIVE"] = "1"
    if e.texture is not None:
        defines["HAS_SPRITE"] = "1"
    return ProgramKey("particles", tuple(sorted(defines.items())))


def sprite(b: FrameBuilder, e: Emitter, index: int) -> TextureRef | None:
    if e.texture is None:
        return None
    parsed = b.parsed
    key = b.library.image_key(parsed.resolve(e.texture))
    try:
        b.library.image(key)
    except AssetError as exc:
        line, col = parsed.marks.find(("particles", index, "texture"))
        raise SceneError(Diagnostic(str(parsed.path), line, col, f"particles[{index}].texture",
                                    exc.diagnostics[0].format())) from None
    return TextureRef(key=key, srgb=True, mipmaps=True, clamp=True)


def bounding_sphere(e: Emitter) -> np.ndarray:
    """(4,) the sphere no particle's quad leaves: ``reach`` plus half a quad's diagonal."""
    from ..particles.emitter import reach
    corner = max(e.size, e.size_end) * 0.5 * np.sqrt(2.0)
    return np.array([*e.position, reach(e) + corner], np.float64)


def item(b: FrameBuilder, e: Emitter, index: int, sphere: np.ndarray) -> DrawItem | None:
    """The draw item of system ``e`` (its :func:`bounding_sphere` ``sphere``) at the frame's
    time (None when no particle is alive)."""
    from ..particles import simulate
    tex = sprite(b, e, index)
    rows = simulate.instance_data(e, b.instant.time)
    if not len(rows):
        return None
    eye = np.asarray(b.camera.eye, np.float64)
    if e.blend == "alpha":                         # far to near; ties keep slot order
        order = np.argsort(-np.linalg.norm(rows[:, :3].astype(np.float64) - eye, axis=1), kind="stable")
        rows = rows[order]
    rows.setflags(write=False)
    xyz = np.ascontiguousarray(rows[:, :3].T)      # (3, n): reducing rows of it is fast
    mid = 0.5 * (xyz.min(axis=1).astype(np.float64) + xyz.max(axis=1).astype(np.float64))
    dist = round(float(np.linalg.norm(mid - eye)), DISTANCE_DECIMALS)
    bounds = sphere.astype(np.float32)[None]
    bounds.setflags(write=False)
    key = program(e)
    textures = () if tex is None else (TextureBinding(SPRITE_SLOT, "u_sprite", tex),)
    content = ("", 0, 0, key.defines, repr(replace(e, name="")), repr(PARTICLE_LAYOUT))
    return DrawItem(names=(e.name,), mesh=None, program=key, state=STATES[e.blend],
                    transforms=NO_INSTANCES, bounds=bounds, layout=PARTICLE_LAYOUT,
                    textures=textures, vertex_count=6, instance_data=rows,
                    sort_key=(TRANSPARENT, -dist, content, b"", b""))


def produce(b: FrameBuilder) -> None:
    systems = b.instant.particles
    if not systems:
        return
    planes = frustum_planes(b.camera.view_projection)
    for index, e in enumerate(systems):
        sphere = bounding_sphere(e)
        if not spheres_visible(planes, sphere)[0]:
            b.culled.append(CulledObject(e.name))
            continue
        it = item(b, e, index, sphere)
        if it is not None:
            b.transparent.append(it)
