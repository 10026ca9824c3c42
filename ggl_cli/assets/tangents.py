"""Per-vertex tangents for normal mapping: positions, normals, uvs, indices -> (N, 4) float32.

Owns the tangent frame a tangent-space normal map is decoded in (``lit.frag``:
``N = normalize(x * T + y * B + z * Ng)`` with ``B = w * cross(Ng, T)``), computed the way
MikkTSpace computes it, so maps baked by Blender, Substance or xNormal (all MikkTSpace) come out
as baked. Pure numpy, vectorised over triangles and corners: about 10 ms for 50k triangles.

Which way the frame points, given how this project stores uvs and uploads images:

* uvs are used as stored (OBJ ``vt`` and the built-in meshes: v up, (0, 0) at the bottom-left
  of the image); :class:`..images.ImageData` keeps row 0 = the top row of the file, and the
  texture upload reverses the rows (``pixels[::-1]``) so GL's t = 0 is the file's bottom row
  and the shader samples at t = v. Hence v = 1 is the top row of the image as a person sees it.
* ``T`` (xyz) points along increasing u: toward the image's right-hand column.
* ``B = w * cross(N, T)`` points along increasing v: toward the **top row of the image file**
  (decreasing row index, row 0 of the PNG). So a texel (0, 1, 0) (RGB 128, 255, 128) tilts the
  shading normal toward where the image's top edge lies on the surface, and (1, 0, 0) toward
  its right edge. This is the "OpenGL" / Y+ convention of glTF, Blender and Substance's OpenGL
  preset; a DirectX (Y-) map needs its green channel inverted.
* The frame follows the mesh's own uvs: a material ``uv_scale`` / ``uv_offset`` is applied in
  the shader after this, so a negative ``uv_scale`` component mirrors the map against it.

The MikkTSpace steps followed, per triangle and corner:

1. The triangle's dP/du and dP/dv from the uv-derivative formula (Mikkelsen's eq. 18/19),
   each normalised; a triangle with zero uv area, or whose dP/du or dP/dv is zero, is skipped
   (it contributes nothing, and produces no NaN).
2. At each corner both are projected into the plane of that corner's vertex normal and
   normalised again, then weighted by the corner angle (between its two edges, themselves
   projected into the normal's plane) and summed per vertex.
3. The vertex tangent is the sum of step 2 Gram-Schmidt orthogonalised against the vertex
   normal and normalised; a vertex with nothing accumulated (unused, or only degenerate
   triangles) gets an arbitrary unit vector perpendicular to its normal and w = +1.
4. ``w = +1`` when ``cross(N, T)`` points the same way as the accumulated dP/dv, else ``-1``.

What differs from the full C algorithm, none of which matters for the project's own meshes:

* MikkTSpace splits a vertex whose corners disagree in handedness (a mirrored-uv seam that
  shares vertices) into one tangent space per handedness, and likewise a vertex whose corners
  form fans not connected through edges. It returns a tangent per *corner*; one per vertex is
  returned here (the index buffer is reused), so such a vertex gets the angle-weighted blend
  and the majority's handedness. The OBJ loader and the built-in meshes split vertices at uv
  seams already, so mirrored halves do not share vertices.
* MikkTSpace welds corners with bit-identical position, normal and uv even where the index
  buffer does not; here the index buffer decides what is shared.
* MikkTSpace's w is the sign of the uv area (the triangle's winding against its uv mapping);
  here it comes from the vertex normal (step 4). They agree wherever the winding agrees with
  the normal (counter-clockwise seen from the side the normal points to).
* Arithmetic is float64 (MikkTSpace: float32), and "zero" is a tiny threshold, not FLT_MIN.
"""

from __future__ import annotations

import numpy as np

_TINY = 1e-30      # below this a squared length (or uv area) counts as zero

# Vectors are kept as (3, K) arrays, one row per component: numpy's elementwise work on three
# long rows is several times faster than on (K, 3) rows (no strided inner loop, no einsum).


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _unit(a: np.ndarray) -> np.ndarray:
    """Columns of ``a`` (3, K) scaled to unit length; zero columns stay zero (no NaN)."""
    sq = _dot(a, a)
    ok = sq > _TINY
    inv = np.zeros_like(sq)
    np.sqrt(sq, out=inv, where=ok)
    np.divide(1.0, inv, out=inv, where=ok)
    return a * inv


def _reject(a: np.ndarray, n: np.ndarray) -> np.ndarray:
    """``a`` minus its component along the unit ``n`` (column by column)."""
    return a - _dot(a, n) * n


def _perpendicular(n: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to each unit column of ``n`` (3, K): +x made perpendicular
    (MikkTSpace's default tangent is +x), or the least aligned axis where ``n`` is close to +-x."""
    axis = np.zeros_like(n)
    axis[0] = 1.0
    near_x = np.flatnonzero(np.abs(n[0]) > 0.9)
    axis[0, near_x] = 0.0
    axis[1 + np.argmin(np.abs(n[1:, near_x]), axis=0), near_x] = 1.0
    return _unit(_reject(axis, n))


def _fans(v: np.ndarray, nxt: np.ndarray, prv: np.ndarray, flipped: np.ndarray, n: int) -> np.ndarray:
    """A label per corner: two corners of a vertex share it when their triangles are joined around
    the vertex through shared edges and have the same uv orientation (MikkTSpace's groups).

    ``v``, ``nxt``, ``prv``: each corner's vertex and the triangle's next and previous vertex;
    ``flipped``: the corner's triangle has negative uv area. Each corner has two edges, keyed
    (vertex, other end, orientation); corners whose keys match are joined, and labels (the
    smallest corner number of the fan) spread by repeated minimum with pointer jumping: a few
    vectorised passes, however large the mesh.
    """
    k = len(v)
    base = v.astype(np.int64) * n
    o = flipped.astype(np.int64)
    keys = np.concatenate([(base + nxt) * 2 + o, (base + prv) * 2 + o])
    order = np.argsort(keys, kind="stable")      # timsort: runs of a mesh's keys are partly sorted
    ks = keys[order]
    first = np.empty(len(ks), bool)
    first[:1] = True
    np.not_equal(ks[1:], ks[:-1], out=first[1:])
    starts = np.flatnonzero(first)
    run = np.empty(len(ks), np.intp)
    run[order] = np.cumsum(first) - 1               # each key's run of equal keys
    run_a, run_b = run[:k], run[k:]
    owner = order % k                               # the corner of each sorted key
    label = np.arange(k)
    while k:
        run_min = np.minimum.reduceat(label[owner], starts)
        new = np.minimum(label, np.minimum(run_min[run_a], run_min[run_b]))
        new = new[new]
        if np.array_equal(new, label):
            break
        label = new
    return label


def vertex_tangents(positions: np.ndarray, normals: np.ndarray, uvs: np.ndarray,
                    indices: np.ndarray) -> np.ndarray:
    """MikkTSpace-style tangents: (N, 4) float32, xyz the unit tangent, w = +1 or -1.

    ``positions`` and ``normals`` (N, 3), ``uvs`` (N, 2) as stored in the mesh (v up),
    ``indices`` (M, 3). The tangent points along increasing u (toward the image's right
    edge) and is perpendicular to the vertex normal; the bitangent ``w * cross(normal,
    tangent)`` points along increasing v, toward the top row of the image file (see the
    module docstring for the full convention and what differs from MikkTSpace).
    """
    pos = np.ascontiguousarray(np.asarray(positions, np.float32).reshape(-1, 3).T)   # (3, N)
    nrm = _unit(np.ascontiguousarray(np.asarray(normals, np.float32).reshape(-1, 3).T))
    uv = np.ascontiguousarray(np.asarray(uvs, np.float32).reshape(-1, 2).T)
    idx = np.asarray(indices).reshape(-1, 3)
    n, m = pos.shape[1], len(idx)
    if nrm.shape[1] != n or uv.shape[1] != n:
        raise ValueError(f"positions, normals and uvs differ in length ({n}, {nrm.shape[1]}, {uv.shape[1]})")
    if m and (int(idx.min()) < 0 or int(idx.max()) >= n):
        raise ValueError(f"indices out of range for {n} vertices")
    i0, i1, i2 = (idx[:, k].astype(np.intp) for k in range(3))

    # per triangle: normalised dP/du and dP/dv (eq. 18/19 over the signed uv area)
    p0 = np.take(pos, i0, axis=1)
    d1, d2 = np.take(pos, i1, axis=1) - p0, np.take(pos, i2, axis=1) - p0
    t0 = np.take(uv, i0, axis=1)
    t21, t31 = np.take(uv, i1, axis=1) - t0, np.take(uv, i2, axis=1) - t0
    area = t21[0] * t31[1] - t21[1] * t31[0]            # twice the signed uv area
    dpdu = t31[1] * d1 - t21[1] * d2
    dpdv = t21[0] * d2 - t31[0] * d1
    good = (np.abs(area) > _TINY) & (_dot(dpdu, dpdu) > _TINY) & (_dot(dpdv, dpdv) > _TINY)
    sign = np.where(good, np.sign(area), np.float32(0.0))   # skipped triangles contribute zero
    tri_s, tri_t = _unit(dpdu) * sign, _unit(dpdv) * sign

    # per corner, corner-major (all first corners, then all second, then all third): the corner
    # angle between its edges and dP/du, both in the plane of the corner's vertex normal
    v = np.concatenate([i0, i1, i2])
    d21 = d2 - d1
    edges = ((d2, d1), (-d1, d21), (-d21, -d2))        # corner -> previous, corner -> next corner
    weight = np.empty(3 * m, np.float32)
    s = np.empty((3, 3 * m), np.float32)
    for k, (to_prev, to_next) in enumerate(edges):
        cn = np.take(nrm, (i0, i1, i2)[k], axis=1)
        cos = _dot(_unit(_reject(to_prev, cn)), _unit(_reject(to_next, cn)))
        weight[k * m:(k + 1) * m] = np.arccos(np.clip(cos, -1.0, 1.0)) * good
        s[:, k * m:(k + 1) * m] = _unit(_reject(tri_s, cn))

    # MikkTSpace gives each fan of a vertex (corners joined through edges, one uv orientation)
    # its own tangent; with one tangent per vertex the fan with the largest corner-angle total
    # wins, and is then exact where a blend would bend every corner (a mirrored sliver...)
    label = _fans(v, np.concatenate([i1, i2, i0]), np.concatenate([i2, i0, i1]), np.tile(area < 0.0, 3), n)
    fan_weight = np.bincount(label, weights=weight, minlength=len(label))[label]
    best = np.zeros(n, np.float32)
    np.maximum.at(best, v, fan_weight)
    winner = np.full(n, len(label))
    top = np.flatnonzero(fan_weight >= best[v])
    np.minimum.at(winner, v[top], label[top])          # ties: the fan with the smallest label
    weight = weight * (label == winner[v])
    tan = np.stack([np.bincount(v, weights=s[c] * weight, minlength=n) for c in range(3)])
    # dot(cross(N, T), B) ignores B's normal component: dP/dv needs no projection here
    bit = np.stack([np.bincount(v, weights=np.tile(tri_t[c], 3) * weight, minlength=n) for c in range(3)])

    tan = _unit(_reject(tan, nrm))                     # Gram-Schmidt against the vertex normal
    missing = np.flatnonzero(_dot(tan, tan) == 0.0)
    tan[:, missing] = _perpendicular(nrm[:, missing])
    w = np.where(_dot(np.cross(nrm, tan, axis=0), bit) < 0.0, -1.0, 1.0)
    w[missing] = 1.0
    out = np.empty((n, 4), np.float32)
    out[:, :3] = tan.T
    out[:, 3] = w
    return out
