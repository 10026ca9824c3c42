"""Producer: the scene's objects. Resolves each kind of object (mesh, material, shading) once
to its mesh, bounding sphere and draw kinds (one per material group: scene material, else
the OBJ's MTL material, else the default), then adds every object as a row in world space.

:func:`placement` is the part shared with auto-framing (``motion/framing.py``): every
object's model matrix (its world matrix times its ``fit`` matrix) and world bounding sphere.
``fit`` (CONTRACT.md, "Auto-framing and fit") is one extra matrix on the object's own mesh:
a uniform scale that makes the mesh's largest bounding-box extent ``fit.size`` and a shift
that puts the box's centre (``align: center``), the centre of its bottom face (``bottom``) or
the mesh's origin (``none``) at the object's origin; the object's position, rotation and
scale then apply as usual, and its children keep the unfitted frame."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..assets.library import FLAT_PREFIX, TANGENTS_PREFIX, AssetLibrary
from ..renderlist import MESH_LAYOUT, MESH_LAYOUT_COLORS, TANGENT_ATTRIBUTE, MeshRef, RenderState, VertexLayout
from ..schema import models as m
from ..schema.validate import ParsedScene
from . import transforms as tf
from .builder import DrawKind, FrameBuilder
from .evaluate import ObjectTable
from .materials import Materials, needs_tangents, surface_program
from .models import draw_shading, is_model, mode_extras, model_info, standin, with_defines
from .shadows import shadow_signature

OPEN_MESHES = ("plane", "quad")     # single-sided geometry: draw both faces


def _draw_kinds(obj: m.SceneObject, mesh_key: str, data, materials: Materials,
                shadows: tuple[tuple[int, int], ...] = (), environment: bool = False) -> tuple[DrawKind, ...]:
    if is_model(obj):                   # drawn node by node (gltf_objects.py)
        return ()
    closed = obj.mesh not in OPEN_MESHES and obj.mesh in m.BUILTIN_MESHES
    state = RenderState(cull="back" if closed else "none")
    plain = MESH_LAYOUT_COLORS if data.colors is not None else MESH_LAYOUT
    out = []
    for g in data.groups or ():
        if obj.material is not None:
            params = materials.scene(obj.material)
        elif g.material is not None and g.material in data.materials:
            params = materials.mtl(mesh_key, data.materials[g.material])
        else:
            params = materials.scene(None)
        shading = draw_shading(obj.shading, data)
        prog = surface_program(shading, params.texture is not None, data.colors is not None, params,
                               shadows if obj.receive_shadows else (), environment=environment)
        key, layout = mesh_key, plain
        if needs_tangents(shading, params):          # normal-mapped: the mesh with its tangents
            key = TANGENTS_PREFIX + mesh_key
            layout = VertexLayout(vertex=plain.vertex + (TANGENT_ATTRIBUTE,))
            materials.library.mesh(key)
        if data.mode != "triangles":                 # a point cloud (PLY without faces)
            extra, vdefines, uniforms = mode_extras(data, obj.point_size)
            out.append(DrawKind(MeshRef(key, g.start, g.count), with_defines(prog, extra, vdefines), params,
                                RenderState(cull="none"), layout, vertex_defines=tuple(sorted(vdefines.items())),
                                uniforms=tuple(uniforms)))
            continue
        out.append(DrawKind(MeshRef(key, g.start, g.count), prog, params, state, layout))
    return tuple(out)


@dataclass(frozen=True, eq=False)
class Placement:
    """Where every object of an :class:`ObjectTable` is at one instant."""

    frames: np.ndarray      # (n, 4, 4) world matrices (parent * child TRS): the children's frames
    model: np.ndarray       # (n, 4, 4) the meshes' model matrices: frames times the fit matrices
    spheres: np.ndarray     # (n, 4) world bounding spheres of the meshes (x, y, z, radius)
    mesh_keys: tuple[str, ...]   # per kind (table.kind_keys)
    meshes: tuple            # per kind: the MeshData


def mesh_box(data) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) float64: the mesh's local axis-aligned bounding box (zeros for an empty mesh)."""
    pos = np.asarray(data.positions)
    if pos.shape[0] == 0:
        return np.zeros(3), np.zeros(3)
    return (np.array([float(pos[:, i].min()) for i in range(3)]),
            np.array([float(pos[:, i].max()) for i in range(3)]))


def fit_matrix(fit: m.Fit, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(4, 4) the fit of a mesh whose local box is ``lo..hi``: scale by ``size / largest
    extent`` about the anchor (box centre, bottom-face centre or origin), the anchor moved to 0.
    A mesh with no extent (a point) is only moved."""
    extent = float((hi - lo).max())
    s = fit.size / extent if extent > 0 else 1.0
    centre = (lo + hi) * 0.5
    if fit.align == "center":
        anchor = centre
    elif fit.align == "bottom":
        anchor = np.array([centre[0], lo[1], centre[2]])
    else:
        anchor = np.zeros(3)
    out = np.eye(4)
    out[:3, :3] *= s
    out[:3, 3] = -s * anchor
    return out


def _fitted(parsed: ParsedScene, table: ObjectTable) -> np.ndarray:
    """Indices of the objects with ``fit``, once per object tuple."""
    memo = parsed.memo.get("fitted")
    if memo is None or memo[0] is not table.objects:
        idx = np.array([i for i, o in enumerate(table.objects) if o.fit is not None], np.int64)
        memo = parsed.memo["fitted"] = (table.objects, idx)
    return memo[1]


def _fit_matrices(parsed: ParsedScene, table: ObjectTable, meshes: tuple) -> list[tuple[int, np.ndarray]]:
    """(object index, fit matrix) of each object with ``fit``; each mesh's box read once per
    positions array (memoised on the parsed scene)."""
    boxes = parsed.memo.setdefault("fit_boxes", {})
    out = []
    for i in _fitted(parsed, table).tolist():
        k = int(table.kind_index[i])
        data = meshes[k]
        box = boxes.get(k)
        if box is None or box[0] is not data.positions:
            box = boxes[k] = (data.positions, *mesh_box(data))
        out.append((i, fit_matrix(table.objects[i].fit, box[1], box[2])))
    return out


def placement(parsed: ParsedScene, library: AssetLibrary, table: ObjectTable, t: float = 0.0) -> Placement:
    """Every object's model matrix and world bounding sphere (fit included), as the objects
    producer adds them. Memoised for the last (table, meshes) asked about, so
    framing and the producer share one computation."""
    keys = []
    meshes = []
    standins = parsed.memo.setdefault("gltf_standins", {})
    for obj in table.kind_objects:
        key = library.mesh_key(obj.mesh, parsed.base_dir)
        keys.append(key)
        if is_model(obj):               # a glTF scene: its box, posed at t when a clip plays
            info = model_info(parsed, library, obj, key) if obj.clip is not None else None
            skey = (key, obj.gltf_scene, id(obj), t if info is not None else 0.0)
            hit = standins.get(skey)
            if hit is None or hit[0] is not library.gltf(key):
                if len(standins) > 64:
                    standins.clear()
                hit = standins[skey] = (library.gltf(key), standin(library, key, obj, t, info))
            meshes.append(hit[1])
        else:
            if not obj.smooth and key.startswith("file:"):    # STL smooth: false: flat facets
                key = keys[-1] = FLAT_PREFIX + key
            meshes.append(library.mesh(key))
    memo = parsed.memo.get("placement")
    if (memo is not None and memo[0] is table and len(memo[1]) == len(meshes)
            and all(a is b for a, b in zip(memo[1], meshes))):
        return memo[2]
    world = tf.world_matrices(table.position, table.rotation, table.scale, table.parents)
    kind_spheres = np.empty((len(table.kind_keys), 4))
    for i, data in enumerate(meshes):
        centre, radius = data.bounding_sphere()
        kind_spheres[i] = (*centre, radius)
    local = kind_spheres[table.kind_index]
    model = world
    fits = _fit_matrices(parsed, table, tuple(meshes))
    if fits:
        model = world.copy()
        for i, f in fits:
            model[i] = world[i] @ f
    c = np.einsum("nij,nj->ni", model[:, :3, :3], local[:, :3]) + model[:, :3, 3]
    scale = np.linalg.norm(model[:, :3, :3], axis=1).max(axis=1)
    spheres = np.concatenate([c, (local[:, 3] * scale)[:, None]], axis=1)
    for a in {id(x): x for x in (world, model, spheres)}.values():
        a.setflags(write=False)          # shared by the frames that reuse this placement
    out = Placement(frames=world, model=model, spheres=spheres, mesh_keys=tuple(keys), meshes=tuple(meshes))
    parsed.memo["placement"] = (table, tuple(meshes), out)
    return out


def produce(b: FrameBuilder) -> None:
    table = b.instant.objects
    if not len(table):
        return
    p = placement(b.parsed, b.library, table)
    shadows = shadow_signature(b.instant.lights)
    ids = np.empty(len(table.kind_keys), np.int64)
    for i, obj in enumerate(table.kind_objects):
        ids[i] = b.add_kind(_draw_kinds(obj, p.mesh_keys[i], p.meshes[i], b.materials, shadows,
                                        b.environment is not None))
    b.add_rows(table.names, p.model, p.spheres, ids[table.kind_index], casts=table.cast)
