"""OBJ text: reading the file, decoding, text prep and the line table.

Owns :func:`read_obj_bytes` (the size limit and every "can't read it" error), refusing
empty and binary files, normalising line ends, tabs and ``\\`` continuations
(:class:`_Text` keeps the logical -> physical line map so errors name ``file:line``), and
the :class:`_Lines` table that classifies every line by its first bytes with numpy. The line
kinds (``_K_*``) and the byte-gathering helpers here are the vocabulary the record, face and
geometry modules share; :class:`_Irregular` is how their fast paths ask for normalised text.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import AssetError
from ..files import read_mesh_bytes

MAX_OBJ_BYTES = 4 * 1024 ** 3          # larger files are refused, not parsed

# line kinds
_K_OTHER, _K_EMPTY, _K_COMMENT, _K_V, _K_VT, _K_VN, _K_F = range(7)

_INT_RE = re.compile(rb"^[+-]?\d+$")
_CONT_RE = re.compile(rb"\\ *\n")
_INLINE_COMMENT_RE = re.compile(rb" #[^\n]*")
_WS_TABLE = bytes.maketrans(b"\t\x0b\x0c", b"   ")


# ----------------------------------------------------------------------------- reading

def read_obj_bytes(path: str | Path) -> bytes:
    """The raw bytes of an OBJ file, or an AssetError saying why they can't be read."""
    return read_mesh_bytes(path, "OBJ", MAX_OBJ_BYTES)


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

    def normalise(self) -> _Text:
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
