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

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..assets.gltf.document import Document, Material, TextureInfo
from ..assets.gltf.primitives import uv_matrix
from ..assets.library import TANGENTS_PREFIX, AssetLibrary
from ..assets.meshdata import MeshData, sphere_of
from ..assets.models import image_key, is_gltf, primitive_key
from ..errors import Diagnostic, SceneError
from ..renderlist import (
    COLOR_ATTRIBUTE,
    MESH_ATTRIBUTES,
    TANGENT_ATTRIBUTE,
    MaterialParams,
    MeshRef,
    ProgramKey,
    RenderState,
    TextureRef,
    VertexLayout,
)
from ..schema import models as m
from .builder import DrawKind, FrameBuilder
from .materials import needs_tangents, surface_program
from .shadows import shadow_signature

#: skins with more joints than this are refused (uniform space: 3 vec4 per joint)
MAX_JOINTS = 1024
_WRAPS = {33071: "clamp", 33648: "mirror", 10497: "repeat"}
_FILTERS = {9728: "nearest", 9729: "linear", 9984: "nearest_mipmap_nearest", 9985: "linear_mipmap_nearest",
            9986: "nearest_mipmap_linear", 9987: "linear_mipmap_linear"}


def is_model(obj: m.SceneObject) -> bool:
    return is_gltf(obj.mesh)


def mesh_layout(data: MeshData, tangents: bool = False) -> VertexLayout:
    """The vertex attributes of ``data``'s buffer, in its order (``MeshData.vertex_array``)."""
    attrs = list(MESH_ATTRIBUTES)
    if data.colors is not None:
        attrs.append(COLOR_ATTRIBUTE)
    if data.uvs1 is not None:
        attrs.append(("in_uv1", 2))
    for name, arr in (("in_joints", data.joints), ("in_weights", data.weights)):
        if arr is not None:
            attrs.extend((f"{name}{k}", 4) for k in range(arr.shape[1] // 4))
    if tangents:
        attrs.append(TANGENT_ATTRIBUTE)
    return VertexLayout(vertex=tuple(attrs))


# ---------------------------------------------------------------------------- materials

def _texture(library: AssetLibrary, fkey: str, doc: Document, info: TextureInfo | None,
             srgb: bool) -> TextureRef | None:
    if info is None:
        return None
    tex = doc.textures[info.texture]
    if tex.image is None:
        return None
    img = doc.images[tex.image]
    key = library.image_key(Path(img.path)) if img.path is not None else image_key(fkey, tex.image)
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
    blend = {"OPAQUE": "opaque", "MASK": "cutoff", "BLEND": "transparent"}[mat.alpha_mode]
    return MaterialParams(
        ambient=base, diffuse=base, specular=(0.0, 0.0, 0.0), shininess=32.0,
        emissive=(float(mat.emissive[0]), float(mat.emissive[1]), float(mat.emissive[2])),
        texture=_texture(library, fkey, doc, mat.base_color_texture, True),
        uv_scale=scale, uv_offset=offset, uv_matrix=matrix, uv_set=uv_set,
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


# ---------------------------------------------------------------------------- the model

@dataclass(frozen=True, eq=False)
class ModelInfo:
    """What does not change between frames: the document, its scene's roots, the clip."""

    key: str
    doc: Document
    roots: tuple[int, ...]
    clip: int | None
    duration: float


def model_info(b_parsed, library: AssetLibrary, obj: m.SceneObject, key: str, loc: tuple | None = None) -> ModelInfo:
    from ..motion.clips import find_clip, scene_roots
    doc = library.gltf(key)
    memo = b_parsed.memo.setdefault("gltf_models", {})
    hit = memo.get((id(obj), key))
    if hit is not None and hit.doc is doc:
        return hit

    def fail(field: str, message: str):
        line, col = (0, 0)
        path = field
        if loc is not None:
            line, col = b_parsed.marks.find(loc + (field,))
            path = ".".join(str(x) for x in loc) + "." + field
        raise SceneError(Diagnostic(str(b_parsed.path), line, col, path, message))

    if obj.gltf_scene is not None and obj.gltf_scene >= len(doc.scenes):
        fail("gltf_scene", f"{Path(doc.path).name} has {len(doc.scenes)} scene(s); gltf_scene "
                           f"{obj.gltf_scene} does not exist")
    roots = scene_roots(doc, obj.gltf_scene)
    clip = None
    duration = 0.0
    if obj.clip is not None:
        clip = find_clip(doc, obj.clip)
        if clip is None:
            names = ", ".join(repr(a.name) for a in doc.animations) or "none"
            fail("clip", f"{Path(doc.path).name} has no animation {obj.clip!r} (animations: {names})")
        duration = doc.animations[clip].duration
    out = ModelInfo(key=key, doc=doc, roots=roots, clip=clip, duration=duration)
    memo[(id(obj), key)] = out
    return out


def model_pose(info: ModelInfo, obj: m.SceneObject, t: float, tracks=None):
    """The model's pose at scene time ``t``: its clip, then the scene's tracks on its nodes
    (``tracks``: node name -> {position, rotation (Euler degrees), scale}) replacing parts of
    those nodes' transforms."""
    from ..motion.clips import animated, clip_time, pose
    values: dict = {}
    if info.clip is not None:
        ct = clip_time(obj.clip_start + obj.clip_speed * t, info.duration, obj.clip_loop)
        values = animated(info.doc.animations[info.clip], ct)
    if tracks:
        values = {k: dict(v) for k, v in values.items()}
        for node_name, keys in tracks.items():
            n = node_index(info.doc, node_name)
            if n is None:
                names = ", ".join(sorted({nd.name for nd in info.doc.nodes}))
                raise SceneError(f"{obj.name}: {Path(info.doc.path).name} has no node '{node_name}' "
                                 f"(nodes: {names})")
            here = values.setdefault(n, {})
            node = info.doc.nodes[n]
            if node.matrix is not None and not here:       # animate a matrix node from its decomposition
                here.update(_decompose(node.matrix))
            for key, value in keys.items():
                if key == "position":
                    here["translation"] = np.asarray(value, np.float64)
                elif key == "rotation":
                    here["rotation"] = _euler_quaternion(value)
                else:
                    here["scale"] = np.asarray(value, np.float64)
    return pose(info.doc, info.roots, values)


def node_index(doc: Document, name: str) -> int | None:
    """A node by its name (the first of that name), or by its index written as a number."""
    for i, node in enumerate(doc.nodes):
        if node.name == name:
            return i
    if name.isdigit() and int(name) < len(doc.nodes):
        return int(name)
    return None


def _euler_quaternion(degrees) -> np.ndarray:
    """(x, y, z, w) of the scene's Euler rotation R = Rz Ry Rx (degrees)."""
    from ..motion.tracks import quaternion
    w, x, y, z = (float(c) for c in quaternion(np.asarray(degrees, np.float64)))
    return np.array([x, y, z, w])


def _decompose(matrix: np.ndarray) -> dict[str, np.ndarray]:
    """T, R (quaternion x y z w), S of an affine matrix without shear."""
    mat = np.asarray(matrix, np.float64)
    t = mat[:3, 3].copy()
    s = np.linalg.norm(mat[:3, :3], axis=0)
    r = mat[:3, :3] / np.where(s > 0, s, 1.0)
    if np.linalg.det(r) < 0:
        s[0], r[:, 0] = -s[0], -r[:, 0]
    w = np.sqrt(max(0.0, 1.0 + r[0, 0] + r[1, 1] + r[2, 2])) / 2.0
    if w > 1e-6:
        q = np.array([(r[2, 1] - r[1, 2]) / (4 * w), (r[0, 2] - r[2, 0]) / (4 * w), (r[1, 0] - r[0, 1]) / (4 * w), w])
    else:                               # a half turn: from the largest diagonal
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        v = np.zeros(4)
        v[i] = np.sqrt(max(0.0, 1.0 + r[i, i] - r[j, j] - r[k, k])) / 2.0
        v[j] = (r[j, i] + r[i, j]) / (4 * v[i])
        v[k] = (r[k, i] + r[i, k]) / (4 * v[i])
        v[3] = (r[k, j] - r[j, k]) / (4 * v[i])
        q = v
    return {"translation": t, "rotation": q / np.linalg.norm(q), "scale": s}


def _instances(node) -> np.ndarray | None:
    """EXT_mesh_gpu_instancing: (K, 4, 4) instance matrices, or None."""
    if not node.instancing:
        return None
    from ..motion.clips import trs_matrix
    arrays = node.instancing
    k = len(next(iter(arrays.values())))
    t = arrays.get("TRANSLATION")
    r = arrays.get("ROTATION")
    s = arrays.get("SCALE")
    out = np.empty((k, 4, 4))
    for i in range(k):
        out[i] = trs_matrix(t[i] if t is not None else (0, 0, 0), r[i] if r is not None else (0, 0, 0, 1),
                            s[i] if s is not None else (1, 1, 1))
    return out


def _skin_rows(doc: Document, skin_index: int, world: np.ndarray) -> np.ndarray:
    """(J, 3, 4) float64: each joint's matrix (its world times its inverse bind), rows 0..2."""
    skin = doc.skins[skin_index]
    joints = np.asarray(skin.joints, np.int64)
    mats = world[joints] @ skin.inverse_bind[: len(joints)]
    return mats[:, :3, :]


def _skinned_positions(data: MeshData, rows: np.ndarray) -> np.ndarray:
    """CPU skinning of ``data``'s positions (for the bounds only)."""
    pos = np.concatenate([data.positions.astype(np.float64), np.ones((data.vertex_count, 1))], axis=1)
    out = np.zeros((data.vertex_count, 3))
    assert data.joints is not None and data.weights is not None
    for k in range(data.joints.shape[1]):
        j = np.clip(data.joints[:, k].astype(np.int64), 0, len(rows) - 1)
        w = data.weights[:, k].astype(np.float64)
        out += w[:, None] * np.einsum("nij,nj->ni", rows[j], pos)
    return out


def mode_extras(data: MeshData, point_size: float) -> tuple[dict[str, str], dict[str, str], list]:
    """What drawing ``data``'s lines or points adds: fragment defines (``UNLIT_IF_NO_NORMAL``),
    vertex defines (``POINTS``) and uniforms (``u_point_size``)."""
    extra: dict[str, str] = {}
    vdefines: dict[str, str] = {}
    uniforms: list = []
    if data.mode != "triangles":
        extra["UNLIT_IF_NO_NORMAL"] = "1"
        if data.mode == "points":
            vdefines["POINTS"] = "1"
            uniforms.append(("u_point_size", float(point_size)))
    return extra, vdefines, uniforms


def with_defines(prog: ProgramKey, *more: dict[str, str]) -> ProgramKey:
    defines = dict(prog.defines)
    for d in more:
        defines.update(d)
    return ProgramKey(prog.shader, tuple(sorted(defines.items())))


def _joint_count_define(n: int) -> int:
    size = 16
    while size < n:
        size *= 2
    return size


def _sphere_of_rows(model: np.ndarray, centre, radius) -> np.ndarray:
    c = model[:3, :3] @ np.asarray(centre, np.float64) + model[:3, 3]
    s = float(np.linalg.norm(model[:3, :3], axis=0).max())
    return np.array([c[0], c[1], c[2], radius * s])


def _box_corners(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def standin(library: AssetLibrary, key: str, obj: m.SceneObject, t: float = 0.0,
            info: ModelInfo | None = None) -> MeshData:
    """A stand-in mesh for placement, ``fit`` and framing: the eight corners of the model's
    box in the file's space, posed at scene time ``t`` (its clip, when ``info`` has one)."""
    from ..motion.clips import pose, scene_roots
    doc = library.gltf(key)
    p = model_pose(info, obj, t) if info is not None else pose(doc, scene_roots(doc, obj.gltf_scene))
    pts = []
    for i in p.order:
        node = doc.nodes[i]
        if node.mesh is None:
            continue
        weights = p.weights.get(i)
        for prim in doc.meshes[node.mesh].primitives:
            if not len(prim.positions):
                continue
            if prim.targets and weights is not None and np.any(weights[: len(prim.targets)] != 0):
                from dataclasses import replace

                from ..assets.gltf.primitives import morphed
                prim = replace(prim, positions=morphed(prim, weights[: len(prim.targets)])[0])
            if node.skin is not None and prim.joints is not None and prim.weights is not None:
                data = MeshData(positions=prim.positions, normals=prim.positions, uvs=prim.positions[:, :2],
                                indices=np.zeros((0, 3), np.uint32), joints=prim.joints.astype(np.float32),
                                weights=prim.weights)
                world = _skinned_positions(data, _skin_rows(doc, node.skin, p.world))
                pts.append(_box_corners(world.min(0), world.max(0)))
                continue
            local = np.asarray(prim.positions, np.float64)
            corners = np.concatenate([_box_corners(local.min(0), local.max(0)), np.ones((8, 1))], axis=1)
            inst = _instances(node)
            for mat in ([p.world[i]] if inst is None else [p.world[i] @ im for im in inst]):
                pts.append((corners @ mat.T)[:, :3])
    if pts:
        allp = np.concatenate(pts)
        box = _box_corners(allp.min(0), allp.max(0)).astype(np.float32)
    else:
        box = np.zeros((8, 3), np.float32)
    return MeshData(positions=box, normals=np.zeros_like(box), uvs=np.zeros((8, 2), np.float32),
                    indices=np.zeros((0, 3), np.uint32), groups=(), source=doc.path)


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
        rows_j = _skin_rows(doc, node.skin, ps.world) if skinned else None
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
                pts = _skinned_positions(data, rows_j)
                pts = pts @ model[:3, :3].T + model[:3, 3]
            else:
                c, r = data.bounding_sphere()
                sp = _sphere_of_rows(node_model, c, r)
                pts = np.array([sp[:3] - sp[3], sp[:3] + sp[3]])
            lo, hi = np.minimum(lo, pts.min(0)), np.maximum(hi, pts.max(0))
            kinds.append(_kind(b, obj, info, prim.material, mkey, data, mats, shadows, env,
                               rows_j if (skinned and data.joints is not None) else None, node_model))
        if not kinds:
            continue
        inst = _instances(node)
        if inst is None:
            worlds = node_model[None]
            centre = (lo + hi) * 0.5
            spheres = np.array([[*centre, float(np.linalg.norm(hi - lo)) * 0.5]])
        else:
            worlds = np.einsum("ij,njk->nik", node_model, inst)
            local_c, local_r = _local_sphere(b, info, node.mesh, mesh)
            spheres = np.stack([_sphere_of_rows(wm, local_c, local_r) for wm in worlds])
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
    shading = obj.shading
    if gmat is not None and gmat.unlit and obj.material is None and "shading" not in obj.model_fields_set:
        shading = "unlit"
    if params.uv_set == 1 and data.uvs1 is None:
        from dataclasses import replace
        params = replace(params, uv_set=0)
    prog = surface_program(shading, params.texture is not None, data.colors is not None, params,
                           shadows if obj.receive_shadows else (), environment=env)
    extra, vdefines, uniforms = mode_extras(data, obj.point_size)
    if joint_rows is not None:
        vdefines["SKINNED"] = str(data.joints.shape[1]) if data.joints is not None else "4"
        vdefines["JOINT_COUNT"] = str(_joint_count_define(len(joint_rows)))
        rows = np.zeros((_joint_count_define(len(joint_rows)), 3, 4), np.float32)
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
    whole angles). Intensities are used as given (candela, lux), like the Sample Viewer."""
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
                                       outer_cone=outer, attenuation=m.Attenuation(constant=0.0, linear=0.0,
                                                                                   quadratic=1.0), **common))
    return tuple(out)
