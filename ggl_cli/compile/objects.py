"""Producer: the scene's objects. Resolves each kind of object (mesh, material, shading) once
to its mesh, bounding sphere and draw kinds (one per material group: scene material, else
the OBJ's MTL material, else the default), then adds every object as a row in world space."""

from __future__ import annotations

import numpy as np

from ..renderlist import MESH_LAYOUT, MESH_LAYOUT_COLORS, MeshRef, RenderState
from ..schema import models as m
from . import transforms as tf
from .builder import DrawKind, FrameBuilder
from .materials import Materials, surface_program
from .shadows import shadow_signature

OPEN_MESHES = ("plane", "quad")     # single-sided geometry: draw both faces


def _draw_kinds(obj: m.SceneObject, mesh_key: str, data, materials: Materials,
                shadows: tuple[tuple[int, int], ...] = ()) -> tuple[DrawKind, ...]:
    closed = obj.mesh not in OPEN_MESHES and obj.mesh in m.BUILTIN_MESHES
    state = RenderState(cull="back" if closed else "none")
    layout = MESH_LAYOUT_COLORS if data.colors is not None else MESH_LAYOUT
    out = []
    for g in data.groups or ():
        if obj.material is not None:
            params = materials.scene(obj.material)
        elif g.material is not None and g.material in data.materials:
            params = materials.mtl(mesh_key, data.materials[g.material])
        else:
            params = materials.scene(None)
        prog = surface_program(obj.shading, params.texture is not None, data.colors is not None, params,
                               shadows if obj.receive_shadows else ())
        out.append(DrawKind(MeshRef(mesh_key, g.start, g.count), prog, params, state, layout))
    return tuple(out)


def produce(b: FrameBuilder) -> None:
    table = b.instant.objects
    if not len(table):
        return
    world = tf.world_matrices(table.position, table.rotation, table.scale, table.parents)
    shadows = shadow_signature(b.instant.lights)
    ids = np.empty(len(table.kind_keys), np.int64)
    kind_spheres = np.empty((len(table.kind_keys), 4))
    for i, obj in enumerate(table.kind_objects):
        key = b.library.mesh_key(obj.mesh, b.parsed.base_dir)
        data = b.library.mesh(key)
        centre, radius = data.bounding_sphere()
        ids[i] = b.add_kind(_draw_kinds(obj, key, data, b.materials, shadows))
        kind_spheres[i] = (*centre, radius)
    local = kind_spheres[table.kind_index]
    c = np.einsum("nij,nj->ni", world[:, :3, :3], local[:, :3]) + world[:, :3, 3]
    scale = np.linalg.norm(world[:, :3, :3], axis=1).max(axis=1)
    spheres = np.concatenate([c, (local[:, 3] * scale)[:, None]], axis=1)
    b.add_rows(table.names, world, spheres, ids[table.kind_index], casts=table.cast)
