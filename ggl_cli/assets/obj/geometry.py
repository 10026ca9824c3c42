"""OBJ geometry: the parse pipeline, bytes -> :class:`MeshData` and its mtllib records.

Owns :func:`parse_obj_geometry` and its steps in order: text prep, line table, records and
faces (:mod:`.text`, :mod:`.records`, :mod:`.faces`), resolving relative and 1-based indices
with the out-of-range and dangling ``vt``/``vn`` checks, triangulation (:mod:`.triangulate`),
per-triangle material and smoothing state, and building vertices (:mod:`.vertices`). Errors
found along the way are collected and the first in the file is raised, naming ``file:line``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...errors import AssetError, Warnings
from ..meshdata import MeshData
from .faces import _ABSENT, _FaceBucket, _parse_face_line, _parse_faces
from .records import _parse_numeric_records, _parse_other
from .text import _K_V, _K_VN, _K_VT, _first_error, _Irregular, _line_bytes, _line_table, _prepare, _Text
from .triangulate import _triangulate
from .vertices import _build_vertices

# ----------------------------------------------------------------------------- geometry

def parse_obj_geometry(path: str | Path, data: bytes, warnings: Warnings
                       ) -> tuple[MeshData, list[tuple[int, str]]]:
    """OBJ bytes -> (MeshData, mtllib records). Raises AssetError naming file:line.

    The mesh's groups are named after ``usemtl`` but it has no material table yet (see
    :func:`attach_materials`); ``source_positions`` is the number of ``v`` records. The
    mtllib records are ``(line, raw text after 'mtllib')``.
    """
    p = Path(path)
    t = _prepare(p, data)
    local = Warnings()
    try:
        mesh = _parse(t, local)
    except _Irregular:
        local = Warnings()
        mesh = _parse(t.normalise(), local)
    for d in local.items:
        warnings.warn(d.file, d.message, d.line)
    return mesh


def _parse(t: _Text, warnings: Warnings) -> tuple[MeshData, list[tuple[int, str]]]:
    p = t.path
    lines = _line_table(t)
    errors: list[tuple[int, str]] = []
    vvals, vcnt, _vidx = _parse_numeric_records(t, lines, _K_V, (3, 4, 6, 7), b"v", errors)
    tvals, tcnt, _tidx = _parse_numeric_records(t, lines, _K_VT, (1, 2, 3), b"vt", errors)
    nvals, _ncnt, _nidx = _parse_numeric_records(t, lines, _K_VN, (3,), b"vn", errors)
    buckets = _parse_faces(t, lines, errors)
    state = _parse_other(t, lines, warnings, errors)
    err = _first_error(errors)
    if err:
        raise t.error(*err)
    if not buckets:
        raise AssetError.at(p, "no triangles: the file has no faces (f records)",
                            line=t.lineno(len(lines.starts) - 1))

    positions, colors = _split_positions(vvals, vcnt)
    uvs = _split_uvs(tvals, tcnt)
    normals_in = nvals.reshape(-1, 3) if len(nvals) else np.zeros((0, 3))
    nv, nt, nn = len(positions), len(uvs), len(normals_in)

    # resolve indices bucket by bucket
    before: dict[int, np.ndarray] = {}

    def count_before(k: int) -> np.ndarray:
        if k not in before:
            before[k] = np.cumsum(lines.kind == k, dtype=np.int64)
        return before[k]

    dangling: dict[str, int] = {}          # vt/vn indices in a file that has no vt/vn at all
    for b in buckets:
        for name, arr, total, k in (("vertex", b.v, nv, _K_V),
                                    ("texture coordinate", b.t, nt, _K_VT),
                                    ("normal", b.nn, nn, _K_VN)):
            if total == 0 and k != _K_V:
                used = arr != _ABSENT
                if used.any():
                    line = int(b.line[np.argmax(used.any(axis=1))])
                    dangling[name] = min(dangling.get(name, line), line)
                arr[...] = _ABSENT
            _resolve(arr, total, k, name, b, count_before, errors)
    err = _first_error(errors)
    if err:
        line, msg = err
        better = _parse_face_line(_line_bytes(t, lines, line))
        raise t.error(line, better if isinstance(better, str) else msg)
    for name, line in dangling.items():
        warnings.warn(p, f"faces refer to {name}s but the file has none; ignored",
                      t.lineno(line))

    if nn:                                 # zero-length file normals count as missing
        zero_n = np.linalg.norm(normals_in, axis=1) < 1e-20
        if zero_n.any():
            for b in buckets:
                hit = b.nn >= 0
                hit[hit] = zero_n[b.nn[hit]]
                b.nn[hit] = -1
    need_normals = any((b.nn < 0).any() for b in buckets)
    tri_v, tri_t, tri_n, tri_line, tri_poly, poly_normal = _triangulate(
        buckets, positions, t, warnings, need_normals)

    # per-triangle material and smoothing state
    mat_of_tri = _state_at(np.asarray(state.mat_lines, np.int64), tri_line)
    if state.any_s:
        sidx = _state_at(np.asarray(state.s_lines, np.int64), tri_line)
        svals = np.asarray(state.s_values, np.int64)
        tri_s = np.where(sidx >= 0, svals[np.maximum(sidx, 0)], -1)
    else:
        tri_s = np.full(len(tri_line), -1, np.int64)

    (pos, nrm, uv, col), indices, groups = _build_vertices(
        positions, colors, uvs, normals_in, tri_v, tri_t, tri_n, tri_s, tri_poly,
        poly_normal, mat_of_tri, state.mat_names)
    return MeshData(positions=pos, normals=nrm, uvs=uv, indices=indices, colors=col,
                    groups=tuple(groups), materials={}, source=str(p),
                    source_positions=nv), state.mtllibs


def _resolve(arr: np.ndarray, total: int, kind: int, name: str, b: _FaceBucket,
             count_before, errors: list[tuple[int, str]]) -> None:
    """Turn raw OBJ indices into 0-based ones in place (-1 where absent); record errors."""
    if arr.size == 0:
        return
    lo = int(arr.min())
    if lo > 0:                                   # the common case: plain positive indices
        arr -= 1
        if int(arr.max()) < total:
            return
        arr += 1
    elif lo == _ABSENT and int(arr.max()) == _ABSENT:
        arr[...] = -1
        return
    absent = arr == _ABSENT
    zero = arr == 0
    neg = (arr < 0) & ~absent
    under = np.zeros(arr.shape, bool)
    if neg.any():
        cb = count_before(kind)[b.line]            # records of this kind before the face
        arr[neg] = (cb[:, None] + arr)[neg]
        under = neg & (arr < 0)
    pos = ~absent & ~neg & ~zero
    arr[pos] -= 1
    over = pos & (arr >= total)
    bad = zero | under | over
    if bad.any():
        rows = np.flatnonzero(bad.any(axis=1))
        r = int(rows[0])
        c = int(np.argmax(bad[r]))
        line = int(b.line[r])
        if zero[r, c]:
            msg = f"face {name} index 0 is invalid (OBJ indices start at 1)"
        else:
            msg = (f"face {name} index is out of range: the file has {total} "
                   f"{name} record{'s' if total != 1 else ''}"
                   + (" before this face" if under[r, c] else ""))
        errors.append((line, msg))
    arr[absent] = -1


def _state_at(change_lines: np.ndarray, at_lines: np.ndarray) -> np.ndarray:
    """Index of the last state change before each line (-1 for none)."""
    if len(change_lines) == 0:
        return np.full(len(at_lines), -1, np.int64)
    return np.searchsorted(change_lines, at_lines, side="right") - 1


def _split_positions(vals: np.ndarray, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    m = len(counts)
    if m == 0:
        return np.zeros((0, 3)), None
    if (counts == counts[0]).all():
        k = int(counts[0])
        rows = vals.reshape(m, k)
        pos = rows[:, :3]
        if k == 6:
            return pos, rows[:, 3:6]
        if k == 7:
            return pos, rows[:, 3:6]
        return pos, None
    off = np.zeros(m, np.int64)
    np.cumsum(counts[:-1], out=off[1:])
    pos = vals[off[:, None] + np.arange(3)]
    has_c = counts >= 6
    col = None
    if has_c.any():
        col = np.ones((m, 3))
        col[has_c] = vals[off[has_c][:, None] + np.arange(3, 6)]
    return pos, col


def _split_uvs(vals: np.ndarray, counts: np.ndarray) -> np.ndarray:
    m = len(counts)
    if m == 0:
        return np.zeros((0, 2))
    if (counts == counts[0]).all():
        k = int(counts[0])
        rows = vals.reshape(m, k)
        if k == 1:
            return np.column_stack([rows[:, 0], np.zeros(m)])
        return rows[:, :2]
    off = np.zeros(m, np.int64)
    np.cumsum(counts[:-1], out=off[1:])
    uv = np.zeros((m, 2))
    uv[:, 0] = vals[off]
    two = counts >= 2
    uv[two, 1] = vals[off[two] + 1]
    return uv
