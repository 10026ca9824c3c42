"""OBJ triangulation: face buckets -> triangles, plus polygon normals.

Owns turning every bucket into triangles in file order: triangles as they are, quads split
along the diagonal inside them, other convex polygons fanned, concave ones ear-clipped (up to
``_EAR_CLIP_MAX`` corners; larger ones are fanned with a warning). Polygon normals (Newell's
method, length 2 * area) come with them for the normal generation in :mod:`.vertices`.
"""

from __future__ import annotations

import numpy as np

from ...errors import Warnings
from .faces import _FaceBucket
from .text import _Text

_EAR_CLIP_MAX = 4096                   # concave polygons larger than this are fanned (warned)


# ----------------------------------------------------------------------------- triangulation

def _newell(P: np.ndarray) -> np.ndarray:
    """Polygon normals (m, 3), length = 2 * area, for polygons P (m, n, 3)."""
    c = P.mean(axis=1, keepdims=True)
    Q = P - c
    R = np.roll(Q, -1, axis=1)
    return np.cross(Q, R).sum(axis=1)


def _triangulate(buckets: list[_FaceBucket], positions: np.ndarray, t: _Text,
                 warnings: Warnings, need_normals: bool):
    """Triangles (v, t, n, line, polygon id) from every bucket, plus polygon normals
    (length 2 * area; only computed when some normals must be generated)."""
    tv, tt, tn, tl, tp, pnorm = [], [], [], [], [], []
    poly_base = 0
    for b in buckets:
        m, n = b.v.shape
        polys = np.arange(poly_base, poly_base + m)
        poly_base += m
        if n == 3:
            tv.append(b.v)
            tt.append(b.t)
            tn.append(b.nn)
            tl.append(b.line)
            tp.append(polys)
            if need_normals:
                P = positions[b.v]
                pnorm.append(np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]))
            continue
        if n == 4:
            N, cols = _triangulate_quads(positions, b.v)    # (m, 6) corner numbers
            pnorm.append(N)
            tv.append(np.take_along_axis(b.v, cols, axis=1).reshape(-1, 3))
            tt.append(np.take_along_axis(b.t, cols, axis=1).reshape(-1, 3))
            tn.append(np.take_along_axis(b.nn, cols, axis=1).reshape(-1, 3))
            tl.append(np.repeat(b.line, 2))
            tp.append(np.repeat(polys, 2))
            continue
        P = positions[b.v]
        N = _newell(P)
        pnorm.append(N)
        local = _triangulate_bucket(P, N, t, b, warnings)   # (m, n-2, 3) corner numbers
        rows = np.arange(m)[:, None, None]
        tv.append(b.v[rows, local].reshape(-1, 3))
        tt.append(b.t[rows, local].reshape(-1, 3))
        tn.append(b.nn[rows, local].reshape(-1, 3))
        k = local.shape[1]
        tl.append(np.repeat(b.line, k))
        tp.append(np.repeat(polys, k))
    if len(buckets) == 1:
        return tv[0], tt[0], tn[0], tl[0], tp[0], (pnorm[0] if pnorm else None)
    cat = np.concatenate
    tri_line = cat(tl)
    order = np.argsort(tri_line, kind="stable")   # file order across buckets
    return (cat(tv)[order], cat(tt)[order], cat(tn)[order], tri_line[order], cat(tp)[order],
            cat(pnorm) if need_normals else None)


_QUAD_AC = np.array([0, 1, 2, 0, 2, 3])      # split along diagonal 0-2
_QUAD_BD = np.array([1, 2, 3, 1, 3, 0])      # split along diagonal 1-3


def _triangulate_quads(positions: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Quads ABCD: (vector areas (m, 3), corner numbers (m, 6) of their two triangles).

    Diagonal AC lies inside a simple quad exactly when triangles ABC and ACD turn the same
    way; otherwise B or D is the reflex corner and diagonal BD is used. ABC + ACD is the
    polygon's vector area whichever diagonal is right.
    """
    A, B, C, D = (positions[v[:, i]] for i in range(4))
    AC = C - A
    n1 = np.cross(B - A, AC)
    n2 = np.cross(AC, D - A)
    flip = np.einsum("ij,ij->i", n1, n2) < 0
    cols = np.where(flip[:, None], _QUAD_BD, _QUAD_AC)
    return n1 + n2, cols


def _triangulate_bucket(P: np.ndarray, N: np.ndarray, t: _Text, b: _FaceBucket,
                        warnings: Warnings) -> np.ndarray:
    m, n, _ = P.shape
    fan = np.stack([np.zeros(n - 2, np.int64), np.arange(1, n - 1), np.arange(2, n)], axis=1)
    local = np.broadcast_to(fan, (m, n - 2, 3)).copy()
    E = np.roll(P, -1, axis=1) - P                        # edge i: corner i -> i+1
    turn = np.cross(np.roll(E, 1, axis=1), E)             # at corner i
    dots = np.einsum("mij,mj->mi", turn, N)
    scale = np.linalg.norm(turn, axis=2) * np.linalg.norm(N, axis=1)[:, None]
    reflex = dots < -1e-9 * scale
    concave = np.flatnonzero(reflex.any(axis=1))
    if len(concave) == 0:
        return local
    big = False
    for k in concave.tolist():
        if n > _EAR_CLIP_MAX:
            big = True
            continue
        local[k] = _ear_clip(P[k], N[k])
    if big:
        warnings.warn(t.path, f"concave polygons with more than {_EAR_CLIP_MAX} vertices were "
                              "triangulated as fans", t.lineno(int(b.line[0])))
    return local


def _ear_clip(P: np.ndarray, N: np.ndarray) -> np.ndarray:
    """Triangulate one polygon (n, 3) lying around normal N; returns (n-2, 3) corner numbers.

    Always returns n-2 triangles: degenerate input falls back to clipping the flattest corner.
    """
    n = len(P)
    ax = int(np.argmax(np.abs(N)))
    keep = [i for i in range(3) if i != ax]
    xy = P[:, keep].astype(np.float64)
    if N[ax] < 0:                      # make the projected polygon counter-clockwise
        xy = xy[:, ::-1]
    xy = xy - xy.mean(axis=0)
    span = float(np.abs(xy).max()) or 1.0
    eps = 1e-12 * span * span
    idx = list(range(n))
    out = []

    def cross(a, b, c):
        return ((xy[b, 0] - xy[a, 0]) * (xy[c, 1] - xy[a, 1])
                - (xy[b, 1] - xy[a, 1]) * (xy[c, 0] - xy[a, 0]))

    while len(idx) > 3:
        L = len(idx)
        arr = np.asarray(idx)
        prev = np.roll(arr, 1)
        nxt = np.roll(arr, -1)
        a, b_, c = xy[prev], xy[arr], xy[nxt]
        cr = (b_[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b_[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
        convex = cr > eps
        reflex_pts = arr[cr <= eps]
        found = -1
        for j in np.flatnonzero(convex).tolist():
            pa, pb, pc = prev[j], arr[j], nxt[j]
            cand = reflex_pts[(reflex_pts != pa) & (reflex_pts != pb) & (reflex_pts != pc)]
            if len(cand):
                q = xy[cand]
                d1 = _cross2(xy[pa], xy[pb], q)
                d2 = _cross2(xy[pb], xy[pc], q)
                d3 = _cross2(xy[pc], xy[pa], q)
                inside = (d1 >= -eps) & (d2 >= -eps) & (d3 >= -eps)
                # a reflex vertex coinciding with a triangle corner does not block the ear
                same = np.all(np.isclose(q[:, None, :], xy[[pa, pb, pc]][None], atol=0, rtol=0),
                              axis=2).any(axis=1)
                if (inside & ~same).any():
                    continue
            found = j
            break
        if found < 0:
            found = int(np.argmax(cr)) if L > 0 else 0
        out.append((int(prev[found]), int(arr[found]), int(nxt[found])))
        idx.pop(found)
    out.append((idx[0], idx[1], idx[2]))
    return np.asarray(out, np.int64)


def _cross2(a: np.ndarray, b: np.ndarray, q: np.ndarray) -> np.ndarray:
    return (b[0] - a[0]) * (q[:, 1] - a[1]) - (b[1] - a[1]) * (q[:, 0] - a[0])
