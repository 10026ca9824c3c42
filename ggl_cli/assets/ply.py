"""PLY (Stanford polygon) loader: ``.ply`` bytes -> :class:`MeshData`, vectorised with numpy.

Reads ``ascii``, ``binary_little_endian`` and ``binary_big_endian`` files: every scalar type
name (``char uchar short ushort int uint float double`` and ``int8 ... float64``), comments
and ``obj_info``, and elements it does not use (skipped, in binary by their sizes, list
properties included). What it takes from the file:

- ``vertex``: ``x y z``; normals ``nx ny nz``; colours ``red green blue`` (or ``r g b``,
  ``diffuse_red ...``): integer types are scaled to 0..1 (``uchar`` / 255, ``ushort`` /
  65535), float ones used as they are; an ``alpha`` property is ignored (MeshData colours
  are RGB). UVs ``s t``, ``u v``, ``texture_u texture_v`` or ``texture_s texture_t``, used
  as they are, like OBJ's ``vt`` (OpenGL convention, v up, no flip).
- ``face``: a ``vertex_indices`` (or ``vertex_index``) list of any length, fan-triangulated
  in file order (faces of fewer than 3 vertices are skipped with a warning); ``tristrips``:
  ``vertex_indices`` lists with -1 restarts, alternate triangles flipped to keep the winding.
- Normals missing from the file (or of zero length) are the smooth area-weighted vertex
  normals of the faces.
- A file with no faces (no face element, or zero of them) is a point cloud: ``mode ==
  "points"``, indices ``arange(N)[:, None]``, normals from the file or zeros (unlit).

Errors name ``file:line`` for ASCII files (header and body lines); in binary bodies they
name the element and its index (``face 12: vertex index 99 out of range (8 vertices)``).
A header is checked against the file's size before anything is allocated: element counts
whose smallest possible encoding does not fit in the bytes after the header are refused.

How it stays fast: a binary element of fixed-size rows is one ``np.frombuffer`` view with a
structured dtype, and so is a face list whose rows all have the same count (checked on the
view); mixed face sizes are found run by run (each run one view, short runs by a Python
walk) and bucketed by size with numpy. ASCII bodies are tokenised with numpy and each
element's rows parsed by one ``np.fromstring``; a careful per-line parser only runs to name
the line of an error.
"""

from __future__ import annotations

import re
import struct
import warnings as _pywarnings
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..errors import AssetError, Warnings
from .facets import smooth_normals
from .files import read_mesh_bytes
from .meshdata import MeshData, MeshGroup

#: Bump when the parser's output changes: the disk cache keys entries with it.
PARSER_VERSION = 1
MAX_PLY_BYTES = 4 * 1024 ** 3          # larger files are refused, not parsed

_SCALAR_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}
_STRUCT_CODES = {"i1": "b", "u1": "B", "i2": "h", "u2": "H", "i4": "i", "u4": "I"}
_POSITION = ("x", "y", "z")
_NORMALS = (("nx", "ny", "nz"), ("normal_x", "normal_y", "normal_z"))
_COLOURS = (("red", "green", "blue"), ("r", "g", "b"),
            ("diffuse_red", "diffuse_green", "diffuse_blue"))
_UVS = (("s", "t"), ("u", "v"), ("texture_u", "texture_v"), ("texture_s", "texture_t"))
_FACE_LISTS = ("vertex_indices", "vertex_index")
NUMBER_RE = re.compile(r"[+-]?(\d+\.?\d*([eE][+-]?\d+)?|\.\d+([eE][+-]?\d+)?|nan|inf|infinity)",
                        re.IGNORECASE | re.ASCII)
_WS_TABLE = bytes.maketrans(b"\t\x0b\x0c", b"   ")


# ----------------------------------------------------------------------------- reading

def read_ply_bytes(path: str | Path) -> bytes:
    return read_mesh_bytes(path, "PLY", MAX_PLY_BYTES)


def finish_mesh(path: Path, mesh: MeshData, links: list, warnings: Warnings) -> MeshData:
    """A MeshFormat's ``finish`` for formats with nothing outside the cache: the mesh as it
    is, named after ``path``."""
    return replace(mesh, source=str(path))


def load_ply(path: str | Path, warnings: Warnings) -> MeshData:
    """Parse a PLY file (no disk cache)."""
    p = Path(path)
    mesh, links = parse_ply(p, read_ply_bytes(p), warnings)
    return finish_mesh(p, mesh, links, warnings)


# ----------------------------------------------------------------------------- header

@dataclass
class _Prop:
    name: str
    type: str                       # numpy type code ("f4"); for lists the items' type
    count_type: str | None = None   # list properties: the count's type code
    line: int = 0

    @property
    def is_list(self) -> bool:
        return self.count_type is not None


@dataclass
class _Element:
    name: str
    count: int
    line: int
    props: list[_Prop] = field(default_factory=list)

    def prop(self, name: str) -> tuple[int, _Prop] | None:
        for i, p in enumerate(self.props):
            if p.name == name:
                return i, p
        return None


@dataclass
class _Header:
    fmt: str                        # "ascii", "<" or ">"
    elements: list[_Element]
    body: int                       # offset of the first body byte
    lines: int                      # header lines, end_header's included
    end_line: int                   # the end_header line


_END_RE = re.compile(rb"(?:\A|[\r\n])end_header[ \t]*(\r\n|\r|\n|\Z)")


def _parse_header(p: Path, data: bytes) -> _Header:
    if not data or data.isspace():
        raise AssetError.at(p, "empty file: not a PLY file (no vertices)", line=1)
    if not (data.startswith(b"ply") and data[3:4] in (b"\n", b"\r", b" ", b"\t")):
        raise AssetError.at(p, "not a PLY file: it does not start with 'ply'", line=1)
    m = _END_RE.search(data)
    if m is None:
        raise AssetError.at(p, "the PLY header has no end_header line",
                            line=data.count(b"\n") + 1)
    body = m.end()
    if m.group(1) == b"\r\n" and data[3:5] != b"\r\n" and data[3:4] == b"\r":
        body -= 1              # the header's lines end with CR alone: the LF is body data
    text = data[:m.start(1)].decode("latin-1")
    lines = re.split(r"\r\n|\r|\n", text)
    if lines[0].strip() != "ply":
        raise AssetError.at(p, "not a PLY file: the first line is not 'ply'", line=1)
    fmt = None
    elements: list[_Element] = []
    names: set[str] = set()
    for lineno, raw in enumerate(lines[1:], 2):
        words = raw.split()
        if not words:
            continue
        kw = words[0]
        if kw in ("comment", "obj_info"):
            continue
        if kw == "format":
            if fmt is not None:
                raise AssetError.at(p, "a second format line", line=lineno)
            if len(words) != 3:
                raise AssetError.at(p, "bad format line: expected 'format <ascii|binary_little_endian|"
                                       "binary_big_endian> 1.0'", line=lineno)
            fmt = {"ascii": "ascii", "binary_little_endian": "<",
                   "binary_big_endian": ">"}.get(words[1])
            if fmt is None:
                raise AssetError.at(p, f"unknown PLY format '{words[1][:40]}' (expected ascii, "
                                       "binary_little_endian or binary_big_endian)", line=lineno)
            if words[2] not in ("1.0", "1"):
                raise AssetError.at(p, f"unsupported PLY version '{words[2][:40]}' (expected 1.0)",
                                    line=lineno)
        elif kw == "element":
            if len(words) != 3 or not words[2].isdigit() or not words[2].isascii():
                raise AssetError.at(p, "bad element line: expected 'element <name> <count>'",
                                    line=lineno)
            if len(words[2]) > 18:
                raise AssetError.at(p, f"element count {words[2][:40]}... is absurdly large", line=lineno)
            if words[1] in names:
                raise AssetError.at(p, f"element '{words[1][:40]}' is declared twice", line=lineno)
            names.add(words[1])
            elements.append(_Element(words[1], int(words[2]), lineno))
        elif kw == "property":
            if not elements:
                raise AssetError.at(p, "property before any element", line=lineno)
            el = elements[-1]
            if len(words) >= 2 and words[1] == "list":
                if len(words) != 5:
                    raise AssetError.at(p, "bad property line: expected 'property list "
                                           "<count type> <item type> <name>'", line=lineno)
                ct, it, name = _type_of(p, words[2], lineno), _type_of(p, words[3], lineno), words[4]
                if ct[0] == "f":
                    raise AssetError.at(p, f"list count type '{words[2]}' must be an integer type",
                                        line=lineno)
                prop = _Prop(name, it, ct, lineno)
            else:
                if len(words) != 3:
                    raise AssetError.at(p, "bad property line: expected 'property <type> <name>'",
                                        line=lineno)
                prop = _Prop(words[2], _type_of(p, words[1], lineno), None, lineno)
            if el.prop(prop.name) is not None:
                raise AssetError.at(p, f"property '{prop.name[:40]}' is declared twice in "
                                       f"element '{el.name[:40]}'", line=lineno)
            el.props.append(prop)
        elif kw == "end_header":
            break
        else:
            raise AssetError.at(p, f"unknown header line '{raw.strip()[:40]}'", line=lineno)
    if fmt is None:
        raise AssetError.at(p, "the PLY header has no format line", line=len(lines))
    h = _Header(fmt, elements, body, len(lines), len(lines))
    _check_sizes(p, data, h)
    return h


def _type_of(p: Path, word: str, line: int) -> str:
    t = _SCALAR_TYPES.get(word)
    if t is None:
        raise AssetError.at(p, f"unknown property type '{word[:40]}'", line=line)
    return t


def _size(code: str) -> int:
    return int(code[1])


def _check_sizes(p: Path, data: bytes, h: _Header) -> None:
    """Refuse element counts whose smallest encoding does not fit in the rest of the file
    (before anything is allocated): binary rows take at least their scalars and list counts,
    ASCII rows at least two characters ("0 ") per property."""
    remaining = len(data) - h.body
    need = 0
    for el in h.elements:
        if h.fmt == "ascii":
            row = 2 * len(el.props)
        else:
            row = sum(_size(pr.count_type) if pr.count_type else _size(pr.type) for pr in el.props)
        need += el.count * row
        if need - (1 if h.fmt == "ascii" and need else 0) > remaining:
            raise AssetError.at(p, f"the header declares {el.count} '{el.name[:40]}' elements, "
                                   f"at least {need:,} bytes with those before it, but only "
                                   f"{remaining:,} bytes follow the header (truncated file?)",
                                line=el.line)


# ----------------------------------------------------------------------------- tables

class _Table:
    """The rows of one element, as read from the body: scalar columns and list properties."""

    def __init__(self, path: Path, el: _Element):
        self.path = path
        self.el = el
        self.n = el.count

    def error(self, row: int, msg: str) -> AssetError:
        return AssetError.at(self.path, f"{self.el.name} {row}: {msg}")

    def scalar(self, i: int) -> np.ndarray:                      # pragma: no cover
        raise NotImplementedError

    def uniform_list(self, i: int) -> np.ndarray | None:
        """(n, c) items of list property ``i`` when every row has the same count c."""
        return None

    def flat_list(self, i: int) -> tuple[np.ndarray, np.ndarray]:   # pragma: no cover
        """(counts (n,) int64, every row's items in row order)."""
        raise NotImplementedError


class _BinaryView(_Table):
    """Rows of one fixed size (lists of one count each): a structured view of the body."""

    def __init__(self, path: Path, el: _Element, view: np.ndarray, counts: tuple[int, ...]):
        super().__init__(path, el)
        self.view = view
        lists = [i for i, pr in enumerate(el.props) if pr.is_list]
        self.counts = dict(zip(lists, counts))      # list property index -> its count

    def scalar(self, i: int) -> np.ndarray:
        return self.view[f"f{i}"]

    def uniform_list(self, i: int) -> np.ndarray:
        return self.view[f"f{i}"].reshape(self.n, self.counts[i])

    def flat_list(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        items = self.uniform_list(i)
        return np.full(self.n, items.shape[1], np.int64), items.reshape(-1)


def _empty_table(p: Path, fmt: str, el: _Element) -> _BinaryView:
    """An element of no rows (either format)."""
    zeros = tuple(0 for pr in el.props if pr.is_list)
    return _BinaryView(p, el, np.zeros(0, _row_dtype("<" if fmt == "ascii" else fmt, el, zeros)),
                       zeros)


class _BinaryRows(_Table):
    """Rows of varying size: each row's offset and list counts, fields gathered from bytes."""

    def __init__(self, path: Path, el: _Element, buf: np.ndarray, fmt: str,
                 starts: np.ndarray, counts: dict[int, np.ndarray]):
        super().__init__(path, el)
        self.buf = buf
        self.fmt = fmt
        self.starts = starts
        self.counts = counts          # list property index -> (n,) counts

    def _offset(self, i: int) -> np.ndarray:
        off = self.starts.copy()
        const = 0
        for j, pr in enumerate(self.el.props[:i]):
            if pr.count_type:
                const += _size(pr.count_type)
                off += self.counts[j] * _size(pr.type)
            else:
                const += _size(pr.type)
        return off + const

    def _gather(self, pos: np.ndarray, code: str) -> np.ndarray:
        size = _size(code)
        raw = self.buf[pos[:, None] + np.arange(size)]
        return raw.view(np.dtype(self.fmt + code)).reshape(-1)

    def scalar(self, i: int) -> np.ndarray:
        return self._gather(self._offset(i), self.el.props[i].type)

    def uniform_list(self, i: int) -> np.ndarray | None:
        c = self.counts[i]
        if len(c) == 0 or not (c == c[0]).all():
            return None
        return self.flat_list(i)[1].reshape(self.n, int(c[0]))

    def flat_list(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        pr = self.el.props[i]
        assert pr.count_type is not None
        counts = self.counts[i]
        items = self._offset(i) + _size(pr.count_type)
        isize = _size(pr.type)
        total = int(counts.sum())
        first = np.zeros(len(counts), np.int64)
        np.cumsum(counts[:-1], out=first[1:])
        within = np.arange(total, dtype=np.int64) - np.repeat(first, counts)
        pos = np.repeat(items, counts) + within * isize
        return counts, self._gather(pos, pr.type)


class _AsciiRows(_Table):
    """Rows of an ASCII element: the numbers of its lines (int64 when every property is an
    integer, else float64; (n, k) when the rows hold k scalars and no list), where each
    property's first number lies in every row, the list counts; errors name the line."""

    def __init__(self, path: Path, el: _Element, vals: np.ndarray, pos: dict[int, np.ndarray],
                 counts: dict[int, np.ndarray], row_lines: np.ndarray):
        super().__init__(path, el)
        self.vals = vals
        self.pos = pos
        self.counts = counts
        self.row_lines = row_lines    # file line (1-based) of each row

    def error(self, row: int, msg: str) -> AssetError:
        return AssetError.at(self.path, f"{self.el.name} {row}: {msg}",
                             line=int(self.row_lines[row]))

    def scalar(self, i: int) -> np.ndarray:
        if self.vals.ndim == 2:                    # rows of scalars only: one column each
            return self.vals[:, i]
        return self.vals[self.pos[i]]

    def uniform_list(self, i: int) -> np.ndarray | None:
        c = self.counts[i]
        if len(c) == 0 or not (c == c[0]).all():
            return None
        k = int(c[0])
        return self.vals[(self.pos[i] + 1)[:, None] + np.arange(k)]

    def flat_list(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        counts = self.counts[i]
        total = int(counts.sum())
        first = np.zeros(len(counts), np.int64)
        np.cumsum(counts[:-1], out=first[1:])
        within = np.arange(total, dtype=np.int64) - np.repeat(first, counts)
        return counts, self.vals[np.repeat(self.pos[i] + 1, counts) + within]


# ----------------------------------------------------------------------------- binary body

_WANTED = ("vertex", "face", "tristrips")


def _read_binary(p: Path, data: bytes, h: _Header) -> dict[str, _Table]:
    buf = np.frombuffer(data, np.uint8)
    off = h.body
    out: dict[str, _Table] = {}
    for el in h.elements:
        if el.count == 0 or not el.props:
            if el.name in _WANTED:
                out[el.name] = _empty_table(p, h.fmt, el)
            continue
        if not any(pr.is_list for pr in el.props):
            dt = _row_dtype(h.fmt, el, ())
            have = (len(data) - off) // dt.itemsize
            if have < el.count:
                raise AssetError.at(p, f"truncated file: it ends inside {el.name} {have} "
                                       f"(the header declares {el.count})")
            if el.name in _WANTED:
                out[el.name] = _BinaryView(p, el, np.frombuffer(data, dt, el.count, off), ())
            off += el.count * dt.itemsize
            continue
        table, off = _scan_lists(p, data, buf, h.fmt, el, off)
        if el.name in _WANTED:
            out[el.name] = table
    return out


def _row_dtype(fmt: str, el: _Element, counts: tuple[int, ...]) -> np.dtype:
    """The structured dtype of a row whose list properties have ``counts`` items."""
    fields: list[tuple] = []
    k = 0
    for i, pr in enumerate(el.props):
        if pr.count_type:
            fields.append((f"c{i}", fmt + pr.count_type))
            fields.append((f"f{i}", fmt + pr.type, (counts[k],)))
            k += 1
        else:
            fields.append((f"f{i}", fmt + pr.type))
    return np.dtype(fields)


class _Walker:
    """Reads one row's list counts with ``struct``: the per-row Python step of a scan."""

    def __init__(self, p: Path, data: bytes, fmt: str, el: _Element):
        self.p, self.data, self.el = p, data, el
        self.end = len(data)
        steps: list[tuple[int, struct.Struct | None, int]] = []
        for pr in el.props:
            if pr.count_type:
                steps.append((_size(pr.count_type), struct.Struct(fmt + _STRUCT_CODES[pr.count_type]),
                              _size(pr.type)))
            else:
                steps.append((_size(pr.type), None, 0))
        self.steps = steps
        #: (bytes before the count, item size, bytes after the list) of rows with one list
        #: whose count is a uchar (the usual face list, with or without other properties)
        self.uchar_list: tuple[int, int, int] | None = None
        lists = [i for i, pr in enumerate(el.props) if pr.count_type]
        if len(lists) == 1 and el.props[lists[0]].count_type == "u1":
            k = lists[0]
            self.uchar_list = (sum(size for size, _, _ in steps[:k]), steps[k][2],
                               sum(size for size, _, _ in steps[k + 1:]))

    def uchar_rows(self, p: int, r: int, k: int, starts: np.ndarray, counts: np.ndarray) -> int:
        """Walk ``k`` rows of a one-uchar-list element from offset ``p`` (row ``r``): fill
        their ``starts`` and ``counts``; returns the offset after them."""
        assert self.uchar_list is not None
        pre, isize, post = self.uchar_list
        d = self.data
        ss: list[int] = []
        cc: list[int] = []
        try:
            for _ in range(k):
                c = d[p + pre]
                ss.append(p)
                cc.append(c)
                p += pre + 1 + c * isize + post
        except IndexError:        # at row r + len(ss); the one before may be what overran
            raise self.truncated(r + len(ss) - (1 if ss and p > self.end else 0)) from None
        if p > self.end:
            raise self.truncated(r + k - 1)
        starts[r:r + k] = ss
        counts[r:r + k] = cc
        return p

    def row(self, p: int, r: int) -> tuple[tuple[int, ...], int]:
        counts = []
        for size, st, isize in self.steps:
            if p + size > self.end:
                raise self.truncated(r)
            if st is not None:
                c = st.unpack_from(self.data, p)[0]
                if c < 0:
                    raise AssetError.at(self.p, f"{self.el.name} {r}: negative list count {c}")
                counts.append(c)
                p += c * isize
            p += size
        if p > self.end:
            raise self.truncated(r)
        return tuple(counts), p

    def truncated(self, r: int) -> AssetError:
        return AssetError.at(self.p, f"truncated file: it ends inside {self.el.name} {r} "
                                     f"(the header declares {self.el.count})")


def _scan_lists(p: Path, data: bytes, buf: np.ndarray, fmt: str, el: _Element, off: int
                ) -> tuple[_Table, int]:
    """Find the rows of an element with list properties, from ``off``; returns the table and
    the offset after it. All rows alike (the usual face list) -> one structured view."""
    walk = _Walker(p, data, fmt, el)
    n = el.count
    list_idx = [i for i, pr in enumerate(el.props) if pr.count_type]
    dtypes: dict[tuple[int, ...], np.dtype] = {}

    def run_length(cs: tuple[int, ...], start: int, limit: int) -> tuple[int, np.ndarray | None]:
        """How many rows from ``start`` (at most ``limit``) have counts ``cs``, and their view."""
        dt = dtypes.get(cs)
        if dt is None:
            dt = dtypes[cs] = _row_dtype(fmt, el, cs)
        m = min(limit, (len(data) - start) // dt.itemsize)
        if m <= 1:
            return 1, None
        view = np.frombuffer(data, dt, m, start)
        ok = np.ones(m, bool)
        for i, c in zip(list_idx, cs):
            ok &= view[f"c{i}"] == c
        j = m if ok.all() else int(np.argmin(ok))
        return j, view

    cs, q = walk.row(off, 0)
    j, view = run_length(cs, off, n)
    if j == n:                                     # every row alike: one view
        if view is None:                           # a single row
            view = np.frombuffer(data, dtypes[cs], 1, off)
        return _BinaryView(p, el, view, cs), off + n * (q - off)
    starts = np.empty(n, np.int64)
    counts = {i: np.empty(n, np.int64) for i in list_idx}
    r, pos, block = 0, off, 256
    while r < n:
        cs, q = walk.row(pos, r)
        stride = q - pos
        j, _ = run_length(cs, pos, min(n - r, block))
        starts[r:r + j] = pos + stride * np.arange(j, dtype=np.int64)
        for i, c in zip(list_idx, cs):
            counts[i][r:r + j] = c
        r += j
        pos += j * stride
        if j == block:
            block = min(block * 4, 1 << 20)
            continue
        block = 256
        if j < 16:                                 # short runs: walk rows in Python a while
            k = min(n - r, 4096)
            if k and walk.uchar_list is not None:
                pos = walk.uchar_rows(pos, r, k, starts, counts[list_idx[0]])
            elif k:
                ss: list[int] = []
                cc: list[tuple[int, ...]] = []
                for t in range(r, r + k):
                    cs, q = walk.row(pos, t)
                    ss.append(pos)
                    cc.append(cs)
                    pos = q
                starts[r:r + k] = ss
                arr = np.asarray(cc, np.int64).reshape(k, len(list_idx))
                for col, i in enumerate(list_idx):
                    counts[i][r:r + k] = arr[:, col]
            r += k
    if pos > len(data):                            # pragma: no cover (the walker checks)
        raise walk.truncated(n - 1)
    return _BinaryRows(p, el, buf, fmt, starts, counts), pos


# ----------------------------------------------------------------------------- ascii body

@dataclass
class _AsciiBody:
    text: bytes
    starts: np.ndarray       # line starts
    ends: np.ndarray         # newline offsets
    tokens: np.ndarray       # tokens per line
    rows: np.ndarray         # indices of lines with tokens (the element rows, in order)
    first_line: int          # file line number of the body's first line


def _ascii_body(data: bytes, h: _Header) -> _AsciiBody:
    text = data[h.body:]
    if b"\r" in text:
        text = text.replace(b"\r\n", b"\n").replace(b"\r", b"\n")
    text = text.translate(_WS_TABLE)
    if not text.endswith(b"\n"):
        text += b"\n"
    starts, ends, tokens = line_table(text)
    return _AsciiBody(text, starts, ends, tokens, np.flatnonzero(tokens), h.lines + 1)


def line_table(text: bytes) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(line starts, newline offsets, words per line) of ``text``: LF line ends, spaces
    only (no tabs), ending with a newline."""
    buf = np.frombuffer(text, np.uint8)
    ends = np.flatnonzero(buf == 10)
    starts = np.empty(len(ends), np.int64)
    starts[0] = 0
    starts[1:] = ends[:-1] + 1
    ws = (buf == 32) | (buf == 10)
    first = ~ws
    first[1:] &= ws[:-1]                        # the first character of every word
    before = np.searchsorted(np.flatnonzero(first), ends)      # words before each newline
    words = np.empty(len(ends), np.int64)
    words[0] = before[0]
    np.subtract(before[1:], before[:-1], out=words[1:])
    return starts, ends, words


def _read_ascii(p: Path, data: bytes, h: _Header, warnings: Warnings) -> dict[str, _Table]:
    body = _ascii_body(data, h)
    cursor = 0
    out: dict[str, _Table] = {}
    for el in h.elements:
        n = el.count
        if n == 0 or not el.props:
            if el.name in _WANTED:
                out[el.name] = _empty_table(p, h.fmt, el)
            continue
        lines = body.rows[cursor:cursor + n]
        if len(lines) < n:
            last = len(body.starts) + body.first_line - 1
            raise AssetError.at(p, f"truncated file: it ends after {len(lines)} of the {n} "
                                   f"'{el.name}' rows the header declares", line=last)
        cursor += n
        if el.name in _WANTED:
            out[el.name] = _ascii_element(p, body, el, lines)
    if cursor < len(body.rows):
        line = int(body.rows[cursor]) + body.first_line
        warnings.warn(p, f"{len(body.rows) - cursor} lines after the last element ignored", line)
    return out


def _ascii_element(p: Path, body: _AsciiBody, el: _Element, lines: np.ndarray) -> _AsciiRows:
    row_lines = lines + body.first_line
    ntok = body.tokens[lines]
    k = len(el.props)
    scalars_only = not any(pr.is_list for pr in el.props)
    if scalars_only:
        bad = np.flatnonzero(ntok != k)
        if len(bad):
            r = int(bad[0])
            raise AssetError.at(p, f"{el.name} {r}: expected {k} values, found {int(ntok[r])}",
                                line=int(row_lines[r]))
    region = body.text[int(body.starts[lines[0]]):int(body.ends[lines[-1]])]
    total = int(ntok.sum())
    integers = all(pr.type[0] != "f" for pr in el.props)
    vals = parse_numbers(region, total, integers)
    if vals is None:
        vals = _slow_numbers(p, body, el, lines)
    n = len(lines)
    if scalars_only:
        return _AsciiRows(p, el, vals.reshape(n, k), {}, {}, row_lines)
    row_off = np.zeros(n, np.int64)
    np.cumsum(ntok[:-1], out=row_off[1:])
    row_end = row_off + ntok
    cur = row_off.copy()
    pos = {}
    counts = {}
    for i, pr in enumerate(el.props):
        short = cur >= row_end
        if short.any():
            r = int(np.argmax(short))
            raise AssetError.at(p, f"{el.name} {r}: the line ends before property '{pr.name}'",
                                line=int(row_lines[r]))
        pos[i] = cur.copy()
        if not pr.is_list:
            cur += 1
            continue
        c = vals[cur]
        ok = np.isfinite(c) & (c >= 0) & (c <= 2 ** 31) & (c == np.floor(c))
        if not ok.all():
            r = int(np.argmin(ok))
            raise AssetError.at(p, f"{el.name} {r}: list count {c[r]:g} is not a count",
                                line=int(row_lines[r]))
        ci = c.astype(np.int64)
        counts[i] = ci
        cur += 1 + ci
    wrong = cur != row_end
    if wrong.any():
        r = int(np.argmax(wrong))
        want = int(cur[r] - row_off[r])
        raise AssetError.at(p, f"{el.name} {r}: expected {want} values (as the list counts say), "
                               f"found {int(ntok[r])}", line=int(row_lines[r]))
    return _AsciiRows(p, el, vals, pos, counts, row_lines)


def parse_numbers(text: bytes, total: int, integers: bool = False) -> np.ndarray | None:
    """The ``total`` numbers of ``text`` (whitespace-separated), or None if they are not
    that: int64 when ``integers`` and every number is an integer, else float64.

    Tried fastest first: integers by ``np.fromstring`` (ten times faster than floats), then
    decimals without exponents by :func:`_decimals`, then ``np.fromstring`` of floats.
    """
    if integers:
        ints = _fromstring(text, np.int64)
        if ints is not None and len(ints) == total:
            return ints
    vals = _decimals(text, total)
    if vals is None:
        vals = _fromstring(text, np.float64)
    return vals if vals is not None and len(vals) == total else None


def _fromstring(text: bytes, dtype: type) -> np.ndarray | None:
    try:
        with _pywarnings.catch_warnings():
            _pywarnings.simplefilter("ignore")
            return np.fromstring(text, dtype=dtype, sep=" ")
    except ValueError:
        return None


_NOT_DECIMAL = re.compile(rb"[^0-9 \n.+-]")


def _decimals(text: bytes, total: int) -> np.ndarray | None:
    """Numbers written as decimals (``-0.25``, ``3``, ``.5``; no exponent, no nan) parsed as
    integers with the point taken out and divided by 10**decimals, token by token: about
    four times faster than float parsing and bit-identical to it (an integer below 2**53
    divided by an exact power of ten rounds exactly as strtod does). None when the text is
    not of that shape."""
    if total == 0 or _NOT_DECIMAL.search(text) is not None:
        return None
    arr = np.frombuffer(text, np.uint8)
    ws = (arr == 32) | (arr == 10)
    last = ~ws
    last[:-1] &= ws[1:]                         # the last character of every token
    ends = np.flatnonzero(last)
    if len(ends) != total:
        return None
    dots = np.flatnonzero(arr == 46)
    places = np.zeros(total, np.int64)
    if len(dots):
        tok = np.searchsorted(ends, dots)       # the token each point is in
        if (np.diff(tok) == 0).any():           # two points in one token
            return None
        places[tok] = ends[tok] - dots
        if int(places.max()) > 22:
            return None
    ints = _fromstring(text.translate(None, b".") if len(dots) else text, np.int64)
    if ints is None or len(ints) != total or int(ints.max()) >= 2 ** 53 or int(ints.min()) <= -2 ** 53:
        return None
    vals = ints / np.power(10.0, places)
    zero = np.flatnonzero(ints == 0)
    if len(zero):                               # "-0.0" is -0.0, as strtod has it
        first = ~ws
        first[1:] &= ws[:-1]
        minus = arr[np.flatnonzero(first)[zero]] == 45
        vals[zero[minus]] = -0.0
    return vals


def _slow_numbers(p: Path, body: _AsciiBody, el: _Element, lines: np.ndarray) -> np.ndarray:
    """Parse the rows line by line, to name the line of the first bad number."""
    out: list[float] = []
    for r, li in enumerate(lines.tolist()):
        for raw in body.text[int(body.starts[li]):int(body.ends[li])].split():   # ASCII spaces only
            word = raw.decode("latin-1")
            if not NUMBER_RE.fullmatch(word):
                raise AssetError.at(p, f"{el.name} {r}: '{word[:40]}' is not a number",
                                    line=li + body.first_line)
            out.append(float(word))
    if len(out) != int(body.tokens[lines].sum()):         # pragma: no cover (defensive)
        raise AssetError.at(p, f"{el.name}: cannot read the numbers",
                            line=int(lines[0]) + body.first_line)
    return np.asarray(out, np.float64)


# ----------------------------------------------------------------------------- mesh

def parse_ply(path: str | Path, data: bytes, warnings: Warnings) -> tuple[MeshData, list]:
    """PLY bytes -> (MeshData, []). Raises AssetError naming ``file:line`` (ASCII) or the
    element and its index (binary). ``source_positions`` is the number of vertices."""
    p = Path(path)
    h = _parse_header(p, data)
    els = {el.name: el for el in h.elements}
    vel = els.get("vertex")
    if vel is None:
        raise AssetError.at(p, "no vertices: the header declares no vertex element", line=h.end_line)
    if vel.count == 0:
        raise AssetError.at(p, "no vertices: the header declares 0 vertices", line=vel.line)
    missing = [c for c in _POSITION if vel.prop(c) is None]
    if missing:
        raise AssetError.at(p, "the vertex element has no " + "/".join(missing) + " property",
                            line=vel.line)
    for name in ("face", "tristrips"):
        el = els.get(name)
        if el is not None and el.count:
            _index_list(p, el)                       # checked before the body is read
    with np.errstate(over="ignore", invalid="ignore"):
        tables = (_read_ascii(p, data, h, warnings) if h.fmt == "ascii"
                  else _read_binary(p, data, h))
        return _build(p, tables, warnings), []


def _index_list(p: Path, el: _Element) -> int:
    for name in _FACE_LISTS:
        found = el.prop(name)
        if found is not None:
            i, pr = found
            if not pr.is_list:
                raise AssetError.at(p, f"{el.name} property '{name}' must be a list", line=pr.line)
            if pr.type[0] == "f":
                raise AssetError.at(p, f"{el.name} property '{name}' must hold integers, not "
                                       "floats", line=pr.line)
            return i
    raise AssetError.at(p, f"the {el.name} element has no vertex_indices list", line=el.line)


def _columns(t: _Table, names: tuple[str, ...]) -> tuple[np.ndarray, list[str]] | None:
    """(n, k) float32 of the properties ``names`` when the element has them all."""
    found = [t.el.prop(nm) for nm in names]
    if any(f is None for f in found):
        return None
    out = np.empty((t.n, len(names)), np.float32)
    types = []
    for k, f in enumerate(found):
        assert f is not None
        if f[1].is_list:
            raise AssetError.at(t.path, f"{t.el.name} property '{f[1].name}' must be a number, "
                                        "not a list", line=f[1].line)
        out[:, k] = t.scalar(f[0])
        types.append(f[1].type)
    return out, types


def _finite(t: _Table, arr: np.ndarray, what: str) -> None:
    if np.isfinite(arr.reshape(-1)).all():
        return
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        r = int(np.argmax(bad))
        raise t.error(r, f"{what} is not finite ({', '.join(f'{v:g}' for v in arr[r].tolist())})")


def _build(p: Path, tables: dict[str, _Table], warnings: Warnings) -> MeshData:
    vt = tables["vertex"]
    n = vt.n
    got = _columns(vt, _POSITION)
    assert got is not None
    positions = got[0]
    _finite(vt, positions, "position")
    normals = None
    for names in _NORMALS:
        got = _columns(vt, names)
        if got is not None:
            normals = got[0]
            _finite(vt, normals, "normal")
            break
    uvs = np.zeros((n, 2), np.float32)
    for pair in _UVS:
        got = _columns(vt, pair)
        if got is not None:
            uvs = got[0]
            _finite(vt, uvs, "texture coordinate")
            break
    colors = None
    for triple in _COLOURS:
        got = _columns(vt, triple)
        if got is not None:
            colors, types = got
            _finite(vt, colors, "colour")
            for k, code in enumerate(types):
                if code[0] != "f":
                    colors[:, k] = np.clip(colors[:, k] / (65535.0 if code[1] == "2" else 255.0),
                                           0.0, 1.0)
            break

    parts: list[np.ndarray] = []
    faces = tables.get("face")
    if faces is not None and faces.n:
        parts.append(_face_triangles(p, faces, n, warnings))
    strips = tables.get("tristrips")
    if strips is not None and strips.n:
        parts.append(_strip_triangles(p, strips, n))
    if not parts:                                  # a point cloud
        if normals is None:
            normals = np.zeros((n, 3), np.float32)
        else:
            normals = _unit_or_zero(normals)
        return MeshData(positions=positions, normals=normals, uvs=uvs,
                        indices=np.arange(n, dtype=np.uint32)[:, None], colors=colors,
                        groups=(MeshGroup(None, 0, n),), source=str(p), source_positions=n,
                        mode="points")
    tris = parts[0] if len(parts) == 1 else np.concatenate(parts)
    if len(tris) == 0:
        raise AssetError.at(p, "no triangles: every face has fewer than 3 vertices")
    if normals is None:
        normals = smooth_normals(positions, tris)
    else:
        normals = _unit_or_zero(normals)
        zero = ~normals.any(axis=1)
        if zero.any():
            normals[zero] = smooth_normals(positions, tris)[zero]
    return MeshData(positions=positions, normals=normals, uvs=uvs, indices=tris, colors=colors,
                    groups=(MeshGroup(None, 0, len(tris)),), source=str(p), source_positions=n)


def _unit_or_zero(v: np.ndarray) -> np.ndarray:
    ln = np.sqrt(np.einsum("ij,ij->i", v, v))
    ok = ln > 1e-30
    out = np.zeros_like(v)
    out[ok] = v[ok] / ln[ok, None]
    return out


def _check_indices(t: _Table, rows_of, vals: np.ndarray, n: int, lo: int) -> None:
    """Every index in ``vals`` in ``lo..n-1`` (and whole numbers); else the first bad row's
    error. ``rows_of(k)`` is the row of the k-th value."""
    if vals.size == 0:
        return
    whole = vals.dtype.kind in "iu"
    if whole:
        if int(vals.min()) >= lo and int(vals.max()) < n:
            return
        bad = (vals < lo) | (vals >= n)
    else:
        bad = ~np.isfinite(vals)
        bad |= vals < lo
        bad |= vals >= n
        bad |= vals != np.floor(vals)
        if not bad.any():
            return
    k = int(np.argmax(bad.reshape(-1)))
    v = vals.reshape(-1)[k]
    r = rows_of(k)
    if not whole and (not np.isfinite(v) or v != np.floor(v)):
        raise t.error(r, f"vertex index {v:g} is not a whole number")
    if v < 0:
        raise t.error(r, f"vertex index {int(v)} is negative")
    raise t.error(r, f"vertex index {int(v)} out of range ({n} vertices)")


def _face_triangles(p: Path, t: _Table, n: int, warnings: Warnings) -> np.ndarray:
    i = _index_list(p, t.el)
    uni = t.uniform_list(i)
    if uni is not None:
        c = uni.shape[1]
        if c == 3 and uni.dtype.kind in "iu":       # the usual case: one contiguous check
            tris = uni.astype(np.uint32)           # negative indices wrap to >= 2**31
            if not tris.size or int(tris.max()) < n:
                return tris
        _check_indices(t, lambda k: k // c, uni, n, 0)
        if c == 3:
            return uni.astype(np.uint32)
        if c < 3:
            warnings.warn(p, f"{t.n} faces with fewer than 3 vertices skipped")
            return np.zeros((0, 3), np.uint32)
        counts = np.full(t.n, c, np.int64)
        flat = uni.reshape(-1)
    else:
        counts, flat = t.flat_list(i)
        first = np.zeros(len(counts), np.int64)
        np.cumsum(counts[:-1], out=first[1:])
        _check_indices(t, lambda k: int(np.searchsorted(first, k, side="right")) - 1, flat, n, 0)
    return _fan(p, counts, flat, warnings)


def _fan(p: Path, counts: np.ndarray, flat: np.ndarray, warnings: Warnings) -> np.ndarray:
    """Fan-triangulate polygons of ``counts`` corners (their indices ``flat``), in order."""
    small = int((counts < 3).sum())
    if small:
        warnings.warn(p, f"{small} face{'s' if small > 1 else ''} with fewer than 3 vertices skipped")
    ntri = np.maximum(counts - 2, 0)
    tri_start = np.zeros(len(counts), np.int64)
    np.cumsum(ntri[:-1], out=tri_start[1:])
    first = np.zeros(len(counts), np.int64)
    np.cumsum(counts[:-1], out=first[1:])
    out = np.empty((int(ntri.sum()), 3), np.uint32)
    order = np.argsort(counts, kind="stable")
    sc = counts[order]
    sizes = np.unique(sc[sc >= 3])
    bounds = np.searchsorted(sc, sizes)
    ends = np.searchsorted(sc, sizes, side="right")
    for c, a, b in zip(sizes.tolist(), bounds.tolist(), ends.tolist()):
        rows = order[a:b]
        poly = flat[first[rows][:, None] + np.arange(c)]
        tri = np.empty((len(rows), c - 2, 3), np.int64)
        tri[:, :, 0] = poly[:, :1]
        tri[:, :, 1] = poly[:, 1:-1]
        tri[:, :, 2] = poly[:, 2:]
        dst = tri_start[rows][:, None] + np.arange(c - 2)
        out[dst.reshape(-1)] = tri.reshape(-1, 3)
    return out


def _strip_triangles(p: Path, t: _Table, n: int) -> np.ndarray:
    """Triangles of ``tristrips`` rows: each row a strip, -1 (the largest value of an
    unsigned type) restarts it, every other triangle flipped; triangles repeating a vertex
    (strip stitching) are dropped."""
    i = _index_list(p, t.el)
    counts, flat = t.flat_list(i)
    if flat.dtype.kind == "u":
        flat = np.where(flat == np.iinfo(flat.dtype).max, -1, flat.astype(np.int64))
    first = np.zeros(len(counts), np.int64)
    np.cumsum(counts[:-1], out=first[1:])
    _check_indices(t, lambda k: int(np.searchsorted(first, k, side="right")) - 1, flat, n, -1)
    seq = flat.astype(np.int64)
    # rows end strips too: a -1 between rows
    restart = np.full(len(counts), -1, np.int64)
    seq = np.insert(seq, np.cumsum(counts), restart) if len(seq) else seq
    if len(seq) < 3:
        return np.zeros((0, 3), np.uint32)
    a, b, c = seq[:-2], seq[1:-1], seq[2:]
    valid = (a >= 0) & (b >= 0) & (c >= 0)
    # position of each candidate in its strip: distance from the last restart before it
    idx = np.arange(len(seq), dtype=np.int64)
    last_restart = np.maximum.accumulate(np.where(seq < 0, idx, -1))
    parity = (idx[:-2] - last_restart[:-2] - 1) & 1
    odd = parity == 1
    t0 = np.where(odd, b, a)
    t1 = np.where(odd, a, b)
    keep = valid & (a != b) & (b != c) & (a != c)
    return np.column_stack([t0[keep], t1[keep], c[keep]]).astype(np.uint32)
