"""Wavefront OBJ loader: ``.obj`` bytes -> :class:`MeshData`, vectorised with numpy.

Owns reading and validating OBJ files (every error names ``file:line``), triangulating
polygons (fan for convex ones, ear clipping for concave ones), generating normals where the
file has none (per smoothing group), and merging unique ``(v, vt, vn, normal)`` corners into
vertices. MTL files are parsed by :mod:`.mtl`; :func:`attach_materials` joins the two.
Caching lives in :mod:`.diskcache`, dispatch by extension in :mod:`.registry`.

How it stays fast on million-face files: the file is read as bytes, lines are classified by
their first bytes with numpy, the ``v``/``vt``/``vn``/``f`` lines of each kind are joined into
one buffer and parsed with ``np.fromstring`` (faces in ~4 MB pieces), and faces are bucketed by
(corner format, corner count) so triangulation and index checks run per bucket, not per face.
Python loops only touch the rare lines (``usemtl``, ``s``, ``o``, irregular faces, errors).
"""

from __future__ import annotations

import re
import stat as _stat
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..errors import AssetError, Warnings
from .meshdata import MeshData, MeshGroup, MtlMaterial

#: Bump when the parser's output changes: the disk cache keys entries with it.
PARSER_VERSION = 1

MAX_OBJ_BYTES = 4 * 1024 ** 3          # larger files are refused, not parsed
MAX_FACE_CORNERS = 65536               # "absurd" polygons are refused
AUTO_CREASE_DEGREES = 50.0    # without any ``s`` record: faces bent more than this get a hard edge
_EAR_CLIP_MAX = 4096                   # concave polygons larger than this are fanned (warned)

_ABSENT = np.iinfo(np.int64).min       # "no vt / vn" in raw corner arrays

# line kinds
_K_OTHER, _K_EMPTY, _K_COMMENT, _K_V, _K_VT, _K_VN, _K_F = range(7)
_KIND_NAME = {_K_V: "vertex (v)", _K_VT: "texture coordinate (vt)", _K_VN: "normal (vn)"}

# keywords we accept and ignore silently (object names, free-form attributes we don't need)
_IGNORED = {
    "o", "g", "mg", "vp", "vw", "t", "lod", "usemap", "maplib", "shadow_obj",
    "trace_obj", "ctech", "stech", "bevel", "c_interp", "d_interp", "call", "csh",
}
_FREEFORM = {"cstype", "deg", "bmat", "step", "curv", "curv2", "surf", "parm", "trim",
             "hole", "scrv", "sp", "end", "con"}

_NUM_RE = re.compile(
    rb"^[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|nan|inf|infinity)$", re.IGNORECASE)
_INT_RE = re.compile(rb"^[+-]?\d+$")
_CONT_RE = re.compile(rb"\\ *\n")
_INLINE_COMMENT_RE = re.compile(rb" #[^\n]*")
_WS_TABLE = bytes.maketrans(b"\t\x0b\x0c", b"   ")
_FACE_TABLE = bytes.maketrans(b"/f", b"  ")
_KEEP_SPACES = bytes(c for c in range(256) if c not in b" \n")          # delete all else
_KEEP_SEPS_F = bytes(c for c in range(256) if c not in b"f /\n")


# ----------------------------------------------------------------------------- reading

def read_obj_bytes(path: str | Path) -> bytes:
    """The raw bytes of an OBJ file, or an AssetError saying why they can't be read."""
    p = Path(path)
    try:
        st = p.stat()
    except FileNotFoundError:
        raise AssetError.at(p, "file not found") from None
    except OSError as e:
        raise AssetError.at(p, f"cannot read file: {e.strerror or e}") from None
    if _stat.S_ISDIR(st.st_mode):
        raise AssetError.at(p, "is a directory, not an OBJ file")
    if st.st_size > MAX_OBJ_BYTES:
        raise AssetError.at(p, f"file is {st.st_size} bytes; OBJ files over "
                               f"{MAX_OBJ_BYTES // 1024 ** 3} GiB are not loaded")
    try:
        return p.read_bytes()
    except OSError as e:
        raise AssetError.at(p, f"cannot read file: {e.strerror or e}") from None


def load_obj(path: str | Path, warnings: Warnings) -> MeshData:
    """Parse an OBJ file and its MTL files (no disk cache)."""
    p = Path(path)
    mesh, mtllibs = parse_obj_geometry(p, read_obj_bytes(p), warnings)
    return attach_materials(p, mesh, mtllibs, warnings)


# ----------------------------------------------------------------------------- mtllib

def scan_mtllibs(data: bytes) -> list[tuple[int, str]]:
    """``(line, text after 'mtllib')`` for every ``mtllib`` record, found without a full parse.

    The text is kept raw (escaped spaces, several names) for :func:`mtl.resolve_mtllib`.
    """
    out: list[tuple[int, str]] = []
    pos = _find_mtllib(data, 0)
    line, counted = 1, 0
    while pos >= 0:
        ls = data.rfind(b"\n", 0, pos) + 1
        if not data[ls:pos].strip(b" \t") and data[pos + 6:pos + 7] in (b" ", b"\t"):
            le = data.find(b"\n", pos)
            le = len(data) if le < 0 else le
            line += data.count(b"\n", counted, ls)
            counted = ls
            rest = data[pos + 6:le]
            hash_ = rest.find(b" #")
            rest = (rest[:hash_] if hash_ >= 0 else rest).strip(b" \t\r")
            out.append((line, _decode(rest)))
        pos = _find_mtllib(data, pos + 6)
    return out


def _find_mtllib(data: bytes, start: int) -> int:
    # memchr for the rare 'm', then compare: ~8x faster than data.find(b"mtllib")
    pos = data.find(b"m", start)
    while pos >= 0 and not data.startswith(b"mtllib", pos):
        pos = data.find(b"m", pos + 1)
    return pos


def attach_materials(path: str | Path, mesh: MeshData, mtllibs: list[tuple[int, str]],
                     warnings: Warnings) -> MeshData:
    """Load the MTL files named by ``mtllibs`` and give ``mesh`` its material table.

    Missing MTL files and textures are warnings; a material used by ``usemtl`` but defined
    nowhere gets a default material (grey) and a warning, so every group's name resolves.
    """
    from .mtl import load_mtl, resolve_mtllib
    p = Path(path)
    materials: dict[str, MtlMaterial] = {}
    missing_mtl = False
    deps: list[str] = []
    for line, rest in mtllibs:
        for name, found in resolve_mtllib(p.parent, rest):
            deps.append(str(found if found is not None else p.parent / name.replace("\\", "/")))
            if found is None:
                missing_mtl = True
                warnings.warn(p, f"material library '{name}' not found; "
                                 "using default materials", line)
                continue
            for mname, mat in load_mtl(found, warnings).items():
                materials.setdefault(mname, mat)
    undefined = [g.material for g in mesh.groups
                 if g.material is not None and g.material not in materials]
    if undefined and not missing_mtl:
        where = ("in " + ", ".join(sorted({r for _, r in mtllibs}))) if mtllibs \
            else "(the file names no mtllib)"
        names = ", ".join(f"'{n}'" for n in undefined)
        warnings.warn(p, f"material{'s' if len(undefined) > 1 else ''} {names} not defined "
                         f"{where}; using a default material")
    for name in undefined:
        materials[name] = MtlMaterial(name=name)
    return replace(mesh, materials=materials, dependencies=tuple(deps))


# ----------------------------------------------------------------------------- text prep

def _decode(b: bytes) -> str:
    try:
        return b.decode("utf-8")
    except UnicodeDecodeError:
        return b.decode("latin-1")


class _Irregular(Exception):
    """Raised by the fast paths when whitespace is irregular: normalise the text and retry."""


@dataclass
class _Text:
    path: Path
    data: bytes                      # LF line ends, ends with a newline
    line_map: np.ndarray | None      # logical line index -> physical line (1-based)
    normalised: bool = False         # single spaces, no leading/trailing blanks or comments

    def lineno(self, i: int) -> int:
        return int(self.line_map[i]) if self.line_map is not None else int(i) + 1

    def error(self, i: int, msg: str) -> AssetError:
        return AssetError.at(self.path, msg, line=self.lineno(i))

    def normalise(self) -> "_Text":
        d = self.data
        if b" #" in d:                                   # comments after a record
            d = _INLINE_COMMENT_RE.sub(b"", d)
        return _Text(self.path, _normalise_spaces(d), self.line_map, True)


def _prepare(path: Path, raw: bytes) -> _Text:
    if not raw or raw.isspace():
        raise AssetError.at(path, "empty file: no triangles", line=1)
    nul = raw.find(b"\0")
    if nul >= 0:
        raise AssetError.at(path, "binary data (NUL byte): not a text OBJ file",
                            line=raw.count(b"\n", 0, nul) + 1)
    if not raw.isascii():
        try:
            raw.decode("utf-8")
        except UnicodeDecodeError as e:
            ctrl = re.search(rb"[\x01-\x08\x0e-\x1f\x7f]", raw)
            high = len(raw) - len(raw.translate(None, bytes(range(0x80, 0x100))))
            if ctrl is not None or high > 0.3 * len(raw):
                at = ctrl.start() if ctrl is not None else e.start
                raise AssetError.at(path, "binary data: not a text OBJ file",
                                    line=raw.count(b"\n", 0, at) + 1) from None
            # else: latin-1 text; names are decoded with a latin-1 fallback
    d = raw
    if b"\r" in d:
        d = d.replace(b"\r\n", b"\n").replace(b"\r", b"\n")
    if b"\t" in d or b"\x0b" in d or b"\x0c" in d:
        d = d.translate(_WS_TABLE)
    line_map = None
    if b"\\" in d and _CONT_RE.search(d):
        d, line_map = _join_continuations(d)
    if not d.endswith(b"\n"):
        d += b"\n"
    t = _Text(path, d, line_map)
    if d.startswith(b" ") or d.endswith(b" \n"):
        t = t.normalise()
    return t


def _join_continuations(d: bytes) -> tuple[bytes, np.ndarray]:
    lines = d.split(b"\n")
    out: list[bytes] = []
    phys: list[int] = []
    i = 0
    while i < len(lines):
        start = i
        cur = lines[i]
        while cur.rstrip(b" ").endswith(b"\\") and i + 1 < len(lines):
            i += 1
            cur = cur.rstrip(b" ")[:-1] + b" " + lines[i]
        out.append(cur)
        phys.append(start + 1)
        i += 1
    return b"\n".join(out), np.asarray(phys, np.int64)


def _normalise_spaces(d: bytes) -> bytes:
    """Collapse runs of spaces, drop leading and trailing spaces on every line (vectorised)."""
    buf = np.frombuffer(d, np.uint8)
    sp = buf == 32
    nxt = np.empty_like(sp)
    nxt[:-1] = sp[1:] | (buf[1:] == 10)
    nxt[-1] = True
    b2 = buf[~(sp & nxt)]
    prev_nl = np.empty(len(b2), bool)
    prev_nl[0] = True
    prev_nl[1:] = b2[:-1] == 10
    return b2[~((b2 == 32) & prev_nl)].tobytes()


# ----------------------------------------------------------------------------- line table

@dataclass
class _Lines:
    starts: np.ndarray    # byte offset of each line
    ends: np.ndarray      # offset of its newline
    kind: np.ndarray      # _K_* per line


def _line_table(t: _Text) -> _Lines:
    buf = np.frombuffer(t.data, np.uint8)
    ends = _find_byte(buf, 10)
    starts = np.empty(len(ends), np.int64)
    starts[0] = 0
    starts[1:] = ends[:-1] + 1
    last = len(buf) - 1
    c0 = buf[starts]
    if not t.normalised and (c0 == 32).any():
        raise _Irregular
    c1 = buf[np.minimum(starts + 1, last)]
    c2 = buf[np.minimum(starts + 2, last)]
    kind = np.full(len(starts), _K_OTHER, np.uint8)
    kind[c0 == 10] = _K_EMPTY
    kind[c0 == 35] = _K_COMMENT
    isv = c0 == 118
    kind[isv & (c1 == 32)] = _K_V
    c2sp = c2 == 32
    kind[isv & (c1 == 116) & c2sp] = _K_VT
    kind[isv & (c1 == 110) & c2sp] = _K_VN
    kind[(c0 == 102) & (c1 == 32)] = _K_F
    return _Lines(starts, ends, kind)


def _find_byte(buf: np.ndarray, byte: int, step: int = 1 << 18) -> np.ndarray:
    """Positions of ``byte`` in ``buf``, in cache-sized chunks (about 2x faster than one
    pass over a 100 MB buffer, which would write and re-read a 100 MB mask)."""
    if len(buf) <= step:
        return np.flatnonzero(buf == byte)
    parts = [np.flatnonzero(buf[a:a + step] == byte) + a for a in range(0, len(buf), step)]
    return np.concatenate(parts)


def _gather(d: bytes, lines: _Lines, idx: np.ndarray) -> bytes:
    """The bytes of lines ``idx`` (sorted), newlines included, joined run by run."""
    if len(idx) == 0:
        return b""
    brk = np.flatnonzero(np.diff(idx) != 1)
    first = idx[np.r_[0, brk + 1]]
    last = idx[np.r_[brk, len(idx) - 1]]
    s = lines.starts[first]
    e = lines.ends[last] + 1
    if len(s) == 1:
        return d[int(s[0]):int(e[0])]
    mv = memoryview(d)
    return b"".join([mv[a:b] for a, b in zip(s.tolist(), e.tolist())])


def _line_bytes(t: _Text, lines: _Lines, i: int) -> bytes:
    return t.data[int(lines.starts[i]):int(lines.ends[i])]


def _spaces_per_line(skeleton: bytes, m: int) -> np.ndarray:
    """Spaces on each of ``m`` lines, from text with everything but spaces (and slashes)
    and newlines deleted. One bytes comparison when every line looks alike."""
    first = skeleton[:skeleton.find(b"\n") + 1]
    if first and skeleton == first * m:
        return np.full(m, first.count(b" "), np.int64)
    arr = np.frombuffer(skeleton, np.uint8)
    nl = np.flatnonzero(arr == 10)
    if b"/" not in skeleton:
        return np.diff(nl, prepend=-1) - 1
    sp = np.flatnonzero(arr == 32)
    return np.diff(np.searchsorted(sp, nl), prepend=0)


def _first_error(errors: list[tuple[int, str]]) -> tuple[int, str] | None:
    return min(errors, key=lambda e: e[0]) if errors else None


# ----------------------------------------------------------------------------- numbers

def _parse_numeric_records(t: _Text, lines: _Lines, kind: int, allowed: tuple[int, ...],
                           prefix: bytes, errors: list[tuple[int, str]]
                           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Numbers of every ``kind`` line: (flat float64 values, per-line counts, line indices).

    Appends at most one ``(line_index, message)`` to ``errors`` (the first bad line).
    """
    idx = np.flatnonzero(lines.kind == kind)
    if len(idx) == 0:
        return np.zeros(0), np.zeros(0, np.int64), idx
    text = _gather(t.data, lines, idx)
    counts = _spaces_per_line(text.translate(None, _KEEP_SPACES), len(idx))
    vals = None
    # the keyword's letters appear once per line and nowhere else (so deleting them is safe)
    if all(text.count(c) == len(idx) for c in (prefix[i:i + 1] for i in range(len(prefix)))):
        total = int(counts.sum())
        vals = _fixed_point(text, prefix, total)
        if vals is None:
            try:
                vals = np.fromstring(text.replace(prefix, b" " * len(prefix)), sep=" ")
            except ValueError:
                vals = None
        if vals is not None and len(vals) != total:
            vals = None
    if vals is None:
        if not t.normalised:
            raise _Irregular          # maybe just extra spaces or a trailing comment
        vals = _slow_numbers(t, lines, idx, kind, errors)   # find the bad line
        if vals is None:
            return np.zeros(0), counts, idx
    bad_count = ~np.isin(counts, allowed)
    finite = np.isfinite(vals)
    first_bad = None
    if bad_count.any():
        first_bad = int(np.argmax(bad_count))
    if not finite.all():
        line_of = np.repeat(np.arange(len(idx)), counts)
        nf = int(line_of[np.argmax(~finite)])
        first_bad = nf if first_bad is None else min(first_bad, nf)
    if first_bad is not None:
        i = int(idx[first_bad])
        toks = _line_bytes(t, lines, i).split()[1:]
        if bad_count[first_bad]:
            want = (", ".join(map(str, allowed[:-1])) + f" or {allowed[-1]}"
                    if len(allowed) > 1 else str(allowed[0]))
            errors.append((i, f"{_KIND_NAME[kind]} record has {len(toks)} numbers; "
                              f"expected {want}"))
        else:
            tok = next(x for x in toks if not np.isfinite(float(x)))
            errors.append((i, f"{_KIND_NAME[kind]} value '{_decode(tok)}' "
                              "is not a finite number"))
    return vals, counts, idx


def _fixed_point(text: bytes, prefix: bytes, total: int) -> np.ndarray | None:
    """Numbers that all have the same count D of decimals (``-0.123456``), parsed as
    integers and divided by 10**D: four times faster than float parsing, and bit-identical
    (an integer below 2**53 divided by an exact power of ten rounds exactly as strtod does).

    Returns None whenever the text isn't of that shape, for the general parser to take.
    """
    arr = np.frombuffer(text, np.uint8)
    dots = np.flatnonzero(arr == 46)
    if len(dots) != total or total == 0:
        return None
    end = int(dots[0]) + 1
    while end < len(arr) and arr[end] not in (32, 10):
        end += 1
    d = end - int(dots[0]) - 1
    if not 0 < d <= 15 or int(dots[-1]) + d + 1 >= len(arr):
        return None
    after = arr[dots + d + 1]
    if not ((after == 32) | (after == 10)).all():
        return None
    try:
        ints = np.fromstring(text.translate(None, b"." + prefix), dtype=np.int64, sep=" ")
    except ValueError:
        return None
    if len(ints) != total or (len(ints) and int(np.abs(ints).max()) >= 2 ** 53):
        return None
    return ints / float(10 ** d)


def _slow_numbers(t: _Text, lines: _Lines, idx: np.ndarray, kind: int,
                  errors: list[tuple[int, str]]) -> np.ndarray | None:
    out: list[float] = []
    for i in idx.tolist():
        toks = _line_bytes(t, lines, i).split()[1:]
        for tok in toks:
            if not _NUM_RE.match(tok):
                errors.append((i, f"{_KIND_NAME[kind]} value '{_decode(tok)[:40]}' "
                                  "is not a number"))
                return None
            x = float(tok)
            if not np.isfinite(x):
                errors.append((i, f"{_KIND_NAME[kind]} value '{_decode(tok)[:40]}' "
                                  "is not a finite number"))
                return None
            out.append(x)
    return np.asarray(out, np.float64)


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
            k = int(np.argmax(few))
            errors.append((int(idx[k]), f"face has {int(n[k])} "
                                        f"{'vertex' if n[k] == 1 else 'vertices'}; "
                                        "a face needs at least 3"))
        huge = n > MAX_FACE_CORNERS
        if huge.any():
            k = int(np.argmax(huge))
            errors.append((int(idx[k]), f"face has {int(n[k])} vertices; at most "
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
        if len(uk) == 1:
            sel = slice(None)
            block = vals.reshape(len(n), nn_, comps)
        else:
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


# ----------------------------------------------------------------------------- other lines

@dataclass
class _State:
    mat_lines: list[int]
    mat_names: list[str]
    mtllibs: list[tuple[int, str]]
    s_lines: list[int]
    s_values: list[int]
    any_s: bool


def _parse_other(t: _Text, lines: _Lines, warnings: Warnings,
                 errors: list[tuple[int, str]]) -> _State:
    st = _State([], [], [], [], [], False)
    idx = np.flatnonzero(lines.kind == _K_OTHER)
    data_lines = np.flatnonzero((lines.kind != _K_EMPTY) & (lines.kind != _K_COMMENT))
    first_data = int(data_lines[0]) if len(data_lines) else -1
    lp_first, lp_count, freeform_first = -1, 0, -1
    unknown: dict[str, int] = {}
    for i in idx.tolist():
        raw = _line_bytes(t, lines, i)
        hash_ = raw.find(b" #")
        if hash_ >= 0:
            raw = raw[:hash_]
        kw, _, rest = raw.strip().partition(b" ")
        rest = rest.strip()
        key = _decode(kw)
        if kw == b"usemtl":
            st.mat_lines.append(i)
            st.mat_names.append(" ".join(_decode(rest).split()))
        elif kw == b"mtllib":
            st.mtllibs.append((t.lineno(i), _decode(rest)))
        elif kw == b"s":
            st.any_s = True
            v = rest.lower()
            if v in (b"off", b"0", b""):
                val = 0
            elif _INT_RE.match(v):
                val = max(int(v), 0)
            else:
                val = 1
            st.s_lines.append(i)
            st.s_values.append(val)
        elif key in _IGNORED:
            continue
        elif kw in (b"l", b"p"):
            lp_count += 1
            if lp_first < 0:
                lp_first = i
        elif key in _FREEFORM:
            if freeform_first < 0:
                freeform_first = i
        elif kw in (b"v", b"vt", b"vn", b"f"):
            what = {b"v": "vertex", b"vt": "texture coordinate", b"vn": "normal",
                    b"f": "face"}[kw]
            errors.append((i, f"truncated {what} record '{_decode(raw)[:40]}'"))
        elif i == first_data:
            errors.append((i, f"not an OBJ file: '{_decode(raw)[:40]}' is not an OBJ record"))
        else:
            unknown.setdefault(key[:24], i)
    if lp_count:
        warnings.warn(t.path, f"skipped {lp_count} line/point (l, p) "
                              f"record{'s' if lp_count > 1 else ''}: only faces are drawn",
                      t.lineno(lp_first))
    if freeform_first >= 0:
        warnings.warn(t.path, "free-form curves and surfaces are not supported; skipped",
                      t.lineno(freeform_first))
    for key, i in unknown.items():
        warnings.warn(t.path, f"unknown OBJ record '{key}' ignored", t.lineno(i))
    return st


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
    vvals, vcnt, vidx = _parse_numeric_records(t, lines, _K_V, (3, 4, 6, 7), b"v", errors)
    tvals, tcnt, tidx = _parse_numeric_records(t, lines, _K_VT, (1, 2, 3), b"vt", errors)
    nvals, ncnt, nidx = _parse_numeric_records(t, lines, _K_VN, (3,), b"vn", errors)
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
        uniq_name_of = {}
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

    if functional(t):
        if functional(slot):
            vid, k = _dense(v)
            first = np.empty(k, np.int64)
            first[vid] = np.arange(C)
            return vid, first
    # general path: combine the triple into one int64 key (in two steps if it would overflow)
    k1 = v.astype(np.int64) * (nt + 1) + (t + 1)
    if (nv + 1) * (nt + 1) * (ns + 1) < 2 ** 62:
        key = k1 * (ns + 1) + slot
    else:
        r1, n1 = _dense(k1)
        key = r1 * (ns + 1) + slot
    u, first, inv = np.unique(key, return_index=True, return_inverse=True)
    return inv.reshape(-1), first
