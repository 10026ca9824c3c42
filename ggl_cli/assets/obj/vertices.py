"""OBJ vertices: triangles of ``(v, vt, vn)`` corners -> vertex arrays, indices and groups.

Owns generating normals where the file has none (per smoothing group; without any ``s``
record, smooth except across creases sharper than :data:`AUTO_CREASE_DEGREES`), merging
unique ``(v, vt, vn, normal)`` corners into vertices, and grouping triangles by material in
order of first use. Pure numpy on arrays: no file, line or error handling here.
"""

from __future__ import annotations

import numpy as np

from ..meshdata import MeshGroup

AUTO_CREASE_DEGREES = 50.0    # without any ``s`` record: faces bent more than this get a hard edge


# ----------------------------------------------------------------------------- vertices

def _dense(keys: np.ndarray) -> tuple[np.ndarray, int]:
    """Dense ids 0..k-1 for int64 keys (order of the key values)."""
    if len(keys) == 0:
        return keys.astype(np.int64), 0
    lo = int(keys.min())
    hi = int(keys.max())
    if hi - lo <= 4 * len(keys) + 1024:
        k = keys - lo if lo else keys
        used = np.zeros(hi - lo + 1, bool)
        used[k] = True
        remap = np.cumsum(used, dtype=np.int64)
        remap -= 1
        return remap[k], int(remap[-1]) + 1
    u, inv = np.unique(keys, return_inverse=True)
    return inv.reshape(-1), len(u)


def _normalise(vecs: np.ndarray, fallback=(0.0, 0.0, 1.0)) -> np.ndarray:
    ln = np.linalg.norm(vecs, axis=1)
    ok = ln > 1e-20
    out = np.empty_like(vecs)
    out[ok] = vecs[ok] / ln[ok, None]
    out[~ok] = fallback
    return out


def _corner_weights(positions: np.ndarray, tri_v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit triangle normals (T, 3) and each corner's interior angle (T, 3)."""
    P = positions[tri_v]                                     # (T, 3, 3)
    e0 = P[:, 1] - P[:, 0]
    e1 = P[:, 2] - P[:, 1]
    e2 = P[:, 0] - P[:, 2]
    fn = np.cross(e0, -e2)
    fn = _normalise(fn, (0.0, 0.0, 0.0))
    ang = np.empty((len(tri_v), 3))
    for k, (a, b) in enumerate(((e0, -e2), (e1, -e0), (e2, -e1))):
        la = np.linalg.norm(a, axis=1)
        lb = np.linalg.norm(b, axis=1)
        den = la * lb
        cosv = np.einsum("ij,ij->i", a, b) / np.where(den > 0, den, 1.0)
        ang[:, k] = np.where(den > 0, np.arccos(np.clip(cosv, -1.0, 1.0)), 0.0)
    return fn, ang


def _generated_normal_slots(positions, tri_v, tri_s, tri_poly, poly_normal, need):
    """For corners that need a generated normal: (slot ids, slot normals (k, 3)).

    Smoothing group s > 0: smooth across faces of the same group sharing the position.
    s == 0 (``s off``): faceted, one normal per polygon. No ``s`` in the file (s == -1):
    smooth, except corners whose face bends more than the crease angle away from the smooth
    normal, which become faceted.
    """
    T = len(tri_v)
    fn, ang = _corner_weights(positions, tri_v)
    s_c = np.repeat(tri_s, 3).reshape(T, 3)
    poly_c = np.repeat(tri_poly, 3).reshape(T, 3)
    w = fn[:, None, :] * ang[:, :, None]                      # (T, 3, 3) angle-weighted
    pn_unit = _normalise(poly_normal)

    sel = need.ravel()
    v = tri_v.ravel()[sel]
    s = s_c.ravel()[sel]
    poly = poly_c.ravel()[sel]
    wc = w.reshape(-1, 3)[sel]
    s_ids, s_inv = np.unique(s, return_inverse=True)
    s_inv = s_inv.reshape(-1)
    G = len(s_ids)
    faceted = s == 0

    def smooth_normals(mask):
        keys = v[mask] * G + s_inv[mask]
        ids, k = _dense(keys)
        acc = np.zeros((k, 3))
        for c in range(3):
            acc[:, c] = np.bincount(ids, weights=wc[mask, c], minlength=k)
        return ids, _normalise(acc)

    auto = s == -1
    if auto.any():
        m = ~faceted
        ids, nrm = smooth_normals(m)
        sm = np.empty((len(v), 3))
        sm[m] = nrm[ids]
        crease = auto & m
        # a corner whose face leans more than half the crease angle away from the averaged
        # normal sits on a crease (two faces at angle a lean a/2 each from their average)
        cos_half = np.cos(np.radians(AUTO_CREASE_DEGREES / 2))
        dev = np.einsum("ij,ij->i", sm[crease], pn_unit[poly[crease]]) < cos_half
        faceted = faceted.copy()
        faceted[np.flatnonzero(crease)[dev]] = True
    smooth = ~faceted
    slot = np.empty(len(v), np.int64)
    normals = []
    base = 0
    if smooth.any():
        ids, nrm = smooth_normals(smooth)
        slot[smooth] = ids
        normals.append(nrm)
        base = len(nrm)
    if faceted.any():
        ids, k = _dense(poly[faceted])
        slot[faceted] = base + ids
        uniq = np.zeros(k, np.int64)
        uniq[ids] = poly[faceted]
        normals.append(pn_unit[uniq])
    return slot, (np.concatenate(normals) if normals else np.zeros((0, 3)))


def _build_vertices(positions, colors, uvs, normals_in, tri_v, tri_t, tri_n, tri_s, tri_poly,
                    poly_normal, mat_idx, mat_names):
    T = len(tri_v)
    nv, nt, nn = len(positions), len(uvs), len(normals_in)
    # file normals of zero length count as missing
    file_nrm = _normalise(normals_in) if nn else normals_in
    need = tri_n < 0
    slot = tri_n.astype(np.int64).ravel()
    slot_normals = file_nrm
    if need.any():
        gslot, gnrm = _generated_normal_slots(positions, tri_v, tri_s, tri_poly, poly_normal,
                                              need)
        slot = slot.copy()
        slot[need.ravel()] = nn + gslot
        slot_normals = np.concatenate([file_nrm, gnrm]) if nn else gnrm
    v = tri_v.ravel()
    tt = tri_t.ravel()
    vid, first = _unique_corners(v, tt, slot, nv, nt, len(slot_normals))
    out_v = v[first]
    out_t = tt[first]
    out_s = slot[first]
    pos = positions[out_v].astype(np.float32)
    uv = np.zeros((len(first), 2), np.float32)
    has_t = out_t >= 0
    if has_t.any():
        uv[has_t] = uvs[out_t[has_t]]
    nrm = slot_normals[out_s].astype(np.float32)
    col = None
    if colors is not None:
        c = colors
        if c.max(initial=0.0) > 1.0:     # 0..255 colours
            c = c / 255.0
        col = np.clip(c[out_v], 0.0, 1.0).astype(np.float32)
    indices = vid.reshape(T, 3).astype(np.uint32)

    # groups: one per material, in order of first use; triangles sorted (stably) by material
    names = [mat_names[i] if i >= 0 else None for i in range(-1, len(mat_names))]
    mat_key = mat_idx + 1                   # 0 = no material
    if len(mat_names):
        uniq_name_of: dict[str, int] = {}
        name_ids = np.empty(len(mat_names) + 1, np.int64)
        name_ids[0] = 0
        for i, nm in enumerate(mat_names):
            name_ids[i + 1] = uniq_name_of.setdefault(nm, len(uniq_name_of) + 1)
        mat_key = name_ids[mat_key]
        names = [None] + list(uniq_name_of)
    runs = np.r_[0, np.flatnonzero(np.diff(mat_key)) + 1]      # material changes (few)
    _, first_run = np.unique(mat_key[runs], return_index=True)
    order_of_mat = mat_key[runs][np.sort(first_run)]            # in order of first use
    groups = []
    if len(order_of_mat) == 1:
        groups.append(MeshGroup(names[int(order_of_mat[0])], 0, T))
    else:
        rank = np.empty(int(mat_key.max()) + 1, np.int64)
        rank[order_of_mat] = np.arange(len(order_of_mat))
        tri_rank = rank[mat_key]
        order = np.argsort(tri_rank, kind="stable")
        indices = indices[order]
        counts = np.bincount(tri_rank, minlength=len(order_of_mat))
        start = 0
        for r, m in enumerate(order_of_mat.tolist()):
            groups.append(MeshGroup(names[m], start, int(counts[r])))
            start += int(counts[r])
    return (pos, nrm, uv, col), indices, groups


def _unique_corners(v, t, slot, nv, nt, ns) -> tuple[np.ndarray, np.ndarray]:
    """Vertex id of every corner and one corner index per vertex, merging equal triples."""
    C = len(v)
    # fast path: uv and normal slot are functions of the position index (trivially so when
    # every corner reads "i/i/i")
    def functional(attr):
        if np.array_equal(attr, v):
            return True
        tbl = np.full(nv, -2, np.int64)
        tbl[v] = attr
        return np.array_equal(tbl[v], attr)

    if functional(t) and functional(slot):
        vid, k = _dense(v)
        first = np.empty(k, np.int64)
        first[vid] = np.arange(C)
        return vid, first
    # general path: combine the triple into one int64 key (in two steps if it would overflow)
    k1 = v.astype(np.int64) * (nt + 1) + (t + 1)
    if (nv + 1) * (nt + 1) * (ns + 1) < 2 ** 62:
        key = k1 * (ns + 1) + slot
    else:
        r1, _n1 = _dense(k1)
        key = r1 * (ns + 1) + slot
    _u, first, inv = np.unique(key, return_index=True, return_inverse=True)
    return inv.reshape(-1), first
