"""STL (stereolithography) loader: ``.stl`` bytes -> :class:`MeshData`, vectorised with numpy.

Binary or ASCII is told by size alone: a file of exactly ``84 + 50 * count`` bytes (``count``
the uint32 at offset 80) is binary, whatever its 80-byte header says (many binary files begin
with ``solid``); anything else is read as ASCII (``solid`` / ``facet normal`` / ``outer loop``
/ ``vertex`` x3 / ``endloop`` / ``endfacet`` / ``endsolid``, any letter case, several solids
in one file). Binary per-triangle attribute bytes (some tools' colours) are ignored.

STL stores each triangle's corners on their own, so vertices with exactly equal positions
are welded (0.0 and -0.0 alike) and get smooth area-weighted normals; the file's facet
normals are ignored (a mesh drawn ``smooth: false`` is made faceted by
:func:`.facets.flat_shaded`). The mesh is one group with no material; ``source_positions``
is the number of corners read (3 per triangle).

Errors name ``file:line`` in ASCII files and the triangle index in binary ones; a count in
a binary header that does not match the file's size is an error (``truncated``, or too
many bytes), as are non-finite coordinates and files with no triangles.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ..errors import AssetError, Warnings
from .facets import smooth_normals, weld
from .files import read_mesh_bytes
from .meshdata import MeshData, MeshGroup
from .ply import NUMBER_RE, line_table, parse_numbers

#: Bump when the parser's output changes: the disk cache keys entries with it.
PARSER_VERSION = 1
MAX_STL_BYTES = 4 * 1024 ** 3

_BINARY_TRIANGLE = np.dtype([("normal", "<f4", (3,)), ("corners", "<f4", (3, 3)),
                             ("attribute", "<u2")])
assert _BINARY_TRIANGLE.itemsize == 50

# ASCII line kinds, in the order a facet has them
_SOLID, _FACET, _OUTER, _VERTEX, _ENDLOOP, _ENDFACET, _ENDSOLID, _OTHER = range(8)
_KEYWORDS = {_SOLID: b"solid", _FACET: b"facet", _OUTER: b"outer", _VERTEX: b"vertex",
             _ENDLOOP: b"endloop", _ENDFACET: b"endfacet", _ENDSOLID: b"endsolid"}
_FACET_PATTERN = np.array([_FACET, _OUTER, _VERTEX, _VERTEX, _VERTEX, _ENDLOOP, _ENDFACET])
_LEADING_WS = re.compile(rb"(?m)^ +")
_WS_TABLE = bytes.maketrans(b"\t\x0b\x0c", b"   ")


def read_stl_bytes(path: str | Path) -> bytes:
    return read_mesh_bytes(path, "STL", MAX_STL_BYTES)


def load_stl(path: str | Path, warnings: Warnings) -> MeshData:
    """Parse an STL file (no disk cache)."""
    p = Path(path)
    return parse_stl(p, read_stl_bytes(p), warnings)[0]


def parse_stl(path: str | Path, data: bytes, warnings: Warnings) -> tuple[MeshData, list]:
    """STL bytes -> (MeshData, []). Raises AssetError naming the line (ASCII) or the
    triangle (binary)."""
    p = Path(path)
    if not data or data.isspace():
        raise AssetError.at(p, "empty file: no triangles", line=1)
    if len(data) >= 84:
        count = int.from_bytes(data[80:84], "little")
        if 84 + 50 * count == len(data):
            return _binary(p, data, count), []
    binary = _binary_looking(data)
    if not binary or _starts_like_ascii(data):
        try:
            return _ascii(p, data, warnings), []
        except AssetError:
            if len(data) >= 84 and binary:       # "solid" in a binary header, a wrong count
                _size_mismatch(p, data)
            raise
    if len(data) < 84:
        raise AssetError.at(p, f"not an STL file: {len(data)} bytes is too short for a binary "
                               "STL (84 bytes at least) and it does not begin with 'solid'")
    _size_mismatch(p, data)
    raise AssertionError("unreachable")                           # pragma: no cover


def _starts_like_ascii(data: bytes) -> bool:
    head = data[:1024]
    return head.lstrip()[:5].lower() == b"solid" and b"\0" not in head


def _binary_looking(data: bytes) -> bool:
    """NUL bytes or mostly non-ASCII ones: binary (a binary STL's count, under 2**24, has a
    NUL at offset 83)."""
    head = data[:4096]
    if b"\0" in head:
        return True
    high = len(head) - len(head.translate(None, bytes(range(0x80, 0x100))))
    return high > 0.3 * len(head)


def _size_mismatch(p: Path, data: bytes) -> None:
    count = int.from_bytes(data[80:84], "little")
    need = 84 + 50 * count
    if len(data) < need:
        raise AssetError.at(p, f"truncated binary STL: the header declares {count:,} triangles "
                               f"({need:,} bytes) but the file has {len(data):,} bytes; it ends "
                               f"inside triangle {(len(data) - 84) // 50}")
    raise AssetError.at(p, f"binary STL: the header declares {count:,} triangles ({need:,} "
                           f"bytes) but the file has {len(data):,} bytes "
                           f"({len(data) - need:,} more than the triangles take)")


# ----------------------------------------------------------------------------- binary

def _binary(p: Path, data: bytes, count: int) -> MeshData:
    if count == 0:
        raise AssetError.at(p, "no triangles: the binary STL declares 0 triangles")
    tri = np.frombuffer(data, _BINARY_TRIANGLE, count, 84)
    corners = tri["corners"].reshape(-1, 3)
    if not np.isfinite(corners).all():
        bad = ~np.isfinite(corners).all(axis=1)
        k = int(np.argmax(bad))
        raise AssetError.at(p, f"triangle {k // 3}: vertex {k % 3} is not finite "
                               f"({', '.join(f'{v:g}' for v in corners[k].tolist())})")
    return _mesh(p, corners)


# ----------------------------------------------------------------------------- ascii

def _ascii(p: Path, data: bytes, warnings: Warnings) -> MeshData:
    text = data
    if b"\r" in text:
        text = text.replace(b"\r\n", b"\n").replace(b"\r", b"\n")
    text = _LEADING_WS.sub(b"", text.translate(_WS_TABLE))     # line numbers are kept
    if not text.endswith(b"\n"):
        text += b"\n"
    starts, ends, words = line_table(text)
    low = np.frombuffer(text.lower(), np.uint8)
    rows = np.flatnonzero(words)                                 # non-blank lines
    kind = _classify(low, starts[rows])

    def err(i: int, msg: str) -> AssetError:                     # i: index into rows
        return AssetError.at(p, msg, line=int(rows[i]) + 1)

    def word(i: int) -> str:
        li = int(rows[i])
        w = text[int(starts[li]):int(ends[li])].split(b" ")[0]
        return w[:40].decode("latin-1")

    other = np.flatnonzero(kind == _OTHER)
    if len(other):
        i = int(other[0])
        raise err(i, f"unexpected '{word(i)}' (expected solid, facet, outer loop, vertex, "
                     "endloop, endfacet or endsolid)")
    if kind[0] != _SOLID:
        raise err(0, f"expected 'solid', found '{word(0)}'")
    marker = (kind == _SOLID) | (kind == _ENDSOLID)
    inner = np.flatnonzero(~marker)
    ik = kind[inner]
    want = _FACET_PATTERN[np.arange(len(ik)) % 7]
    wrong = np.flatnonzero(ik != want)
    marks = np.flatnonzero(marker)
    mid = np.flatnonzero(np.searchsorted(inner, marks) % 7 != 0)
    # the first of: a line out of the facet pattern, a solid/endsolid inside a facet
    first_wrong = int(inner[wrong[0]]) if len(wrong) else len(kind)
    first_mid = int(marks[mid[0]]) if len(mid) else len(kind)
    if first_mid < first_wrong:
        raise err(first_mid, f"'{word(first_mid)}' inside a facet")
    if len(wrong):
        raise err(first_wrong, f"expected '{_keyword(int(want[wrong[0]]))}', found '{word(first_wrong)}'")
    if len(ik) % 7:
        raise err(len(kind) - 1, "the file ends inside a facet")
    mk = kind[marks]
    expect = np.where(np.arange(len(mk)) % 2 == 0, _SOLID, _ENDSOLID)
    bad = np.flatnonzero(mk != expect)
    if len(bad):
        i = int(marks[bad[0]])
        what = ("'solid' before the previous solid's 'endsolid'" if mk[bad[0]] == _SOLID
                else "'endsolid' without a 'solid'")
        raise err(i, what)
    # facets between an endsolid and the next solid are outside any solid
    facets = inner[ik == _FACET]
    last_mark = np.searchsorted(marks, facets) - 1            # >= 0: the first line is solid
    outside = mk[last_mark] != _SOLID
    if outside.any():
        raise err(int(facets[np.argmax(outside)]), "facet outside a solid (after 'endsolid')")
    if len(mk) % 2:
        warnings.warn(p, "the last solid has no 'endsolid'", int(rows[-1]) + 1)
    if len(facets) == 0:
        raise err(len(kind) - 1, "no triangles: the file has no facets")

    vlines = rows[inner[ik == _VERTEX]]
    nw = words[vlines]
    few = np.flatnonzero(nw != 4)
    if len(few):
        li = int(vlines[few[0]])
        raise AssetError.at(p, f"a vertex needs 3 coordinates, found {int(nw[few[0]]) - 1}",
                            line=li + 1)
    buf = np.frombuffer(text, np.uint8)
    d = np.zeros(len(buf) + 1, np.int8)
    d[starts[vlines] + 6] = 1                          # after "vertex"
    d[ends[vlines] + 1] -= 1                           # through the newline
    mask = np.cumsum(d[:-1], dtype=np.int8).view(bool)
    vals = parse_numbers(buf[mask].tobytes(), 3 * len(vlines))
    if vals is None:
        for li in vlines.tolist():
            for w in text[int(starts[li]) + 6:int(ends[li])].split():
                if not NUMBER_RE.fullmatch(w.decode("latin-1")):
                    raise AssetError.at(p, f"'{w[:40].decode('latin-1')}' is not a number",
                                        line=li + 1)
        raise AssetError.at(p, "cannot read the vertex coordinates",   # pragma: no cover
                            line=int(vlines[0]) + 1)
    with np.errstate(over="ignore", invalid="ignore"):
        corners = vals.reshape(-1, 3).astype(np.float32)
    bad_c = ~np.isfinite(corners).all(axis=1)
    if bad_c.any():
        k = int(np.argmax(bad_c))
        raise AssetError.at(p, "vertex coordinate is not finite ("
                               + ", ".join(f"{v:g}" for v in vals[3 * k:3 * k + 3].tolist()) + ")",
                            line=int(vlines[k]) + 1)
    return _mesh(p, corners)


def _keyword(k: int) -> str:
    return {_OUTER: "outer loop"}.get(k, _KEYWORDS[k].decode())


def _classify(low: np.ndarray, first: np.ndarray) -> np.ndarray:
    """The kind of each line from its first bytes (lower case): the keyword in full, then a
    space or the line's end."""
    last = len(low) - 1
    c0 = low[first]
    c3 = low[np.minimum(first + 3, last)]
    guess = np.full(len(first), _OTHER, np.int64)
    guess[c0 == ord("s")] = _SOLID
    guess[c0 == ord("f")] = _FACET
    guess[c0 == ord("o")] = _OUTER
    guess[c0 == ord("v")] = _VERTEX
    e = c0 == ord("e")
    guess[e & (c3 == ord("l"))] = _ENDLOOP
    guess[e & (c3 == ord("f"))] = _ENDFACET
    guess[e & (c3 == ord("s"))] = _ENDSOLID
    kind = np.full(len(first), _OTHER, np.int64)
    for k, kw in _KEYWORDS.items():
        idx = np.flatnonzero(guess == k)
        if len(idx) == 0:
            continue
        at = first[idx][:, None] + np.arange(len(kw) + 1)
        got = low[np.minimum(at, last)]
        ok = (got[:, :-1] == np.frombuffer(kw, np.uint8)).all(axis=1)
        ok &= (got[:, -1] == 32) | (got[:, -1] == 10)
        kind[idx[ok]] = k
    return kind


# ----------------------------------------------------------------------------- mesh

def _mesh(p: Path, corners: np.ndarray) -> MeshData:
    """Weld equal corners, smooth area-weighted normals: the STL's MeshData."""
    positions, inverse = weld(corners)
    tris = inverse.reshape(-1, 3).astype(np.uint32)
    normals = smooth_normals(positions, tris)
    n = len(positions)
    return MeshData(positions=positions, normals=normals, uvs=np.zeros((n, 2), np.float32),
                    indices=tris, colors=None, groups=(MeshGroup(None, 0, len(tris)),),
                    source=str(p), source_positions=len(corners))
