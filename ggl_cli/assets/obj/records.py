"""OBJ records other than faces: ``v``/``vt``/``vn`` numbers and the rare other lines.

Owns parsing every ``v``, ``vt`` and ``vn`` line of a kind at once (joined into one buffer,
parsed as fixed-point integers or with ``np.fromstring``, with a careful per-line parser only
to name the first bad line), and the Python loop over the few other lines: ``usemtl``,
``mtllib`` and ``s`` become the :class:`_State` the geometry step reads; ``l``/``p``,
free-form and unknown records are warned about; truncated records are errors.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ...errors import Warnings
from .text import (
    _INT_RE,
    _K_COMMENT,
    _K_EMPTY,
    _K_OTHER,
    _K_V,
    _K_VN,
    _K_VT,
    _decode,
    _gather,
    _Irregular,
    _line_bytes,
    _Lines,
    _spaces_per_line,
    _Text,
)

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
_KEEP_SPACES = bytes(c for c in range(256) if c not in b" \n")          # delete all else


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
