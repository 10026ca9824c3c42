"""Producer: objects whose mesh is a glTF 2.0 / GLB file (CONTRACT.md "Model files").

The object stands for the file's scene: every node under the scene's roots is placed at the
object's model matrix times the node's world matrix (the file's animation ``clip`` applied at
the scene's time, ``motion/clips.py``), and every mesh node adds a row whose draw kinds are
its primitives (``assets/gltf/primitives.py`` makes each a MeshData). Rows of equal kinds batch
into instanced draws like any other (the same mesh in many nodes; EXT_mesh_gpu_instancing adds
one row per instance). Skinned nodes are drawn at the object's matrix with their joint
matrices (joint world times inverse bind) as uniforms, skinned on the GPU (``SKINNED``);
morphed ones draw a mesh with the frame's weights applied. Each row's bounding sphere is that
of its posed vertices (skinned ones: skinned on the CPU for the bounds), so culling, shadows
and framing see the animated model.

glTF materials map onto ``shading: pbr`` (:func:`material_params`): base colour (times COLOR_0),
metallic-roughness, normal, occlusion and emissive textures, alpha modes (OPAQUE, MASK with
its cutoff, BLEND sorted with the other transparent surfaces), ``doubleSided``,
KHR_materials_emissive_strength, KHR_materials_unlit (drawn unlit) and KHR_texture_transform.
A scene ``material:`` on the object replaces every primitive's material.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..assets.gltf.document import Document, Material, TextureInfo
from ..assets.gltf.primitives import uv_matrix
from ..assets.library import TANGENTS_PREFIX, AssetLibrary
from ..assets.meshdata import MeshData, sphere_of
from ..assets.models import image_key, primitive_key
from ..errors import Diagnostic, SceneError
from ..renderlist import (
    MaterialParams,
    MeshRef,
    RenderState,
    TextureRef,
)
from ..schema import models as m
from .builder import DrawKind, FrameBuilder
from .materials import needs_tangents, surface_program
from .models import (
    ModelInfo,
    draw_shading,
    is_model,
    joint_count_define,
    mesh_layout,
    mode_extras,
    model_info,
    model_pose,
    node_instances,
    skin_rows,
    skinned_positions,
    sphere_of_rows,
    with_defines,
)
from .shadows import shadow_signature

#: skins with more joints than this are refused (uniform space: 3 vec4 per joint)
MAX_JOINTS = 1024
_WRAPS = {33071: "clamp", 33648: "mirror", 10497: "repeat"}
_FILTERS = {9728: "nearest", 9729: "linear", 9984: "nearest_mipmap_nearest", 9985: "linear_mipmap_nearest",
            9986: "nearest_mipmap_linear", 9987: "linear_mipmap_linear"}


# ---------------------------------------------------------------------------- materials

def _texture(library: AssetLibrary, fkey: str, doc: Document, info: TextureInfo | None,
             srgb: bool) -> TextureRef | None:
    if info is None:
        return None
    tex = doc.textures[info.texture]
    if tex.image is None:
        return None
    img = doc.images[tex.image]
    if img.path is not None and not (img.mime_type == "image/webp" or img.path.lower().endswith(".webp")):
        key = library.image_key(Path(img.path))
    else:                              # inside the file, or WebP (EXT_texture_webp): decoded as the file's part
        key = image_key(fkey, tex.image)
    smp = tex.sampler
    low = _FILTERS.get(smp.min_filter) if smp.min_filter is not None else None
    high = _FILTERS.get(smp.mag_filter) if smp.mag_filter is not None else None
    mipmaps = low is None or "mipmap" in low
    return TextureRef(key=key, srgb=srgb, mipmaps=mipmaps,
                      wrap=(_WRAPS.get(smp.wrap_s, "repeat"), _WRAPS.get(smp.wrap_t, "repeat")),
                      min_filter=low, mag_filter=high)


def material_params(library: AssetLibrary, fkey: str, doc: Document, mat: Material | None) -> MaterialParams:
    """A glTF material as MaterialParams (None: the specification's default material)."""
    mat = mat or Material(name="default")
    base = (float(mat.base_color[0]), float(mat.base_color[1]), float(mat.base_color[2]))
    infos = [mat.base_color_texture, mat.metallic_roughness_texture, mat.normal_texture,
             mat.occlusion_texture, mat.emissive_texture]
    first = next((i for i in infos if i is not None), None)
    uv_set = first.texcoord if first is not None else 0
    scale, offset, matrix = (1.0, 1.0), (0.0, 0.0), None
    if first is not None and first.transform is not None:
        t = first.transform
        if t.rotation == 0.0:      # v flipped (primitives.py): v' = sy * v + 1 - sy - oy
            scale = (float(t.scale[0]), float(t.scale[1]))
            offset = (float(t.offset[0]), float(1.0 - t.scale[1] - t.offset[1]))
        else:
            matrix = tuple(float(x) for x in uv_matrix(t).T.reshape(-1))    # column-major
    other = tuple(name for name, info in (("metallic_roughness_texture", mat.metallic_roughness_texture),
                                          ("normal_texture", mat.normal_texture),
                                          ("occlusion_texture", mat.occlusion_texture),
                                          ("emissive_texture", mat.emissive_texture))
                  if info is not None and info.texcoord != uv_set)
    own = []                       # maps whose transform is not the material's (the first map's)
    main = first.transform if first is not None else None
    for name, info in (("metallic_roughness_texture", mat.metallic_roughness_texture),
                       ("normal_texture", mat.normal_texture), ("occlusion_texture", mat.occlusion_texture),
                       ("emissive_texture", mat.emissive_texture)):
        if info is None:
            continue
        if (info.texcoord == uv_set and info.transform != main) or (info.texcoord != uv_set and info.transform):
            own.append((name, tuple(float(x) for x in uv_matrix(info.transform).T.reshape(-1))))
    blend = {"OPAQUE": "opaque", "MASK": "cutoff", "BLEND": "transparent"}[mat.alpha_mode]
    return MaterialParams(
        ambient=base, diffuse=base, specular=(0.0, 0.0, 0.0), shininess=32.0,
        emissive=(float(mat.emissive[0]), float(mat.emissive[1]), float(mat.emissive[2])),
        texture=_texture(library, fkey, doc, mat.base_color_texture, True),
        uv_scale=scale, uv_offset=offset, uv_matrix=matrix, uv_set=uv_set, other_uv_maps=other,
        map_transforms=tuple(own),
        opacity=float(mat.base_color[3]),
        alpha_cutoff=float(mat.alpha_cutoff) if blend == "cutoff" else None,
        blend=blend,  # type: ignore[arg-type]
        base=base, metallic=float(mat.metallic), roughness=float(mat.roughness),
        metallic_roughness_texture=_texture(library, fkey, doc, mat.metallic_roughness_texture, False),
        normal_texture=_texture(library, fkey, doc, mat.normal_texture, False),
        normal_scale=float(mat.normal_texture.scale) if mat.normal_texture is not None else 1.0,
        occlusion_texture=_texture(library, fkey, doc, mat.occlusion_texture, False),
        occlusion_strength=float(mat.occlusion_texture.scale) if mat.occlusion_texture is not None else 1.0,
        emissive_texture=_texture(library, fkey, doc, mat.emissive_texture, True),
        emissive_strength=float(mat.emissive_strength))


def check_node_names(parsed, library: AssetLibrary, inst) -> None:
    """Every glTF node the scene names (tracks ``objects.<object>.<node>.<key>``, ``frame:``,
    follow rigs) exists in its object's file: a SceneError at the name's line otherwise.
    Once per parsed scene, before anything looks a node up."""
    if "gltf_nodes_checked" in parsed.memo:
        return
    table = inst.objects
    if not any(is_model(o) for o in table.objects):
        parsed.memo["gltf_nodes_checked"] = True
        return
    from ..io.yamlmarks import dotted_path
    from .objects import placement
    p = placement(parsed, library, table, inst.time)
    from .models import node_index
    from .nodes import split_node_ref
    scene = parsed.scene
    places: list[tuple[tuple, str]] = []
    if scene.animation is not None:
        from ..motion.tracks import resolve_target
        for k, track in enumerate(scene.animation.tracks):
            target = resolve_target(scene, track.target)
            if not isinstance(target, str) and target.kind == "nodes":
                places.append((("animation", "tracks", k, "target"), f"{target.name}.{target.node}"))
    for where, cam in [(("camera",), scene.camera)] + [(("cameras", n), c) for n, c in scene.cameras.items()]:
        if isinstance(cam.frame, list):
            places.extend((where + ("frame", k), name) for k, name in enumerate(cam.frame))
        if cam.rig is not None and cam.rig.type == "follow":
            places.append((where + ("rig", "object"), cam.rig.object))
    for loc, name in places:
        ref = split_node_ref(table, name)
        if ref is None:
            continue
        i, node = ref
        doc = library.gltf(p.mesh_keys[int(table.kind_index[i])])
        if node_index(doc, node) is None:
            names = ", ".join(sorted({nd.name for nd in doc.nodes}))
            line, col = parsed.marks.find(loc)
            raise SceneError(Diagnostic(str(parsed.path), line, col, dotted_path(loc),
                                        f"{Path(doc.path).name} has no node '{node}' (nodes: {names})"))
    parsed.memo["gltf_nodes_checked"] = True


def gltf_indices(table) -> list[int]:
    return [i for i, obj in enumerate(table.objects) if is_model(obj)]


def produce(b: FrameBuilder) -> None:
    table = b.instant.objects
    idx = b.parsed.memo.get("gltf_indices")
    if idx is None or idx[0] is not table.objects:
        idx = b.parsed.memo["gltf_indices"] = (table.objects, gltf_indices(table))
    if not idx[1]:
        return
    from .objects import placement
    p = placement(b.parsed, b.library, table, b.instant.time)
    shadows = shadow_signature(b.instant.lights)
    locs = b.parsed.memo.get("object_locs")
    if locs is None:
        locs = b.parsed.memo["object_locs"] = [loc for _, loc in m.iter_objects(b.parsed.scene.objects)]
    for i in idx[1]:
        obj = table.objects[i]
        key = p.mesh_keys[int(table.kind_index[i])]
        info = model_info(b.parsed, b.library, obj, key, tuple(locs[i]) if i < len(locs) else None)
        b.meshes.add(key)
        _add_model(b, i, obj, info, p.model[i], shadows)


def _add_model(b: FrameBuilder, row: int, obj: m.SceneObject, info: ModelInfo, model: np.ndarray,
               shadows) -> None:
    doc = info.doc
    name = b.instant.objects.names[row]
    ps = model_pose(info, obj, b.instant.time, b.instant.nodes.get(name))
    cast = bool(b.instant.objects.cast[row])
    env = b.environment is not None
    mats = b.parsed.memo.setdefault("gltf_materials", {})
    for n in ps.order:
        node = doc.nodes[n]
        if node.mesh is None:
            continue
        mesh = doc.meshes[node.mesh]
        skinned = node.skin is not None
        rows_j = skin_rows(doc, node.skin, ps.world) if skinned else None
        if rows_j is not None and len(rows_j) > MAX_JOINTS:
            raise SceneError(Diagnostic(doc.path, 0, 0, f"skins[{node.skin}]",
                                        f"{len(rows_j)} joints; ggl draws skins of up to {MAX_JOINTS}"))
        node_model = model if skinned else model @ ps.world[n]
        weights = ps.weights.get(n)
        kinds = []
        lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
        for pi, prim in enumerate(mesh.primitives):
            w = None
            if prim.targets and weights is not None and np.any(weights[: len(prim.targets)] != 0):
                w = tuple(float(x) for x in weights[: len(prim.targets)])
            mkey = primitive_key(info.key, node.mesh, pi, w)
            data = b.library.mesh(mkey)
            if not data.vertex_count or not len(data.indices):
                continue
            if skinned and data.joints is not None and rows_j is not None:
                pts = skinned_positions(data, rows_j)
                pts = pts @ model[:3, :3].T + model[:3, 3]
            else:
                c, r = data.bounding_sphere()
                sp = sphere_of_rows(node_model, c, r)
                pts = np.array([sp[:3] - sp[3], sp[:3] + sp[3]])
            lo, hi = np.minimum(lo, pts.min(0)), np.maximum(hi, pts.max(0))
            kinds.append(_kind(b, obj, info, prim.material, mkey, data, mats, shadows, env,
                               rows_j if (skinned and data.joints is not None) else None, node_model))
        if not kinds:
            continue
        inst = node_instances(node)
        if inst is None:
            worlds = node_model[None]
            centre = (lo + hi) * 0.5
            spheres = np.array([[*centre, float(np.linalg.norm(hi - lo)) * 0.5]])
        else:
            worlds = np.einsum("ij,njk->nik", node_model, inst)
            local_c, local_r = _local_sphere(b, info, node.mesh, mesh)
            spheres = np.stack([sphere_of_rows(wm, local_c, local_r) for wm in worlds])
        kid = b.add_kind(tuple(kinds))
        b.add_rows([name] * len(worlds), worlds, spheres, np.full(len(worlds), kid), casts=np.full(len(worlds), cast))


def _local_sphere(b: FrameBuilder, info: ModelInfo, mesh_index: int, mesh) -> tuple[np.ndarray, float]:
    pts = []
    for pi in range(len(mesh.primitives)):
        data = b.library.mesh(primitive_key(info.key, mesh_index, pi))
        if data.vertex_count:
            pts.append(data.positions)
    if not pts:
        return np.zeros(3), 0.0
    centre, radius = sphere_of(np.concatenate(pts))
    return np.asarray(centre), radius


def _kind(b: FrameBuilder, obj: m.SceneObject, info: ModelInfo, material: int | None, mkey: str,
          data: MeshData, mats: dict, shadows, env: bool, joint_rows: np.ndarray | None,
          node_model: np.ndarray) -> DrawKind:
    doc = info.doc
    gmat = doc.materials[material] if material is not None else None
    if obj.material is not None:
        params = b.materials.scene(obj.material)
        double = False
    else:
        mk = (info.key, material)
        hit = mats.get(mk)
        if hit is None:
            hit = mats[mk] = material_params(b.library, info.key, doc, gmat)
        params = hit
        double = bool(gmat.double_sided) if gmat is not None else False
    shading: str = obj.shading
    if gmat is not None and gmat.unlit and obj.material is None and "shading" not in obj.model_fields_set:
        shading = "unlit"
    shading = draw_shading(shading, data)
    if (params.uv_set == 1 or params.other_uv_maps) and data.uvs1 is None:    # no second set: all read set 0
        from dataclasses import replace
        params = replace(params, uv_set=0, other_uv_maps=(),
                         map_transforms=tuple((n, mt) for n, mt in params.map_transforms
                                              if n not in params.other_uv_maps))
    prog = surface_program(shading, params.texture is not None, data.colors is not None, params,
                           shadows if obj.receive_shadows else (), environment=env)
    extra, vdefines, uniforms = mode_extras(data, obj.point_size)
    if data.color_alpha is not None and params.blend != "opaque":
        extra["VERTEX_ALPHA"] = "1"
    if joint_rows is not None:
        vdefines["SKINNED"] = str(data.joints.shape[1]) if data.joints is not None else "4"
        vdefines["JOINT_COUNT"] = str(joint_count_define(len(joint_rows)))
        rows = np.zeros((joint_count_define(len(joint_rows)), 3, 4), np.float32)
        rows[: len(joint_rows)] = joint_rows
        uniforms.append(("u_joints", rows.tobytes()))
    prog = with_defines(prog, extra, vdefines)
    tangents = needs_tangents(shading, params)
    key = mkey
    if tangents:
        key = TANGENTS_PREFIX + mkey
        b.library.mesh(key)
    det = float(np.linalg.det(node_model[:3, :3]))
    state = RenderState(cull="none" if double or data.mode != "triangles" else "back",
                        front_face="cw" if det < 0 else "ccw")
    return DrawKind(MeshRef(key, 0, -1), prog, params, state, mesh_layout(data, tangents),
                    vertex_defines=tuple(sorted(vdefines.items())), uniforms=tuple(uniforms))


def file_lights(parsed, library: AssetLibrary, inst) -> tuple:
    """KHR_lights_punctual: the lights of the glTF objects' files at the instant, as scene
    lights in world space (a light shines along its node's -Z). Point and spot lights fall
    off with the inverse square of the distance (the extension's ``range`` cut-off is not
    applied); a spot's cone angles are the extension's half angles doubled (scene cones are
    whole angles) and its exponent 2: the contract's cone factor t^2 is the extension's
    smooth falloff. Intensities are used as given (candela, lux), like the Sample Viewer."""
    table = inst.objects
    idx = [i for i, obj in enumerate(table.objects) if is_model(obj)]
    if not idx:
        return ()
    from .objects import placement
    p = placement(parsed, library, table, inst.time)
    out: list[m.DirectionalLight | m.PointLight | m.SpotLight] = []
    for i in idx:
        obj = table.objects[i]
        key = p.mesh_keys[int(table.kind_index[i])]
        info = model_info(parsed, library, obj, key)
        if not info.doc.lights:
            continue
        ps = model_pose(info, obj, inst.time)
        for n in ps.order:
            node = info.doc.nodes[n]
            if node.light is None:
                continue
            lt = info.doc.lights[node.light]
            w = p.model[i] @ ps.world[n]
            pos = tuple(float(x) for x in w[:3, 3])
            d = w[:3, :3] @ np.array([0.0, 0.0, -1.0])
            norm = float(np.linalg.norm(d))
            direction = tuple(float(x) for x in (d / norm if norm > 0 else np.array([0.0, 0.0, -1.0])))
            common = {"color": tuple(float(c) for c in lt.color), "intensity": float(lt.intensity)}
            if lt.type == "directional":
                out.append(m.DirectionalLight(type="directional", direction=direction, **common))
            elif lt.type == "point":
                out.append(m.PointLight(type="point", position=pos, attenuation=m.Attenuation(
                    constant=0.0, linear=0.0, quadratic=1.0), **common))
            else:
                outer = min(179.0, max(1e-3, 2.0 * float(np.degrees(lt.outer_cone))))
                inner = min(outer - 1e-3, 2.0 * float(np.degrees(lt.inner_cone)))
                out.append(m.SpotLight(type="spot", position=pos, direction=direction, inner_cone=max(0.0, inner),
                                       outer_cone=outer, exponent=2.0,     # the extension's cone: t squared
                                       attenuation=m.Attenuation(constant=0.0, linear=0.0, quadratic=1.0),
                                       **common))
    return tuple(out)
