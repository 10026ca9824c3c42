"""Per-vertex tangents for normal mapping: positions, normals, uvs, indices -> (N, 4) float32.

Owns the tangent frame a tangent-space normal map is decoded in (``lit.frag``:
``N = normalize(x * T + y * B + z * Ng)`` with ``B = w * cross(Ng, T)``), computed the way
MikkTSpace computes it, so maps baked by Blender, Substance or xNormal (all MikkTSpace) come out
as baked. Pure numpy, vectorised over triangles and corners: about 30 ms for 50k triangles.

Which way the frame points, given how this project stores uvs and uploads images:

* uvs are used as stored (OBJ ``vt`` and the built-in meshes: v up, (0, 0) at the bottom-left
  of the image). :class:`..images.ImageData` keeps row 0 = the top row of the file; the
  texture upload reverses the rows (``pixels[::-1]``), so GL's t = 0 is the file's bottom row,
  and the shader samples at t = v. Hence v = 1 is the top row of the image as a person sees it.
* ``T`` (xyz) points along increasing u: toward the image's right-hand column.
* ``B = w * cross(N, T)`` points along increasing v: toward the **top row of the image file**
  (decreasing row index, row 0 of the PNG). So a texel (0, 1, 0) (RGB 128, 255, 128) tilts the
  shading normal toward where the image's top edge lies on the surface, and (1, 0, 0) toward
  its right edge. This is the "OpenGL" / Y+ convention of glTF, Blender and Substance's OpenGL
  preset; a DirectX (Y-) map needs its green channel inverted.
* The frame follows the mesh's own uvs: a material ``uv_scale`` / ``uv_offset`` is applied in
  the shader after this, so a negative ``uv_scale`` component mirrors the map against it.

The MikkTSpace steps followed:

1. Per triangle, dP/du and dP/dv from the uv-derivative formula (Mikkelsen's eq. 18/19), each
   normalised. A triangle with zero uv area, a zero dP/du or dP/dv, or two corners at one
   point contributes nothing (and produces no NaN).
2. Per corner, dP/du projected into the plane of the corner's vertex normal and normalised
   again, weighted by the corner angle (between its two edges, also projected into that plane).
3. The corners of a vertex fall into fans: corners whose triangles are joined around it
   through shared edges and have the same uv orientation (sign of the uv area). MikkTSpace gives
   each fan its own tangent; here the fan with the largest corner-angle total supplies the
   vertex's (summed exactly as MikkTSpace sums it), see below.
4. The sum is Gram-Schmidt orthogonalised against the vertex normal and normalised; a vertex
   with nothing to go by (unused, or only skipped triangles) gets +x made perpendicular to its
   normal (MikkTSpace's default is +x), or another axis where the normal is near +-x; w = +1.
5. ``w = +1`` when ``cross(N, T)`` points the same way as the fan's angle-weighted dP/dv, else -1.

What differs from the full C algorithm (none of it happens on the built-in meshes):

* MikkTSpace returns a tangent per *corner*, so a vertex whose corners form several fans is
  split: a mirrored uv sliver or a uv fold sharing vertices with its neighbours (it differs in
  handedness), or triangles that meet only at the vertex (the cone's rim: its apex is a vertex
  per side). One tangent per vertex is returned here (the index buffer is reused), so the
  corners of the smaller fans get the largest fan's tangent and w instead of their own;
  blending the fans would put every corner off. The OBJ loader splits vertices at uv seams,
  which keeps this to a few corners of real models (under 1 % of the corners of ``spot``).
  A vertex where two closed fans touch (a non-manifold bow tie) is taken as one fan.
* MikkTSpace lets a zero-uv-area triangle join a fan of either orientation; here it counts as
  positive (it contributes nothing either way, but it can join two fans). A vertex with only
  such triangles gets w = +1 here, -1 from MikkTSpace (whose +x there is not made perpendicular).
* MikkTSpace welds corners with bit-identical position, normal and uv even where the index
  buffer does not; here the index buffer decides what is shared.
* MikkTSpace's w is the sign of the uv area; here it comes from the vertex normal (step 5).
  They agree wherever a triangle's winding agrees with its vertex normals (counter-clockwise
  seen from the side the normals point to).
* Triangles only (MikkTSpace also takes quads, keeping a quad's two triangles together), the
  default angular threshold only (180 degrees: no splits by angle), and "zero" is a tiny
  threshold rather than FLT_MIN. Arithmetic is float32, as in MikkTSpace.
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


def _fans(i0: np.ndarray, i1: np.ndarray, i2: np.ndarray, flipped: np.ndarray, n: int) -> np.ndarray:
    """A fan label per corner (corner-major: all first corners, then all second, then all third).

    Two corners of a vertex share a label when their triangles are joined around the vertex
    through shared edges of the same uv orientation (``flipped``: negative uv area): the groups
    MikkTSpace gives a tangent each. Edges are matched by sorting their keys; a vertex whose
    counts show a single fan (a closed fan: as many joins as corners; an open one: one join
    fewer, and no corner without a join) gets its label at once, ``3M + vertex``; the others
    (mirrored slivers, fans that meet only at the vertex) have corner numbers spread through
    their joins, a few passes over a small subset. A vertex where two closed fans touch
    (a non-manifold bow tie) passes the count test and is taken as one fan.
    """
    m = len(i0)
    c3 = 3 * m
    start = np.concatenate([i0, i1, i2])               # edge j of a triangle: corner j -> corner j + 1
    end = np.concatenate([i1, i2, i0])
    lo = np.minimum(start, end).astype(np.int64, copy=False)
    keys = (lo * n + np.maximum(start, end)) * 2 + np.tile(flipped, 3)
    order = np.argsort(keys, kind="stable")            # timsort: a mesh's keys come partly sorted
    ks = np.take(keys, order)
    same = np.flatnonzero(ks[1:] == ks[:-1])
    ea, eb = np.take(order, same), np.take(order, same + 1)   # two triangles on one edge (chained if more)

    def end_corner(e: np.ndarray) -> np.ndarray:       # edge e = j * M + f starts at corner e
        return np.where(e >= 2 * m, e - 2 * m, e + m)

    along = np.take(start, ea) == np.take(start, eb)   # same direction: inconsistent winding
    pa = np.concatenate([ea, end_corner(ea)])
    pb = np.concatenate([np.where(along, eb, end_corner(eb)), np.where(along, end_corner(eb), eb)])

    pv = np.take(start, pa)                            # the vertex of each join
    corners = np.bincount(start, minlength=n)
    joins = np.bincount(pv, minlength=n)
    joined = np.zeros(c3, bool)
    joined[pa] = True
    joined[pb] = True
    lonely = np.bincount(start[~joined], minlength=n)  # corners of a vertex without any join
    single = (joins == corners) | ((joins == corners - 1) & (lonely == 0)) | (corners <= 1)
    label = np.take(c3 + np.arange(n), start)
    sub = np.flatnonzero(~np.take(single, pv))
    if len(sub):
        pa, pb = np.take(pa, sub), np.take(pb, sub)
        nodes = np.unique(np.concatenate([pa, pb]))
        label[nodes] = nodes
        while True:
            low = np.minimum(label[pa], label[pb])
            np.minimum.at(label, pa, low)
            np.minimum.at(label, pb, low)
            before = label[nodes]
            label[nodes] = label[before]               # pointer jumping
            if np.array_equal(label[nodes], before):
                break
    lone = np.flatnonzero(~np.take(single, start))
    lone = lone[np.take(label, lone) >= c3]            # a corner of a split vertex with no join
    label[lone] = lone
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
    d21 = d2 - d1
    good = (np.abs(area) > _TINY) & (_dot(dpdu, dpdu) > _TINY) & (_dot(dpdv, dpdv) > _TINY) \
        & (_dot(d1, d1) > 0.0) & (_dot(d2, d2) > 0.0) & (_dot(d21, d21) > 0.0)   # two corners at one point
    sign = np.where(good, np.sign(area), np.float32(0.0))   # skipped triangles contribute zero
    tri_s, tri_t = _unit(dpdu) * sign, _unit(dpdv) * sign

    # per corner, corner-major (all first corners, then all second, then all third): the corner
    # angle between its edges and dP/du, both in the plane of the corner's vertex normal
    v = np.concatenate([i0, i1, i2])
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
    label = _fans(i0, i1, i2, area < 0.0, n)
    fan_weight = np.take(np.bincount(label, weights=weight, minlength=3 * m + n), label)
    best = np.zeros(n)
    np.maximum.at(best, v, fan_weight)
    winner = np.full(n, 3 * m + n)
    top = np.flatnonzero(fan_weight >= np.take(best, v))
    np.minimum.at(winner, v[top], label[top])          # ties: the fan with the smallest label
    weight = weight * (label == np.take(winner, v))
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
