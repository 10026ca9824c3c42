"""Producer: the ground, one flat plane at y = 0 (normal +Y) of edge ``size``, centred on the
origin, double-sided, textured ``texture_repeat`` times per edge; it receives shadows and
casts none."""

from __future__ import annotations

import math

import numpy as np

from ..assets.library import TANGENTS_PREFIX
from ..renderlist import MESH_LAYOUT, MESH_LAYOUT_TANGENTS, MeshRef, RenderState
from . import transforms as tf
from .builder import DrawKind, FrameBuilder
from .materials import needs_tangents, surface_program
from .shadows import shadow_signature

PLANE = "builtin:plane"


def produce(b: FrameBuilder) -> None:
    g = b.instant.ground
    if g is None:
        return
    params = b.materials.scene(g.material, uv_scale=(g.texture_repeat, g.texture_repeat))
    b.library.mesh(PLANE)
    prog = surface_program(g.shading, params.texture is not None, False, params, shadow_signature(b.instant.lights),
                           environment=b.environment is not None)
    mesh, layout = PLANE, MESH_LAYOUT
    if needs_tangents(g.shading, params):
        mesh, layout = TANGENTS_PREFIX + PLANE, MESH_LAYOUT_TANGENTS
        b.library.mesh(mesh)
    kind = b.add_kind((DrawKind(MeshRef(mesh, 0, 2), prog, params, RenderState(cull="none"), layout),))
    h = g.size / 2.0
    b.add_rows(["ground"], tf.scaling((g.size, 1.0, g.size))[None],
               np.array([[0.0, 0.0, 0.0, g.size * math.sqrt(0.5)]]), np.array([kind]),
               casts=np.zeros(1, bool), boxes=np.array([[[-h, 0.0, -h], [h, 0.0, h]]]))     # casts no shadow
