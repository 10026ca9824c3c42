"""Compile one frame of a validated scene into a :class:`RenderList`.

``compile_frame(parsed, library, frame=0)`` walks the object tree (parent * child transforms),
resolves materials (scene material, else the OBJ's MTL, else the default), picks a program
key per shading mode, culls instances against the camera frustum, batches instances that
share mesh, program, material and state, and sorts opaque items by program, material, then
near to far. Time enters only through ``frame`` (and the scene's fps), never a clock.
"""

from __future__ import annotations

import math
from collections import OrderedDict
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
class _Instance:
    name: str
    mesh: MeshRef
    program: ProgramKey
    material: MaterialParams
    state: RenderState
    model: np.ndarray
    sphere: np.ndarray


def _object_instances(parsed: ParsedScene, library: AssetLibrary):
    scene = parsed.scene
    counter = [0]

    def walk(objs, parent: np.ndarray, prefix: str):
        for obj in objs:
            counter[0] += 1
            name = obj.name or f"{prefix}object{counter[0]}"
            model = parent @ tf.trs(obj.position, obj.rotation, obj.scale)
            key = library.mesh_key(obj.mesh, parsed.base_dir)
            data = library.mesh(key)
            centre, radius = data.bounding_sphere()
            wc = (model @ np.append(centre.astype(np.float64), 1.0))[:3]
            wr = radius * float(np.max(np.linalg.norm(model[:3, :3], axis=0)))
            sphere = np.array([*wc, wr])
            state = RenderState(cull_back=(obj.mesh not in OPEN_MESHES and obj.mesh in m.BUILTIN_MESHES))
            groups = data.groups or ()
            for g in groups:
                if obj.material is not None:
                    params = _params_from_scene(scene.materials[obj.material], parsed, library)
                elif g.material is not None and g.material in data.materials:
                    params = _params_from_mtl(data.materials[g.material], library)
                else:
                    params = _params_from_scene(DEFAULT_MATERIAL, parsed, library)
                prog = program_key(obj.shading, params.texture is not None, data.colors is not None)
                yield _Instance(name, MeshRef(key, g.start, g.count), prog, params, state, model, sphere)
            yield from walk(obj.children, model, prefix)

    yield from walk(scene.objects, np.eye(4), "")
    g = scene.ground
    if g is not None:
        mat = scene.materials[g.material] if g.material else DEFAULT_MATERIAL
        params = _params_from_scene(mat, parsed, library, uv_scale=(g.texture_repeat, g.texture_repeat))
        key = "builtin:plane"
        library.mesh(key)
        model = tf.scaling((g.size, 1.0, g.size))
        prog = program_key(g.shading, params.texture is not None, False)
        yield _Instance("ground", MeshRef(key, 0, 2), prog, params, RenderState(cull_back=False), model,
                        np.array([0.0, 0.0, 0.0, g.size * math.sqrt(0.5)]))


def compile_frame(parsed: ParsedScene, library: AssetLibrary, frame: int = 0) -> RenderList:
    scene = parsed.scene
    out = scene.output
    cam = camera_data(scene.camera, out.width, out.height)
    planes = frustum_planes(cam.view_projection)
    eye = np.asarray(cam.eye)

    culled: list[CulledObject] = []
    batches: "OrderedDict[tuple, list[_Instance]]" = OrderedDict()
    culled_names: set[str] = set()
    for inst in _object_instances(parsed, library):
        if not spheres_visible(planes, inst.sphere)[0]:
            if inst.name not in culled_names:
                culled_names.add(inst.name)
                culled.append(CulledObject(inst.name))
            continue
        batches.setdefault((inst.mesh, inst.program, inst.material, inst.state), []).append(inst)

    items: list[DrawItem] = []
    material_ids: dict[MaterialParams, int] = {}
    for (mesh, prog, mat, state), insts in batches.items():
        transforms = np.stack([i.model for i in insts]).astype(np.float32)
        bounds = np.stack([i.sphere for i in insts]).astype(np.float32)
        transforms.setflags(write=False)
        bounds.setflags(write=False)
        depth = float(np.min(np.linalg.norm(bounds[:, :3] - eye, axis=1)))
        mid = material_ids.setdefault(mat, len(material_ids))
        items.append(DrawItem(names=tuple(i.name for i in insts), mesh=mesh, program=prog, material=mat,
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
