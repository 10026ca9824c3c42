"""OBJ faces: ``f`` lines -> :class:`_FaceBucket` arrays of raw indices.

Owns the face fast path (faces parsed in ~4 MB pieces: the separators of each line must
match its corner format, then one ``np.fromstring`` reads every index), bucketing faces by
(corner format, corner count), the careful one-by-one parser for the lines the fast path
can't take (mixed corner formats, errors) and the face limits (at least 3 corners, at most
:data:`MAX_FACE_CORNERS`). Indices stay as written (1-based or negative, ``_ABSENT`` for a
missing ``vt``/``vn``); :mod:`.geometry` resolves them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .text import _INT_RE, _K_F, _decode, _gather, _Irregular, _line_bytes, _Lines, _spaces_per_line, _Text

MAX_FACE_CORNERS = 65536               # "absurd" polygons are refused

_ABSENT = np.iinfo(np.int64).min       # "no vt / vn" in raw corner arrays

_FACE_TABLE = bytes.maketrans(b"/f", b"  ")
_KEEP_SEPS_F = bytes(c for c in range(256) if c not in b"f /\n")


# ----------------------------------------------------------------------------- faces

@dataclass
class _FaceBucket:
    """Faces with the same corner count: raw OBJ indices, _ABSENT where a field is missing."""
    n: int
    v: np.ndarray        # (m, n) int64
    t: np.ndarray        # (m, n)
    nn: np.ndarray       # (m, n)
    line: np.ndarray     # (m,) line index of each face


_FMT_COMPS = np.array([1, 2, 2, 3])         # values per corner for v, v/vt, v//vn, v/vt/vn


_FACE_CHUNK_BYTES = 1 << 22     # faces are parsed in ~4 MB pieces: cache-friendly, less memory


def _parse_faces(t: _Text, lines: _Lines, errors: list[tuple[int, str]]) -> list[_FaceBucket]:
    """Every ``f`` line, bucketed by corner count (see :func:`_parse_face_chunk`)."""
    idx = np.flatnonzero(lines.kind == _K_F)
    if len(idx) == 0:
        return []
    size = np.cumsum(lines.ends[idx] - lines.starts[idx] + 1)
    cuts = np.searchsorted(size, np.arange(_FACE_CHUNK_BYTES, int(size[-1]), _FACE_CHUNK_BYTES))
    buckets: dict[int, list] = {}
    for chunk in np.split(idx, np.unique(cuts)):
        if len(chunk):
            _parse_face_chunk(t, lines, chunk, errors, buckets)
    if errors:
        return []
    out = []
    for nn_, parts in sorted(buckets.items()):
        if len(parts) == 1:
            vv, tt, nv, li = parts[0]
        else:
            vv, tt, nv, li = (np.concatenate([p[j] for p in parts]) for j in range(4))
            if not (np.diff(li) > 0).all():
                order = np.argsort(li, kind="stable")
                vv, tt, nv, li = vv[order], tt[order], nv[order], li[order]
        out.append(_FaceBucket(nn_, vv, tt, nv, li))
    return out


def _parse_face_chunk(t: _Text, lines: _Lines, idx: np.ndarray, errors: list[tuple[int, str]],
                      buckets: dict[int, list]) -> None:
    """Parse the ``f`` lines ``idx`` into ``buckets`` (corner count -> list of arrays).

    Fast path: the separators of the face text (spaces, slashes, newlines) must follow the
    per-line corner format exactly; then all indices are parsed by one ``np.fromstring``.
    Lines that don't fit (mixed formats inside a face, errors) go to a careful Python parser.
    """
    text = _gather(t.data, lines, idx)
    m = len(idx)
    seps = text.translate(None, _KEEP_SEPS_F)          # 'f', spaces, slashes, newlines
    clean = seps.count(b"f") == m        # other stray letters make np.fromstring fail below
    seps = seps.translate(None, b"f")
    n = _spaces_per_line(seps, m)
    if t.normalised:
        few = n < 3
        if few.any():
            j = int(np.argmax(few))
            errors.append((int(idx[j]), f"face has {int(n[j])} "
                                        f"{'vertex' if n[j] == 1 else 'vertices'}; "
                                        "a face needs at least 3"))
        huge = n > MAX_FACE_CORNERS
        if huge.any():
            j = int(np.argmax(huge))
            errors.append((int(idx[j]), f"face has {int(n[j])} vertices; at most "
                                        f"{MAX_FACE_CORNERS} are supported"))
        if errors:
            return
    elif ((n < 3) | (n > MAX_FACE_CORNERS)).any():
        raise _Irregular
    irregular = np.zeros(m, bool)
    fmt = np.full(m, -1, np.int64)
    if clean:
        sarr = np.frombuffer(seps, np.uint8)
        snl = np.flatnonzero(sarr == 10)
        if len(snl) != m:
            clean = False
    if clean:
        first = seps[:int(snl[0]) + 1]
        n0 = int(n[0])
        k0 = first.count(b"/") // max(n0, 1)
        if seps == first * m and first == (b" " + b"/" * k0) * n0 + b"\n":
            k = np.full(m, k0, np.int64)                  # every line is alike and regular
        else:
            seplen = np.diff(snl, prepend=-1) - 1         # = n * (1 + slashes per corner)
            k, rem = np.divmod(seplen - n, np.maximum(n, 1))
            ok = (rem == 0) & (k >= 0) & (k <= 2)
            k = np.where(ok, k, 0)
            irregular |= ~ok
            # corner by corner: each space must be followed by exactly k slashes
            ent = np.flatnonzero(sarr != 47)             # spaces and newlines
            gaps = np.diff(ent) - 1
            want = np.repeat(k, n + 1)
            want[np.cumsum(n + 1) - 1] = 0               # after a newline: next line's 'f '
            bad = gaps != want[:-1]
            if bad.any():
                owner = np.repeat(np.arange(m), n + 1)[:-1]
                irregular[owner[bad]] = True
        fmt[:] = k                                        # 0 v, 1 v/vt, 2 v//vn or v/vt/vn
        fmt[k == 2] = 3
    else:
        irregular[:] = True
    if irregular.any() and not t.normalised:
        raise _Irregular

    reg = np.flatnonzero(~irregular)
    if len(reg):
        rtext = text if len(reg) == m else _gather(t.data, lines, idx[reg])
        vals = None
        try:
            vals = np.fromstring(rtext.translate(_FACE_TABLE), dtype=np.int64, sep=" ")
        except ValueError:
            vals = None
        if vals is not None:
            fr, nr = fmt[reg], n[reg]
            want3 = int((nr * _FMT_COMPS[fr]).sum())
            c2 = int(nr[fr == 3].sum())
            if len(vals) != want3 and c2:
                if len(vals) == want3 - c2 and rtext.count(b"//") == c2:
                    fr[fr == 3] = 2                       # all slashed corners are v//vn
                else:
                    fr = _v_vn_per_line(rtext, nr, fr)    # a mix of v//vn and v/vt/vn lines
                fmt[reg] = fr
                irregular[reg[fr < 0]] = True
                if (fr < 0).any():
                    vals = None                           # let the careful parser look
            if vals is not None and len(vals) != int((nr * _FMT_COMPS[fr]).sum()):
                vals = None
        if vals is None:
            if not t.normalised:
                raise _Irregular
            irregular[:] = True
        else:
            _bucket_regular(vals, n[reg], fmt[reg], idx[reg], buckets)
    irr = np.flatnonzero(irregular)
    if len(irr):
        for nn_, parts in _parse_irregular_faces(t, lines, idx[irr], errors).items():
            buckets.setdefault(nn_, []).append(parts)


def _v_vn_per_line(text: bytes, n: np.ndarray, fmt: np.ndarray) -> np.ndarray:
    """Tell v//vn lines from v/vt/vn lines by counting '//' per line (-1: mixed in a line)."""
    fb = np.frombuffer(text, np.uint8)
    nl = np.flatnonzero(fb == 10)
    sl = fb == 47
    dd = np.flatnonzero(sl[:-1] & sl[1:])
    d = np.bincount(np.searchsorted(nl, dd), minlength=len(n))
    out = fmt.copy()
    two = fmt == 3
    out[two & (d == n)] = 2
    out[two & (d != n) & (d != 0)] = -1
    return out


def _bucket_regular(vals: np.ndarray, n: np.ndarray, fmt: np.ndarray, lines_idx: np.ndarray,
                    buckets: dict) -> None:
    per_line = n * _FMT_COMPS[fmt]
    keys = n * 4 + fmt
    uk = np.unique(keys)
    off = None
    if len(uk) > 1:
        off = np.zeros(len(n), np.int64)
        np.cumsum(per_line[:-1], out=off[1:])
    for key in uk.tolist():
        nn_, f_ = divmod(key, 4)
        comps = int(_FMT_COMPS[f_])
        sel: slice | np.ndarray
        if len(uk) == 1:
            sel = slice(None)
            block = vals.reshape(len(n), nn_, comps)
        else:
            assert off is not None                        # made above when there are several keys
            sel = np.flatnonzero(keys == key)
            gi = off[sel][:, None] + np.arange(nn_ * comps)
            block = vals[gi].reshape(len(sel), nn_, comps)
        vv = block[:, :, 0]
        tt = block[:, :, 1] if f_ in (1, 3) else np.full(vv.shape, _ABSENT, np.int64)
        nv = (block[:, :, 2] if f_ == 3 else block[:, :, 1] if f_ == 2
              else np.full(vv.shape, _ABSENT, np.int64))
        buckets.setdefault(nn_, []).append((vv, tt, nv, lines_idx[sel]))


def _parse_face_line(raw: bytes) -> list[tuple[int, int, int]] | str:
    """One face line -> corners, or an error message."""
    corners = []
    for tok in raw.split()[1:]:
        parts = tok.split(b"/")
        bad = (len(parts) > 3 or parts[0] == b"" or
               (len(parts) == 2 and parts[1] == b"") or
               (len(parts) == 3 and parts[2] == b""))
        if not bad:
            bad = not all(_INT_RE.match(x) for x in parts if x != b"")
        if bad:
            return (f"bad face vertex '{_decode(tok)[:40]}' "
                    "(expected v, v/vt, v//vn or v/vt/vn)")
        v = _clamp(int(parts[0]))
        vt = _clamp(int(parts[1])) if len(parts) > 1 and parts[1] else _ABSENT
        vn = _clamp(int(parts[2])) if len(parts) > 2 else _ABSENT
        corners.append((v, vt, vn))
    return corners


def _parse_irregular_faces(t: _Text, lines: _Lines, idx: np.ndarray,
                           errors: list[tuple[int, str]]) -> dict[int, tuple]:
    """Faces the vectorised path can't take (mixed corner formats, or errors): one by one."""
    rows: dict[int, list] = {}
    for i in idx.tolist():
        corners = _parse_face_line(_line_bytes(t, lines, i))
        if isinstance(corners, str):
            errors.append((i, corners))
            return {}
        rows.setdefault(len(corners), []).append((corners, i))
    out = {}
    for nn_, items in rows.items():
        a = np.array([cs for cs, _ in items], np.int64)
        out[nn_] = (a[:, :, 0], a[:, :, 1], a[:, :, 2],
                    np.array([i for _, i in items], np.int64))
    return out


def _clamp(x: int) -> int:
    return max(-(2 ** 62), min(2 ** 62, x))
