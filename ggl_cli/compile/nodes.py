"""A glTF file's nodes as the object's children for framing and follow rigs (CONTRACT.md
"Model files"): ``<object>.<node>`` names a node of a glTF object's file (its name, or its
index); :func:`node_frame` is where it is (scale removed, as a follow rig reads an object) and
:func:`node_spheres` the posed bounds of the meshes under it (what ``frame:`` encloses).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..assets.library import AssetLibrary
from ..assets.models import primitive_key
from ..errors import SceneError
from .models import box_corners, is_model, model_info, model_pose, node_index, skin_rows, skinned_positions
from .objects import placement


def split_node_ref(table, name: str) -> tuple[int, str] | None:
    """(object index, node name) of ``<glTF object>.<node>``, None when ``name`` is an object's
    own name or names no glTF object's node."""
    if name in table.names:
        return None
    parts = name.split(".")
    for k in range(len(parts) - 1, 0, -1):
        owner = ".".join(parts[:k])
        if owner in table.names:
            i = table.names.index(owner)
            if is_model(table.objects[i]):
                return i, ".".join(parts[k:])
    return None


def _node_pose(parsed, library: AssetLibrary, inst, ref: tuple[int, str]):
    i, node_name = ref
    table = inst.objects
    obj = table.objects[i]
    p = placement(parsed, library, table, inst.time)
    key = p.mesh_keys[int(table.kind_index[i])]
    info = model_info(parsed, library, obj, key)
    n = node_index(info.doc, node_name)
    if n is None:
        names = ", ".join(sorted({nd.name for nd in info.doc.nodes}))
        raise SceneError(f"{table.names[i]}: {Path(info.doc.path).name} has no node '{node_name}' (nodes: {names})")
    ps = model_pose(info, obj, inst.time, inst.nodes.get(table.names[i]))
    return info, ps, n, p.model[i]


def node_frame(parsed, library: AssetLibrary, inst, ref: tuple[int, str]) -> np.ndarray:
    """(4, 4) a glTF node's world matrix at the instant with its scale removed (as a follow
    rig reads an object's)."""
    _, ps, n, model = _node_pose(parsed, library, inst, ref)
    from ..motion.rigs import unscaled
    return unscaled(model @ ps.world[n])


def node_spheres(parsed, library: AssetLibrary, inst, ref: tuple[int, str]) -> np.ndarray:
    """(k, 4) world bounding spheres of the meshes in a glTF node's subtree at the instant (a
    node without meshes: a point at its origin)."""
    info, ps, n, model = _node_pose(parsed, library, inst, ref)
    pts = _subtree_points(library, info, ps, n)
    if not len(pts):                   # joints: the skinned vertices they move the most
        pts = _joint_points(library, info, ps, n)
    if not len(pts):                   # an empty node: a small sphere about its origin
        c = (model @ ps.world[n])[:3, 3]
        return np.array([[c[0], c[1], c[2], 0.05 * _model_radius(library, info, ps, model)]])
    world = pts @ model[:3, :3].T + model[:3, 3]
    lo, hi = world.min(0), world.max(0)
    centre = (lo + hi) * 0.5
    return np.array([[*centre, float(np.linalg.norm(hi - lo)) * 0.5]])


def _subtree_points(library: AssetLibrary, info, ps, node: int) -> np.ndarray:
    """(k, 3) in the file's space: the posed box corners of every mesh under ``node``."""
    doc = info.doc
    out = []
    stack = [node]
    while stack:
        n = stack.pop()
        nd = doc.nodes[n]
        stack.extend(nd.children)
        if nd.mesh is None:
            continue
        weights = ps.weights.get(n)
        for pi, prim in enumerate(doc.meshes[nd.mesh].primitives):
            w = None
            if prim.targets and weights is not None and np.any(weights[: len(prim.targets)] != 0):
                w = tuple(float(x) for x in weights[: len(prim.targets)])
            data = library.mesh(primitive_key(info.key, nd.mesh, pi, w))
            if not data.vertex_count:
                continue
            if nd.skin is not None and data.joints is not None and data.weights is not None:
                pts = skinned_positions(data, skin_rows(doc, nd.skin, ps.world))
            else:
                pos = np.asarray(data.positions, np.float64)
                corners = np.concatenate([box_corners(pos.min(0), pos.max(0)), np.ones((8, 1))], axis=1)
                pts = (corners @ ps.world[n].T)[:, :3]
            out.append(box_corners(pts.min(0), pts.max(0)))
    return np.concatenate(out) if out else np.zeros((0, 3))


def frame_reader(parsed, library: AssetLibrary, inst):
    """``frame_of(name)`` for ``motion.rigs.camera_at``: a glTF node's frame at the instant."""
    def frame_of(name: str) -> np.ndarray:
        ref = split_node_ref(inst.objects, name)
        if ref is None:
            raise SceneError(f"camera.rig.object: no object or glTF node named '{name}'")
        return node_frame(parsed, library, inst, ref)
    return frame_of


def _subtree(doc, node: int) -> set[int]:
    out, stack = set(), [node]
    while stack:
        n = stack.pop()
        out.add(n)
        stack.extend(doc.nodes[n].children)
    return out


def _joint_points(library: AssetLibrary, info, ps, node: int) -> np.ndarray:
    """(k, 3) posed vertices (the file's space) whose heaviest joint is in ``node``'s subtree."""
    doc = info.doc
    joints_here = _subtree(doc, node)
    out = []
    for n in ps.order:
        nd = doc.nodes[n]
        if nd.mesh is None or nd.skin is None:
            continue
        skin = doc.skins[nd.skin]
        mine = np.array([j in joints_here for j in skin.joints])
        if not mine.any():
            continue
        rows = skin_rows(doc, nd.skin, ps.world)
        for pi, _prim in enumerate(doc.meshes[nd.mesh].primitives):
            data = library.mesh(primitive_key(info.key, nd.mesh, pi))
            if data.joints is None or data.weights is None or not data.vertex_count:
                continue
            heaviest = data.joints[np.arange(data.vertex_count), np.argmax(data.weights, axis=1)].astype(np.int64)
            pick = mine[np.clip(heaviest, 0, len(mine) - 1)]
            if pick.any():
                out.append(skinned_positions(data, rows)[pick])
    return np.concatenate(out) if out else np.zeros((0, 3))


def _model_radius(library: AssetLibrary, info, ps, model: np.ndarray) -> float:
    pts = []
    for n in ps.order:
        if info.doc.nodes[n].mesh is not None:
            pts.append(_subtree_points(library, info, ps, n))
    if not pts or not sum(len(p) for p in pts):
        return 1.0
    allp = np.concatenate(pts) @ model[:3, :3].T
    return max(float(np.linalg.norm(allp.max(0) - allp.min(0))) * 0.5, 1e-6)
