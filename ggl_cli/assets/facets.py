"""Triangle geometry shared by the PLY and STL loaders, and flat shading.

Owns face normals, smooth area-weighted vertex normals (what PLY and STL meshes get when the
file has none), welding vertices whose positions are exactly equal (STL stores every triangle's
corners separately), and :func:`flat_shaded`: every triangle its own three vertices with its
face normal, what a mesh drawn with ``smooth: false`` becomes. Pure numpy on arrays.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .meshdata import MeshData

#: The normal given to a vertex (or a face) whose faces have no area, so it has no direction.
FALLBACK_NORMAL = (0.0, 0.0, 1.0)


def _cross_columns(positions: np.ndarray, tris: np.ndarray, dtype: type = np.float32
                   ) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """(corner index columns (3 x (M,) intp), cross product columns (3 x (M,) float64)) of
    the triangles ``tris`` (M, 3): ``(b - a) x (c - a)``, the face normals scaled by twice
    the triangle areas, computed in ``dtype`` (see :func:`_cross`). In float32, coordinates
    beyond about 1e19 overflow (to inf): callers check and ask again for float64."""
    idx = [np.asarray(tris[:, k]).astype(np.intp) for k in range(3)]
    with np.errstate(over="ignore", invalid="ignore"):
        return idx, _cross(positions, idx, dtype)


def _cross(positions: np.ndarray, idx: list[np.ndarray], dtype: type,
           chunk: int = 1 << 14) -> list[np.ndarray]:
    """The cross products of :func:`_cross_columns`, ``chunk`` triangles at a time through
    small corner arrays of ``dtype`` (cache-sized, freed and reused): on a million triangles
    several times faster than whole (M, 3, 3) corner arrays, mostly by sparing the page
    faults of fresh temporaries."""
    m = len(idx[0])
    pts: np.ndarray = np.ascontiguousarray(positions, dtype)
    out = np.empty((3, m), np.float64)
    for s in range(0, m, chunk):
        e = min(s + chunk, m)
        a = np.take(pts, idx[0][s:e], axis=0)
        u = np.take(pts, idx[1][s:e], axis=0)
        u -= a
        v = np.take(pts, idx[2][s:e], axis=0)
        v -= a
        ut, vt = u.T, v.T
        out[0, s:e] = ut[1] * vt[2] - ut[2] * vt[1]
        out[1, s:e] = ut[2] * vt[0] - ut[0] * vt[2]
        out[2, s:e] = ut[0] * vt[1] - ut[1] * vt[0]
    return list(out)


def _unit_columns(cols: list[np.ndarray]) -> np.ndarray:
    """(K, 3) float32 unit vectors from three (K,) columns; zero-length ones become
    :data:`FALLBACK_NORMAL`."""
    ln = np.square(cols[0])
    ln += np.square(cols[1])
    ln += np.square(cols[2])
    np.sqrt(ln, out=ln)
    ok = ln > 1e-30
    ln[~ok] = 1.0
    out = np.empty((len(ln), 3), np.float32)
    for k in range(3):
        out[:, k] = cols[k] / ln
    if not ok.all():
        out[~ok] = FALLBACK_NORMAL
    return out


def face_normals(positions: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """(M, 3) float32 unit face normals (counter-clockwise winding); zero-area faces get
    :data:`FALLBACK_NORMAL`."""
    _, fn = _cross_columns(positions, tris)
    if not all(np.isfinite(c).all() for c in fn):
        _, fn = _cross_columns(positions, tris, np.float64)
    return _unit_columns(fn)


def smooth_normals(positions: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """(N, 3) float32 unit vertex normals: the sum of the normals of the faces around each
    vertex weighted by their areas. Vertices of no face, or of zero-area faces only, get
    :data:`FALLBACK_NORMAL`."""
    n = len(positions)
    if not len(tris):
        return _unit_columns([np.zeros(n)] * 3)
    for dtype in (np.float32, np.float64):
        idx, fn = _cross_columns(positions, tris, dtype)
        acc = []
        with np.errstate(over="ignore", invalid="ignore"):
            for w in fn:
                col = np.bincount(idx[0], w, n)
                col += np.bincount(idx[1], w, n)
                col += np.bincount(idx[2], w, n)
                acc.append(col)
        if all(np.isfinite(c).all() for c in acc):     # float32 did not overflow
            break
    return _unit_columns(acc)


def weld(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge rows of ``points`` (K, 3) float32 with exactly equal values (0.0 and -0.0 are
    equal; no NaN expected): ``(unique rows in order of first appearance, index of each
    input row's unique row)``."""
    p = np.ascontiguousarray(points, np.float32) + np.float32(0.0)     # -0.0 -> 0.0
    k = len(p)
    if k == 0:
        return p.reshape(0, 3), np.zeros(0, np.int64)
    bits = p.view(np.uint32).reshape(k, 3)
    xy = (bits[:, 0].astype(np.uint64) << np.uint64(32)) | bits[:, 1]
    order = np.lexsort((bits[:, 2], xy))             # stable: the first occurrence leads
    s_xy, s_z = xy[order], bits[order, 2]
    new = np.empty(k, bool)
    new[0] = True
    new[1:] = (s_xy[1:] != s_xy[:-1]) | (s_z[1:] != s_z[:-1])
    sorted_id = np.cumsum(new) - 1
    first = order[new]                                # first occurrence of each, key order
    rank = np.empty(len(first), np.int64)
    by_first = np.argsort(first, kind="stable")
    rank[by_first] = np.arange(len(first))
    inverse = np.empty(k, np.int64)
    inverse[order] = rank[sorted_id]
    return p[first[by_first]], inverse


def flat_shaded(mesh: MeshData) -> MeshData:
    """``mesh`` with every triangle made of its own three vertices, each with the triangle's
    unit face normal (zero-area triangles: :data:`FALLBACK_NORMAL`): faceted shading.

    Per-vertex attributes (uvs, colours, glTF's second uvs and skin streams) are carried to
    the new corners; triangle order, and so the groups and materials, are unchanged.
    Tangents are dropped (they belong to the old normals; the library derives them again
    where a normal map needs them). Meshes of lines or points are returned as they are.
    """
    if getattr(mesh, "mode", "triangles") != "triangles":
        return mesh
    tris = np.asarray(mesh.indices).reshape(-1, 3)
    corner = tris.reshape(-1)
    m = len(tris)
    normals = np.repeat(face_normals(mesh.positions, tris), 3, axis=0)
    changes: dict[str, object] = {
        "positions": np.ascontiguousarray(mesh.positions[corner], np.float32),
        "normals": normals,
        "uvs": np.ascontiguousarray(mesh.uvs[corner], np.float32),
        "indices": np.arange(3 * m, dtype=np.uint32).reshape(m, 3),
        "tangents": None,
        "sphere_memo": None,
        "vertex_memo": None,
    }
    for name in ("colors", "color_alpha", "uvs1", "joints", "weights"):
        arr = getattr(mesh, name, None)
        if arr is not None:
            changes[name] = np.ascontiguousarray(arr[corner])
    return replace(mesh, **changes)  # type: ignore[arg-type]
