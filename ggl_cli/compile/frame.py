"""Compile one frame of a validated scene into a :class:`RenderList`.

``compile_frame(parsed, library, frame=0)`` walks the object tree (parent * child transforms),
resolves materials (scene material, else the OBJ's MTL, else the default), picks a program
key per shading mode, culls instances against the camera frustum, batches instances that
share mesh, program, material and state, and sorts opaque items by program, material, then
near to far. Time enters only through ``frame`` (and the scene's fps), never a clock.
"""

from __future__ import annotations

import math
import operator
from itertools import chain
from dataclasses import dataclass

import numpy as np

from ..assets.library import AssetLibrary
from ..renderlist import (CameraData, CulledObject, DrawItem, Light, LightSet, MaterialParams,
                          MeshRef, Pass, ProgramKey, RenderList, RenderState, TextureRef)
from ..schema import models as m
from ..schema.validate import ParsedScene
from . import transforms as tf
from .culling import frustum_planes, spheres_visible

DEFAULT_MATERIAL = m.Material()
OPEN_MESHES = ("plane", "quad")     # single-sided geometry: draw both faces


def camera_data(cam: m.Camera, width: int, height: int) -> CameraData:
    aspect = width / height
    view = tf.look_at(cam.position, cam.target, cam.up)
    if cam.type == "perspective":
        proj = tf.perspective(cam.fov, aspect, cam.near, cam.far)
    else:
        proj = tf.orthographic(cam.ortho_height, aspect, cam.near, cam.far)
    return CameraData(view=view.astype(np.float32), projection=proj.astype(np.float32),
                      eye=tuple(float(c) for c in cam.position))


def light_set(lights: list) -> LightSet:
    ambient = np.zeros(3)
    out: list[Light] = []
    for lt in lights:
        c = tuple(float(x) * lt.intensity for x in lt.color)
        if lt.type == "ambient":
            ambient += c
            continue
        kw: dict = {"kind": lt.type, "color": c, "ambient": tuple(lt.ambient)}
        if lt.type in ("directional", "spot"):
            d = np.asarray(lt.direction, np.float64)
            kw["direction"] = tuple(float(x) for x in d / np.linalg.norm(d))
        if lt.type in ("point", "spot"):
            kw["position"] = tuple(lt.position)
            a = lt.attenuation
            kw["attenuation"] = (a.constant, a.linear, a.quadratic)
        if lt.type == "spot":
            kw["cos_inner"] = math.cos(math.radians(lt.inner_cone) / 2.0)
            kw["cos_outer"] = math.cos(math.radians(lt.outer_cone) / 2.0)
            kw["exponent"] = lt.exponent
        out.append(Light(**kw))
    return LightSet(ambient=tuple(float(x) for x in ambient), lights=tuple(out))


def program_key(shading: str, textured: bool, vertex_colors: bool) -> ProgramKey:
    defines: dict[str, str] = {"MAX_LIGHTS": str(m.MAX_LIGHTS)}
    if shading == "unlit":
        defines["UNLIT"] = "1"
    else:
        defines["SPECULAR_" + ("PHONG" if shading.startswith("phong") else "BLINN")] = "1"
        if shading.endswith("_vertex"):
            defines["PER_VERTEX"] = "1"
    if textured:
        defines["HAS_TEXTURE"] = "1"
    if vertex_colors:
        defines["HAS_VERTEX_COLOR"] = "1"
    return ProgramKey("lit", tuple(sorted(defines.items())))


def _params_from_scene(mat: m.Material, parsed: ParsedScene, library: AssetLibrary,
                       uv_scale=(1.0, 1.0)) -> MaterialParams:
    tex = None
    if mat.texture is not None:
        tex = TextureRef(key=library.image_key(parsed.resolve(mat.texture)))
    return MaterialParams(ambient=tuple(mat.ambient_color), diffuse=tuple(mat.diffuse),
                          specular=tuple(mat.specular), shininess=float(mat.shininess),
                          emissive=tuple(mat.emissive), texture=tex, uv_scale=tuple(uv_scale))


def _params_from_mtl(mtl, library: AssetLibrary) -> MaterialParams:
    from pathlib import Path
    tex = None
    if mtl.texture:
        tex = TextureRef(key=library.image_key(Path(mtl.texture)), clamp=bool(mtl.texture_clamp))
    return MaterialParams(ambient=tuple(mtl.ambient if mtl.ambient is not None else mtl.diffuse),
                          diffuse=tuple(mtl.diffuse), specular=tuple(mtl.specular),
                          shininess=float(mtl.shininess), emissive=tuple(mtl.emissive), texture=tex,
                          uv_scale=tuple(mtl.texture_scale), uv_offset=tuple(mtl.texture_offset))


@dataclass
class _Rows:
    """The object tree flattened in pre-order (a parent always precedes its children)."""

    names: list
    parents: list
    objs: list

    @classmethod
    def of(cls, objects) -> "_Rows":
        if not any(o.children for o in objects):      # flat scenes: no walk needed
            return cls([o.name or f"object{i + 1}" for i, o in enumerate(objects)], [-1] * len(objects),
                       list(objects))
        names, parents, objs = [], [], []
        counter = 0

        def walk(children, parent: int) -> None:
            nonlocal counter
            for obj in children:
                counter += 1
                names.append(obj.name or f"object{counter}")
                parents.append(parent)
                objs.append(obj)
                if obj.children:
                    walk(obj.children, len(objs) - 1)

        walk(objects, -1)
        return cls(names, parents, objs)


def _world_matrices(rows: _Rows) -> np.ndarray:
    """parent * child model matrices for every row, vectorised per tree level."""
    n = len(rows.objs)
    if n == 0:
        return np.zeros((0, 4, 4))
    objs = rows.objs
    pos = np.fromiter(chain.from_iterable(o.position for o in objs), np.float64, 3 * n).reshape(n, 3)
    rot = np.radians(np.fromiter(chain.from_iterable(o.rotation for o in objs), np.float64, 3 * n).reshape(n, 3))
    scales = [o.scale for o in objs]
    try:                                   # all uniform: one number each
        scl = np.repeat(np.fromiter(scales, np.float64, n)[:, None], 3, axis=1)
    except (TypeError, ValueError):        # some [x, y, z]
        scl = np.array([(v,) * 3 if isinstance(v, (int, float)) else v for v in scales], np.float64)
    cx, sx = np.cos(rot[:, 0]), np.sin(rot[:, 0])
    cy, sy = np.cos(rot[:, 1]), np.sin(rot[:, 1])
    cz, sz = np.cos(rot[:, 2]), np.sin(rot[:, 2])
    # R = Rz @ Ry @ Rx, written out
    R = np.empty((n, 3, 3))
    R[:, 0, 0] = cz * cy
    R[:, 0, 1] = cz * sy * sx - sz * cx
    R[:, 0, 2] = cz * sy * cx + sz * sx
    R[:, 1, 0] = sz * cy
    R[:, 1, 1] = sz * sy * sx + cz * cx
    R[:, 1, 2] = sz * sy * cx - cz * sx
    R[:, 2, 0] = -sy
    R[:, 2, 1] = cy * sx
    R[:, 2, 2] = cy * cx
    local = np.zeros((n, 4, 4))
    local[:, :3, :3] = R * scl[:, None, :]
    local[:, :3, 3] = pos
    local[:, 3, 3] = 1.0
    parents = np.asarray(rows.parents)
    if (parents < 0).all():
        return local
    world = local.copy()
    depth = np.zeros(n, np.int64)
    for i in range(n):
        if parents[i] >= 0:
            depth[i] = depth[parents[i]] + 1
    for d in range(1, int(depth.max()) + 1):
        idx = np.nonzero(depth == d)[0]
        world[idx] = world[parents[idx]] @ local[idx]
    return world


class _Materials:
    """MaterialParams per (scene material name | MTL material | default), built once per compile."""

    def __init__(self, parsed: ParsedScene, library: AssetLibrary):
        self.parsed = parsed
        self.library = library
        self._cache: dict = {}

    def scene(self, name: str | None, uv_scale=(1.0, 1.0)) -> MaterialParams:
        key = ("scene", name, uv_scale)
        hit = self._cache.get(key)
        if hit is None:
            mat = self.parsed.scene.materials[name] if name is not None else DEFAULT_MATERIAL
            hit = self._cache[key] = _params_from_scene(mat, self.parsed, self.library, uv_scale)
        return hit

    def mtl(self, mesh_key: str, mtl) -> MaterialParams:
        key = ("mtl", mesh_key, mtl.name)
        hit = self._cache.get(key)
        if hit is None:
            hit = self._cache[key] = _params_from_mtl(mtl, self.library)
        return hit


def _draw_kinds(obj, mesh_key: str, data, materials: _Materials) -> list[tuple]:
    """(MeshRef, ProgramKey, MaterialParams, RenderState) for each material group of an object."""
    state = RenderState(cull_back=(obj.mesh not in OPEN_MESHES and obj.mesh in m.BUILTIN_MESHES))
    out = []
    for g in data.groups or ():
        if obj.material is not None:
            params = materials.scene(obj.material)
        elif g.material is not None and g.material in data.materials:
            params = materials.mtl(mesh_key, data.materials[g.material])
        else:
            params = materials.scene(None)
        prog = program_key(obj.shading, params.texture is not None, data.colors is not None)
        out.append((MeshRef(mesh_key, g.start, g.count), prog, params, state))
    return out


def _pick(names: list[str], idx) -> tuple[str, ...]:
    if len(idx) == 1:
        return (names[int(idx[0])],)
    return tuple(operator.itemgetter(*idx.tolist())(names))


def compile_frame(parsed: ParsedScene, library: AssetLibrary, frame: int = 0) -> RenderList:
    scene = parsed.scene
    out = scene.output
    cam = camera_data(scene.camera, out.width, out.height)
    planes = frustum_planes(cam.view_projection)
    eye = np.asarray(cam.eye)
    materials = _Materials(parsed, library)

    rows = _Rows.of(scene.objects)
    world = _world_matrices(rows)
    names = list(rows.names)
    # objects drawn the same way share a "kind": (mesh, material, shading) decides it
    keys = list(map(operator.attrgetter("mesh", "material", "shading"), rows.objs))
    representative = dict(zip(keys, rows.objs))
    kind_lists: list[list[tuple]] = []
    kind_spheres: list[tuple] = []
    kind_cache: dict[tuple, int] = {}
    for ck in dict.fromkeys(keys):
        obj = representative[ck]
        key = library.mesh_key(obj.mesh, parsed.base_dir)
        data = library.mesh(key)
        centre, radius = data.bounding_sphere()
        kind_cache[ck] = len(kind_lists)
        kind_lists.append(_draw_kinds(obj, key, data, materials))
        kind_spheres.append((*centre, radius))
    ids = list(map(kind_cache.__getitem__, keys))
    kind_ids = np.zeros(len(rows.objs) + 1, np.int64)     # + 1 for the ground
    kind_ids[: len(ids)] = ids
    spheres = np.asarray(kind_spheres, np.float64).reshape(-1, 4)[kind_ids[: len(ids)]]
    if len(rows.objs):
        c = np.einsum("nij,nj->ni", world[:, :3, :3], spheres[:, :3]) + world[:, :3, 3]
        scale = np.linalg.norm(world[:, :3, :3], axis=1).max(axis=1)
        spheres = np.concatenate([c, (spheres[:, 3] * scale)[:, None]], axis=1)

    g = scene.ground
    if g is not None:
        params = materials.scene(g.material, uv_scale=(g.texture_repeat, g.texture_repeat))
        library.mesh("builtin:plane")
        names.append("ground")
        world = np.concatenate([world, tf.scaling((g.size, 1.0, g.size))[None]], axis=0)
        spheres = np.concatenate([spheres, [[0.0, 0.0, 0.0, g.size * math.sqrt(0.5)]]], axis=0)
        kind_ids[len(rows.objs)] = len(kind_lists)
        kind_lists.append([(MeshRef("builtin:plane", 0, 2),
                            program_key(g.shading, params.texture is not None, False),
                            params, RenderState(cull_back=False))])
    kind_ids = kind_ids[: len(names)]

    visible = spheres_visible(planes, spheres) if len(names) else np.zeros(0, bool)
    culled = [CulledObject(names[i]) for i in np.nonzero(~visible)[0]]

    batches: dict[tuple, np.ndarray] = {}
    shown = np.nonzero(visible)[0]
    shown_kinds = kind_ids[shown]
    for kid in np.unique(shown_kinds):            # rows drawn the same way batch together
        idx = shown[shown_kinds == kid]
        for kind in kind_lists[int(kid)]:
            prev = batches.get(kind)
            batches[kind] = idx if prev is None else np.sort(np.concatenate([prev, idx]))

    items: list[DrawItem] = []
    material_ids: dict[MaterialParams, int] = {}
    for (mesh, prog, mat, state), idx in batches.items():
        transforms = world[idx].astype(np.float32)
        bounds = spheres[idx].astype(np.float32)
        transforms.setflags(write=False)
        bounds.setflags(write=False)
        depth = float(np.min(np.linalg.norm(bounds[:, :3] - eye, axis=1)))
        mid = material_ids.setdefault(mat, len(material_ids))
        items.append(DrawItem(names=_pick(names, idx), mesh=mesh, program=prog, material=mat,
                              state=state, transforms=transforms, bounds=bounds,
                              sort_key=(prog.defines, mid, depth)))
    items.sort(key=lambda it: it.sort_key)

    main = Pass(name="main", target="main", camera=cam, lights=light_set(scene.lights),
                clear_color=tuple(out.background), items=tuple(items))
    fps = scene.animation.fps if scene.animation else 24.0
    return RenderList(width=out.width, height=out.height, samples=out.samples, color_space=out.color_space,
                      passes=(main,), culled=tuple(culled), time=frame / fps, frame=frame,
                      meshes=tuple(sorted({it.mesh.key for it in items})),
                      textures=tuple(sorted({it.material.texture.key for it in items if it.material.texture})))
