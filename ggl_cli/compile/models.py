"""glTF models at an instant, shared by the producer (``gltf_objects.py``), placement and
framing (``objects.py``) and the model-file scene (``io/model_scene.py``): which objects are
models, the model's clip and pose at a time (its animation, then the scene's tracks on its
nodes: ``motion/clips.py``), skin matrices, the posed box (:func:`standin`), and the draw
extras of meshes that are not triangles (points, lines).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..assets.gltf.document import Document
from ..assets.library import AssetLibrary
from ..assets.meshdata import MeshData
from ..assets.models import is_gltf
from ..errors import Diagnostic, SceneError
from ..renderlist import COLOR_ATTRIBUTE, MESH_ATTRIBUTES, TANGENT_ATTRIBUTE, ProgramKey, VertexLayout
from ..schema import models as m


def is_model(obj: m.SceneObject) -> bool:
    return is_gltf(obj.mesh)


def mesh_layout(data: MeshData, tangents: bool = False) -> VertexLayout:
    """The vertex attributes of ``data``'s buffer, in its order (``MeshData.vertex_array``)."""
    attrs = list(MESH_ATTRIBUTES)
    if data.colors is not None:
        attrs.append(COLOR_ATTRIBUTE)
    if data.color_alpha is not None:
        attrs.append(("in_color_alpha", 1))
    if data.uvs1 is not None:
        attrs.append(("in_uv1", 2))
    for name, arr in (("in_joints", data.joints), ("in_weights", data.weights)):
        if arr is not None:
            attrs.extend((f"{name}{k}", 4) for k in range(arr.shape[1] // 4))
    if tangents:
        attrs.append(TANGENT_ATTRIBUTE)
    return VertexLayout(vertex=tuple(attrs))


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

    if loc is None:                     # where the object is written, for the message
        loc = next((here for o, here in m.iter_objects(b_parsed.scene.objects) if o is obj), None)

    def fail(field: str, message: str):
        line, col = (0, 0)
        path = field
        if loc is not None:
            line, col = b_parsed.marks.find(loc + (field,))
            from ..io.yamlmarks import dotted_path
            path = dotted_path(loc + (field,))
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


def node_instances(node) -> np.ndarray | None:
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


def skin_rows(doc: Document, skin_index: int, world: np.ndarray) -> np.ndarray:
    """(J, 3, 4) float64: each joint's matrix (its world times its inverse bind), rows 0..2."""
    skin = doc.skins[skin_index]
    joints = np.asarray(skin.joints, np.int64)
    mats = world[joints] @ skin.inverse_bind[: len(joints)]
    return mats[:, :3, :]


def skinned_positions(data: MeshData, rows: np.ndarray) -> np.ndarray:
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
    if data.mode != "triangles" and has_normals(data):    # some have normals: the others unlit
        extra["UNLIT_IF_NO_NORMAL"] = "1"
    if data.mode == "points":
        vdefines["POINTS"] = "1"
        uniforms.append(("u_point_size", float(point_size)))
    return extra, vdefines, uniforms


_HAS_NORMALS: dict[int, tuple[np.ndarray, bool]] = {}


def has_normals(data: MeshData) -> bool:
    """Whether any vertex of ``data`` has a normal (point clouds without them are drawn unlit);
    computed once per normals array."""
    hit = _HAS_NORMALS.get(id(data.normals))
    if hit is not None and hit[0] is data.normals:
        return hit[1]
    value = bool(np.any(data.normals))
    if len(_HAS_NORMALS) > 256:
        _HAS_NORMALS.clear()
    _HAS_NORMALS[id(data.normals)] = (data.normals, value)
    return value


def draw_shading(shading: str, data: MeshData) -> str:
    """The shading a mesh is drawn with: points and lines without any normal are unlit (their
    colour: the material's times the vertex colours), whatever the object says."""
    if data.mode != "triangles" and shading != "unlit" and not has_normals(data):
        return "unlit"
    return shading


def with_defines(prog: ProgramKey, *more: dict[str, str]) -> ProgramKey:
    defines = dict(prog.defines)
    for d in more:
        defines.update(d)
    return ProgramKey(prog.shader, tuple(sorted(defines.items())))


def joint_count_define(n: int) -> int:
    size = 16
    while size < n:
        size *= 2
    return size


def sphere_of_rows(model: np.ndarray, centre, radius) -> np.ndarray:
    c = model[:3, :3] @ np.asarray(centre, np.float64) + model[:3, 3]
    s = float(np.linalg.norm(model[:3, :3], axis=0).max())
    return np.array([c[0], c[1], c[2], radius * s])


def box_corners(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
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
                world = skinned_positions(data, skin_rows(doc, node.skin, p.world))
                pts.append(box_corners(world.min(0), world.max(0)))
                continue
            local = np.asarray(prim.positions, np.float64)
            corners = np.concatenate([box_corners(local.min(0), local.max(0)), np.ones((8, 1))], axis=1)
            inst = node_instances(node)
            for mat in ([p.world[i]] if inst is None else [p.world[i] @ im for im in inst]):
                pts.append((corners @ mat.T)[:, :3])
    if pts:
        allp = np.concatenate(pts)
        box = box_corners(allp.min(0), allp.max(0)).astype(np.float32)
    else:
        box = np.zeros((8, 3), np.float32)
    return MeshData(positions=box, normals=np.zeros_like(box), uvs=np.zeros((8, 2), np.float32),
                    indices=np.zeros((0, 3), np.uint32), groups=(), source=doc.path)

