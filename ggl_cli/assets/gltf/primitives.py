"""A glTF primitive as the renderer's :class:`~ggl_cli.assets.meshdata.MeshData`.

- Modes: triangle strips and fans become triangle lists (strips alternate their winding as
  the specification says, so every triangle keeps the strip's front side), line strips and
  loops become line lists, points stay points; unindexed primitives get ``arange`` indices.
- Missing normals on triangles: flat normals (the specification's MUST), so every corner gets
  its own vertex. Lines and points without normals keep zero normals, which the surface
  shaders draw unlit (``UNLIT_IF_NO_NORMAL``).
- UVs are stored in the renderer's convention (v up, an image's first row at v = 1), that
  is ``v = 1 - v_gltf``; ``uv_matrix`` turns a glTF texture transform into that convention.
- COLOR_0's RGB becomes the vertex colour and its alpha (kept only where some vertex is not
  opaque) the vertex alpha: both multiply the base colour's.
- Morph targets are applied by :func:`morphed` (on the CPU: the weights of a frame).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..meshdata import MeshData, MeshGroup
from .document import (
    LINE_LOOP,
    LINE_STRIP,
    LINES,
    POINTS,
    TRIANGLE_FAN,
    TRIANGLE_STRIP,
    TRIANGLES,
    Primitive,
    TextureTransform,
)

MODE_NAMES = {POINTS: "points", LINES: "lines", LINE_LOOP: "lines", LINE_STRIP: "lines",
              TRIANGLES: "triangles", TRIANGLE_STRIP: "triangles", TRIANGLE_FAN: "triangles"}


def elements(mode: int, indices: np.ndarray) -> np.ndarray:
    """(M, k) uint32 index elements of a primitive in ``mode`` (k = 3, 2 or 1)."""
    idx = np.asarray(indices, np.uint32)
    n = len(idx)
    if mode == TRIANGLES:
        return idx[: n - n % 3].reshape(-1, 3)
    if mode == TRIANGLE_STRIP:
        if n < 3:
            return np.zeros((0, 3), np.uint32)
        i = np.arange(n - 2)
        even = (i % 2) == 0
        a = np.where(even, idx[i], idx[i + 1])
        b = np.where(even, idx[i + 1], idx[i])
        return np.stack([a, b, idx[i + 2]], axis=1).astype(np.uint32)
    if mode == TRIANGLE_FAN:
        if n < 3:
            return np.zeros((0, 3), np.uint32)
        i = np.arange(1, n - 1)
        return np.stack([np.full(n - 2, idx[0]), idx[i], idx[i + 1]], axis=1).astype(np.uint32)
    if mode == LINES:
        return idx[: n - n % 2].reshape(-1, 2)
    if mode == LINE_STRIP:
        if n < 2:
            return np.zeros((0, 2), np.uint32)
        return np.stack([idx[:-1], idx[1:]], axis=1)
    if mode == LINE_LOOP:
        if n < 2:
            return np.zeros((0, 2), np.uint32)
        return np.stack([idx, np.roll(idx, -1)], axis=1)
    return idx.reshape(-1, 1)


def _flat(prim: Primitive, tris: np.ndarray) -> tuple[dict[str, np.ndarray | None], np.ndarray]:
    """Every corner its own vertex with its face's normal (the arrays, and the new indices)."""
    corners = tris.reshape(-1)
    out: dict[str, np.ndarray | None] = {}
    for name in ("positions", "tangents", "uv0", "uv1", "colors", "joints", "weights"):
        arr = getattr(prim, name)
        out[name] = None if arr is None else np.ascontiguousarray(arr[corners])
    pos = out["positions"]
    assert pos is not None
    p = np.asarray(pos, np.float32).reshape(-1, 3, 3)
    e1 = p[:, 1] - p[:, 0]
    e2 = p[:, 2] - p[:, 0]
    n = np.empty_like(e1)          # the cross product by components: np.cross is several times slower
    n[:, 0] = e1[:, 1] * e2[:, 2] - e1[:, 2] * e2[:, 1]
    n[:, 1] = e1[:, 2] * e2[:, 0] - e1[:, 0] * e2[:, 2]
    n[:, 2] = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    length = np.sqrt(np.einsum("ij,ij->i", n, n))
    ok = length > 0
    n[ok] /= length[ok, None]
    n[~ok] = (0.0, 0.0, 1.0)       # a degenerate triangle faces +Z
    normals = np.empty((len(n), 3, 3), np.float32)
    normals[:] = n[:, None, :]
    out["normals"] = normals.reshape(-1, 3)
    return out, np.arange(len(corners), dtype=np.uint32).reshape(-1, 3)


def primitive_mesh(prim: Primitive, source: str, material: str | None,
                   targets_positions: np.ndarray | None = None,
                   targets_normals: np.ndarray | None = None) -> MeshData:
    """``prim`` (positions possibly replaced by morphed ones) as an indexed MeshData."""
    if targets_positions is not None or targets_normals is not None:
        prim = replace(prim, positions=targets_positions if targets_positions is not None else prim.positions,
                       normals=targets_normals if targets_normals is not None else prim.normals)
    n = len(prim.positions)
    idx = prim.indices if prim.indices is not None else np.arange(n, dtype=np.uint32)
    els = elements(prim.mode, idx)
    mode = MODE_NAMES[prim.mode]
    arrays: dict[str, np.ndarray | None]
    if prim.normals is None and mode == "triangles":
        arrays, els = _flat(prim, els)
    else:
        arrays = {name: getattr(prim, name) for name in ("positions", "normals", "tangents", "uv0", "uv1",
                                                         "colors", "joints", "weights")}
        if arrays["normals"] is None:
            arrays["normals"] = np.zeros((n, 3), np.float32)
    count = len(arrays["positions"])  # type: ignore[arg-type]

    def uv(a: np.ndarray | None) -> np.ndarray | None:
        if a is None:
            return None
        out = np.array(a, np.float32)
        out[:, 1] = 1.0 - out[:, 1]
        return out
    uv0 = uv(arrays["uv0"])
    colors = arrays["colors"]
    joints = arrays["joints"]
    weights = arrays["weights"]
    # the file's normals as they are: the surface shaders normalise per pixel (quantized ones
    # are not quite unit length), as the glTF Sample Viewer does
    normals = np.asarray(arrays["normals"], np.float32)
    return MeshData(
        positions=np.asarray(arrays["positions"], np.float32),
        normals=normals,
        uvs=uv0 if uv0 is not None else np.zeros((count, 2), np.float32),
        indices=np.ascontiguousarray(els, np.uint32),
        colors=None if colors is None else np.ascontiguousarray(colors[:, :3], np.float32),
        color_alpha=None if colors is None or bool(np.all(colors[:, 3] >= 1.0))
        else np.ascontiguousarray(colors[:, 3:4], np.float32),
        uvs1=uv(arrays["uv1"]),
        joints=None if joints is None else joints.astype(np.float32),
        weights=None if weights is None else np.asarray(weights, np.float32),
        groups=(MeshGroup(material, 0, len(els)),),
        source=source, source_positions=n, mode=mode)


def file_tangents(prim: Primitive, mesh: MeshData) -> np.ndarray | None:
    """The file's TANGENT attribute in ``mesh``'s vertex order (None: absent, or the mesh was
    unwelded for flat normals, when the file's tangents no longer fit its vertices)."""
    if prim.tangents is None or len(prim.tangents) != mesh.vertex_count:
        return None
    t = np.array(prim.tangents, np.float32)
    t[:, 1] = -t[:, 1]           # v flipped: the bitangent's direction flips, the tangent's v too
    t[:, 3] = -t[:, 3]
    return t


def morphed(prim: Primitive, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """Positions and normals with the morph targets' displacements weighted in."""
    pos = prim.positions.astype(np.float32).copy()
    nrm = None if prim.normals is None else prim.normals.astype(np.float32).copy()
    for w, target in zip(weights, prim.targets):
        if w == 0.0:
            continue
        if "POSITION" in target:
            pos += np.float32(w) * target["POSITION"]
        if nrm is not None and "NORMAL" in target:
            nrm += np.float32(w) * target["NORMAL"]
    return pos, nrm


_FLIP = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 1.0], [0.0, 0.0, 1.0]])


def uv_matrix(t: TextureTransform | None) -> np.ndarray:
    """(3, 3) KHR_texture_transform's ``T * R * S`` in the renderer's uv convention (v up)."""
    if t is None:
        return np.eye(3)
    c, s = np.cos(t.rotation), np.sin(t.rotation)
    translation = np.array([[1.0, 0.0, t.offset[0]], [0.0, 1.0, t.offset[1]], [0.0, 0.0, 1.0]])
    rotation = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])   # TextureTransformTest's markers say so
    scale = np.diag([t.scale[0], t.scale[1], 1.0])
    return _FLIP @ translation @ rotation @ scale @ _FLIP
