"""glTF accessors: bufferViews and accessors decoded into numpy arrays, without a Python loop
per element.

* :meth:`Accessors.view` checks a bufferView (its buffer, ``byteOffset + byteLength`` inside
  it, ``byteStride`` 4..252 in fours) and gives its bytes; an ``EXT_meshopt_compression``
  view is decompressed here (by :mod:`.compression`), or read from its fallback buffer when
  the decoder is not installed and the extension is not required.
* :meth:`Accessors.header` checks an accessor's JSON (componentType, type, count >= 1,
  normalized, byteOffset) without touching data; :meth:`Accessors.raw` decodes it into a
  ``(count, components)`` array of its storage dtype: one strided ``np.ndarray`` over the
  view's bytes (``byteStride``, the matrix column padding of MAT2/MAT3 with 1- and 2-byte
  components), copied once. Every size is checked, with Python integers, against the view
  before anything is allocated: a lying ``count`` is an error at ``accessors[i].count``,
  never a huge allocation. An accessor without a bufferView is zeros (its size charged to
  the :class:`~.reader.Budget` first); ``sparse`` substitutes values at strictly increasing
  indices ``< count``.
* :meth:`Accessors.get` checks an accessor against a :class:`Usage` (the types and
  componentType/normalized pairs the spec and KHR_mesh_quantization allow for, e.g.,
  POSITION) and converts it: normalized integers to float per the spec (``max(c / 127, -1)``
  for bytes, ``c / 255`` for unsigned bytes, ...), indices to uint32, joints to uint16, and
  optionally refuses NaN/inf (an error at ``accessors[i]``). Results are cached per accessor,
  so primitives that share an accessor share its array.

``min``/``max`` are never trusted.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import compression
from .reader import (
    Budget,
    Buffers,
    Src,
    as_index,
    as_obj,
    bool_field,
    enum_field,
    index_field,
    int_field,
    join,
    list_field,
    obj_field,
    str_field,
)

BYTE, UBYTE, SHORT, USHORT, UINT, FLOAT = 5120, 5121, 5122, 5123, 5125, 5126

COMPONENT_DTYPES: dict[int, np.dtype[Any]] = {
    BYTE: np.dtype("i1"), UBYTE: np.dtype("u1"), SHORT: np.dtype("<i2"),
    USHORT: np.dtype("<u2"), UINT: np.dtype("<u4"), FLOAT: np.dtype("<f4"),
}
COMPONENT_NAMES = {BYTE: "BYTE", UBYTE: "UNSIGNED_BYTE", SHORT: "SHORT", USHORT: "UNSIGNED_SHORT",
                   UINT: "UNSIGNED_INT", FLOAT: "FLOAT"}
TYPE_COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
MATRIX_ORDER = {"MAT2": 2, "MAT3": 3, "MAT4": 4}
#: normalized integer -> float: divide by this (signed results clamped to -1)
NORMALIZE_DIVISOR = {BYTE: 127.0, UBYTE: 255.0, SHORT: 32767.0, USHORT: 65535.0}

MESHOPT = "EXT_meshopt_compression"
MESHOPT_MODES = ("ATTRIBUTES", "TRIANGLES", "INDICES")
MESHOPT_FILTERS = ("NONE", "OCTAHEDRAL", "QUATERNION", "EXPONENTIAL", "COLOR")


@dataclass(frozen=True)
class Header:
    """An accessor's checked JSON."""

    index: int
    component_type: int
    type: str
    ncomp: int
    count: int
    normalized: bool
    buffer_view: int | None
    byte_offset: int
    sparse: dict[str, Any] | None

    def describe(self) -> str:
        n = " normalized" if self.normalized else ""
        return f"{self.type} {COMPONENT_NAMES[self.component_type]}{n}"


@dataclass(frozen=True)
class View:
    data: memoryview            # exactly the view's byteLength bytes
    stride: int | None          # byteStride, None: tightly packed
    offset: int                 # the view's byteOffset in its buffer (0 when decompressed), for alignment


# (componentType, normalized) pairs
F = frozenset({(FLOAT, False)})
_INTS = (BYTE, UBYTE, SHORT, USHORT)
NORM_SIGNED = frozenset({(BYTE, True), (SHORT, True)})
NORM_UNSIGNED = frozenset({(UBYTE, True), (USHORT, True)})
ANY_SMALL_INT = frozenset((c, n) for c in _INTS for n in (False, True))


@dataclass(frozen=True)
class Usage:
    """What a use of an accessor allows and how it is converted."""

    name: str                                   # for messages: "POSITION", "indices"
    types: tuple[str, ...]
    formats: frozenset[tuple[int, bool]]
    out: str = "float32"                        # float32 | uint32 | uint16
    finite: bool = False                        # refuse NaN / inf


POSITION = Usage("POSITION", ("VEC3",), F | ANY_SMALL_INT, finite=True)
NORMAL = Usage("NORMAL", ("VEC3",), F | NORM_SIGNED)
TANGENT = Usage("TANGENT", ("VEC4",), F | NORM_SIGNED)
TEXCOORD = Usage("TEXCOORD", ("VEC2",), F | ANY_SMALL_INT)
COLOR = Usage("COLOR_0", ("VEC3", "VEC4"), F | NORM_UNSIGNED)
JOINTS = Usage("JOINTS", ("VEC4",), frozenset({(UBYTE, False), (USHORT, False)}), out="uint16")
WEIGHTS = Usage("WEIGHTS", ("VEC4",), F | NORM_UNSIGNED)
INDICES = Usage("indices", ("SCALAR",), frozenset({(UBYTE, False), (USHORT, False), (UINT, False)}), out="uint32")
SIGNED_INTS = frozenset((c, n) for c in (BYTE, SHORT) for n in (False, True))
TARGET_POSITION = Usage("target POSITION", ("VEC3",), F | SIGNED_INTS, finite=True)
TARGET_NORMAL = Usage("target NORMAL", ("VEC3",), F | NORM_SIGNED)
TARGET_TANGENT = Usage("target TANGENT", ("VEC3",), F | NORM_SIGNED)
INSTANCE_TRANSLATION = Usage("TRANSLATION", ("VEC3",), F | ANY_SMALL_INT, finite=True)
INSTANCE_ROTATION = Usage("ROTATION", ("VEC4",), F | NORM_SIGNED, finite=True)
INSTANCE_SCALE = Usage("SCALE", ("VEC3",), F | ANY_SMALL_INT, finite=True)
INVERSE_BIND = Usage("inverseBindMatrices", ("MAT4",), F, finite=True)
ANIM_INPUT = Usage("animation input", ("SCALAR",), F, finite=True)
ANIM_TRS = Usage("animation output", ("VEC3",), F | ANY_SMALL_INT, finite=True)
ANIM_ROTATION = Usage("rotation output", ("VEC4",), F | NORM_SIGNED | NORM_UNSIGNED, finite=True)
ANIM_WEIGHTS = Usage("weights output", ("SCALAR",), F | NORM_SIGNED | NORM_UNSIGNED, finite=True)


def element_layout(ctype: int, type_: str) -> tuple[int, int, int]:
    """(element size in bytes, column stride, component size): matrix columns are padded to 4 bytes."""
    size = COMPONENT_DTYPES[ctype].itemsize
    n = MATRIX_ORDER.get(type_)
    if n is None:
        return TYPE_COMPONENTS[type_] * size, 0, size
    col = (n * size + 3) // 4 * 4
    return n * col, col, size


def to_float32(raw: np.ndarray, ctype: int, normalized: bool) -> np.ndarray:
    """Storage values as float32: normalized integers per the glTF spec's formulas."""
    if ctype == FLOAT:
        return raw.astype(np.float32, copy=False)
    f = raw.astype(np.float32)
    if normalized:
        f /= np.float32(NORMALIZE_DIVISOR[ctype])
        if ctype in (BYTE, SHORT):
            np.maximum(f, np.float32(-1.0), out=f)
    return f


class Accessors:
    """Decoding of the document's accessors and bufferViews, each checked and cached."""

    def __init__(self, src: Src, doc: dict[str, Any], buffers: Buffers, budget: Budget,
                 required: frozenset[str], warn: Callable[[str], None]):
        self.src = src
        self.items = list_field(src, doc, "accessors", "")
        self.views = list_field(src, doc, "bufferViews", "")
        self.buffers = buffers
        self.budget = budget
        self.required = required
        self.warn = warn
        self._headers: dict[int, Header] = {}
        self._views: dict[int, View] = {}
        self._raw: dict[int, np.ndarray] = {}
        self._conv: dict[tuple[int, str], np.ndarray] = {}
        self._finite: set[int] = set()

    def __len__(self) -> int:
        return len(self.items)

    # ------------------------------------------------------------------ references

    def index(self, v: Any, path: str) -> int:
        return as_index(self.src, v, path, len(self.items), "accessors")

    def view_index(self, v: Any, path: str) -> int:
        return as_index(self.src, v, path, len(self.views), "bufferViews")

    # ------------------------------------------------------------------ bufferViews

    def view(self, j: int) -> View:
        """bufferViews[j]'s bytes (``j`` already checked as an index)."""
        cached = self._views.get(j)
        if cached is not None:
            return cached
        src = self.src
        path = f"bufferViews[{j}]"
        bv = as_obj(src, self.views[j], path)
        b = index_field(src, bv, "buffer", path, len(self.buffers), "buffers", required=True)
        assert b is not None
        off = int_field(src, bv, "byteOffset", path, 0, lo=0)
        length = int_field(src, bv, "byteLength", path, lo=1)
        stride = int_field(src, bv, "byteStride", path, None, lo=4, hi=252)
        if stride is not None and stride % 4:
            raise src.error(join(path, "byteStride"), f"byteStride {stride} is not a multiple of 4")
        if off + length > self.buffers.lengths[b]:
            raise src.error(join(path, "byteLength"), f"byteOffset {off} + byteLength {length} runs past the end of "
                                                      f"buffers[{b}] ({self.buffers.lengths[b]} bytes)")
        ext = obj_field(src, bv, "extensions", path) or {}
        if MESHOPT in ext:
            data = self._meshopt(j, path, ext[MESHOPT], length, stride, self.buffers.data[b] is not None)
            if data is not None:
                v = View(data, stride, 0)
                self._views[j] = v
                return v
        buf = self.buffers.data[b]
        if buf is None:
            raise src.error(join(path, "buffer"), f"buffers[{b}] is an {MESHOPT} fallback buffer with no data; "
                                                  f"only compressed bufferViews may use it")
        v = View(buf[off:off + length], stride, off)
        self._views[j] = v
        return v

    def _meshopt(self, j: int, path: str, ext: Any, length: int, stride: int | None,
                 has_fallback: bool) -> memoryview | None:
        src = self.src
        p = join(path, f"extensions.{MESHOPT}")
        mo = as_obj(src, ext, p)
        cb = index_field(src, mo, "buffer", p, len(self.buffers), "buffers", required=True)
        assert cb is not None
        coff = int_field(src, mo, "byteOffset", p, 0, lo=0)
        clen = int_field(src, mo, "byteLength", p, lo=1)
        cstride = int_field(src, mo, "byteStride", p, lo=1, hi=256)
        count = int_field(src, mo, "count", p, lo=1)
        if "mode" not in mo:
            raise src.error(p, "mode is required")
        mode = enum_field(src, mo, "mode", p, MESHOPT_MODES, None)
        filt = enum_field(src, mo, "filter", p, MESHOPT_FILTERS, "NONE")
        if stride is not None and stride != cstride:
            raise src.error(join(p, "byteStride"), f"byteStride {cstride} differs from the bufferView's {stride}")
        if cstride * count != length:
            raise src.error(join(p, "count"), f"count {count} x byteStride {cstride} is not the bufferView's "
                                              f"byteLength {length}")
        if mode == "ATTRIBUTES" and cstride % 4:
            raise src.error(join(p, "byteStride"), "ATTRIBUTES mode needs a byteStride in fours")
        if mode != "ATTRIBUTES":
            if cstride not in (2, 4):
                raise src.error(join(p, "byteStride"), f"{mode} mode needs a byteStride of 2 or 4")
            if filt != "NONE":
                raise src.error(join(p, "filter"), f"{mode} mode allows no filter")
            if mode == "TRIANGLES" and count % 3:
                raise src.error(join(p, "count"), "TRIANGLES mode needs a count in threes")
        if filt in ("OCTAHEDRAL", "COLOR") and cstride not in (4, 8):
            raise src.error(join(p, "byteStride"), f"the {filt} filter needs a byteStride of 4 or 8")
        if filt == "QUATERNION" and cstride != 8:
            raise src.error(join(p, "byteStride"), "the QUATERNION filter needs a byteStride of 8")
        if coff + clen > self.buffers.lengths[cb]:
            raise src.error(join(p, "byteLength"), f"byteOffset {coff} + byteLength {clen} runs past the end of "
                                                   f"buffers[{cb}] ({self.buffers.lengths[cb]} bytes)")
        cdata = self.buffers.data[cb]
        if cdata is None:
            raise src.error(join(p, "buffer"), f"buffers[{cb}] is a fallback buffer with no data")
        if not compression.have_meshopt() and has_fallback and MESHOPT not in self.required:
            self.warn(f"{MESHOPT}: the meshopt package is not installed; bufferViews[{j}] uses its "
                      f"uncompressed fallback ({compression.INSTALL_HINT})")
            return None
        self.budget.charge_decoded(length, p)
        return compression.decode_meshopt(src, cdata[coff:coff + clen], count, cstride, mode, filt, p)

    # ------------------------------------------------------------------ accessors

    def header(self, i: int) -> Header:
        """accessors[i]'s checked JSON (``i`` already checked as an index)."""
        h = self._headers.get(i)
        if h is not None:
            return h
        src = self.src
        path = f"accessors[{i}]"
        a = as_obj(src, self.items[i], path)
        if "componentType" not in a:
            raise src.error(path, "componentType is required")
        ctype = enum_field(src, a, "componentType", path, tuple(COMPONENT_DTYPES), None)
        if "type" not in a:
            raise src.error(path, "type is required")
        type_ = enum_field(src, a, "type", path, tuple(TYPE_COMPONENTS), None)
        count = int_field(src, a, "count", path, lo=1)
        normalized = bool_field(src, a, "normalized", path, False)
        if normalized and ctype in (FLOAT, UINT):
            raise src.error(join(path, "normalized"), f"{COMPONENT_NAMES[ctype]} components cannot be normalized")
        bv = a.get("bufferView")
        bvi = None if bv is None else self.view_index(bv, join(path, "bufferView"))
        offset = int_field(src, a, "byteOffset", path, 0, lo=0)
        sparse = obj_field(src, a, "sparse", path)
        h = Header(i, ctype, type_, TYPE_COMPONENTS[type_], count, normalized, bvi, offset, sparse)
        self._headers[i] = h
        return h

    def _strided(self, h: Header, view: View, offset: int, count: int, stride: int | None,
                 path: str) -> np.ndarray:
        """``count`` elements of ``h``'s layout at ``offset`` in ``view``, as a (count, ncomp) copy.
        Every bound is checked here before the array is built."""
        src = self.src
        elem, colstride, size = element_layout(h.component_type, h.type)
        step = elem if stride is None else stride
        if step < elem:
            raise src.error(path, f"byteStride {step} is smaller than the element ({h.describe()}: {elem} bytes)")
        if offset % size or (view.offset + offset) % size:
            raise src.error(join(path, "byteOffset"), f"byteOffset {offset} (bufferView at {view.offset}) is not a "
                                                      f"multiple of the component size {size}")
        n = len(view.data)
        if offset + elem > n:
            raise src.error(join(path, "byteOffset"), f"byteOffset {offset} is past the end of the bufferView "
                                                      f"({n} bytes, elements of {elem})")
        need = offset + step * (count - 1) + elem
        if need > n:
            raise src.error(join(path, "count"), f"count {count} x stride {step} needs {need:,} bytes but the "
                                                 f"bufferView has {n:,}")
        dt = COMPONENT_DTYPES[h.component_type]
        self.budget.charge_decoded(count * h.ncomp * size, path)
        order = MATRIX_ORDER.get(h.type)
        if order is None:
            a = np.ndarray((count, h.ncomp), dt, buffer=view.data, offset=offset, strides=(step, size))
            return np.array(a, copy=True)
        m = np.ndarray((count, order, order), dt, buffer=view.data, offset=offset, strides=(step, colstride, size))
        return np.array(m, copy=True).reshape(count, h.ncomp)

    def raw(self, i: int) -> np.ndarray:
        """accessors[i] as (count, ncomp) values of its storage dtype (sparse applied)."""
        cached = self._raw.get(i)
        if cached is not None:
            return cached
        h = self.header(i)
        path = f"accessors[{i}]"
        if h.buffer_view is None:
            size = COMPONENT_DTYPES[h.component_type].itemsize
            self.budget.charge_decoded(h.count * h.ncomp * size, join(path, "count"))
            arr = np.zeros((h.count, h.ncomp), COMPONENT_DTYPES[h.component_type])
        else:
            v = self.view(h.buffer_view)
            arr = self._strided(h, v, h.byte_offset, h.count, v.stride, path)
        if h.sparse is not None:
            self._apply_sparse(h, arr, join(path, "sparse"))
        self._raw[i] = arr
        return arr

    def _apply_sparse(self, h: Header, arr: np.ndarray, path: str) -> None:
        src = self.src
        sp = h.sparse
        assert sp is not None
        n = int_field(src, sp, "count", path, lo=1, hi=h.count)
        ip = join(path, "indices")
        ind = obj_field(src, sp, "indices", path, required=True)
        assert ind is not None
        ibv = index_field(src, ind, "bufferView", ip, len(self.views), "bufferViews", required=True)
        assert ibv is not None
        ioff = int_field(src, ind, "byteOffset", ip, 0, lo=0)
        if "componentType" not in ind:
            raise src.error(ip, "componentType is required")
        ict = enum_field(src, ind, "componentType", ip, (UBYTE, USHORT, UINT), None)
        iv = self.view(ibv)
        isize = COMPONENT_DTYPES[ict].itemsize
        if ioff % isize or (iv.offset + ioff) % isize:
            raise src.error(join(ip, "byteOffset"), f"byteOffset {ioff} is not a multiple of the component "
                                                    f"size {isize}")
        if ioff + n * isize > len(iv.data):
            raise src.error(join(path, "count"), f"{n} sparse indices at byteOffset {ioff} run past the end of "
                                                 f"bufferViews[{ibv}] ({len(iv.data)} bytes)")
        idx = np.frombuffer(iv.data, COMPONENT_DTYPES[ict], count=n, offset=ioff).astype(np.int64)
        if n > 1 and not bool((idx[1:] > idx[:-1]).all()):
            k = int(np.argmin(idx[1:] > idx[:-1])) + 1
            raise src.error(ip, f"sparse indices must strictly increase (index {k} is {int(idx[k])} after "
                                f"{int(idx[k - 1])})")
        if int(idx[-1]) >= h.count:
            raise src.error(ip, f"sparse index {int(idx[-1])} is out of range: the accessor has {h.count} elements")
        vp = join(path, "values")
        vals = obj_field(src, sp, "values", path, required=True)
        assert vals is not None
        vbv = index_field(src, vals, "bufferView", vp, len(self.views), "bufferViews", required=True)
        assert vbv is not None
        voff = int_field(src, vals, "byteOffset", vp, 0, lo=0)
        vv = self.view(vbv)
        values = self._strided(h, vv, voff, n, None, vp)
        arr[idx] = values

    # ------------------------------------------------------------------ uses

    def check(self, i: int, ref: str, usage: Usage) -> Header:
        """accessors[i]'s header, checked against ``usage`` (errors at ``ref``, the referring field)."""
        h = self.header(i)
        if h.type not in usage.types:
            raise self.src.error(ref, f"accessors[{i}] is {h.type}; {usage.name} must be {' or '.join(usage.types)}")
        if (h.component_type, h.normalized) not in usage.formats:
            raise self.src.error(ref, f"accessors[{i}] is {h.describe()}, which {usage.name} cannot be")
        return h

    def get(self, i: int, ref: str, usage: Usage) -> np.ndarray:
        """accessors[i] decoded and converted for ``usage``: (count, ncomp) of ``usage.out``."""
        h = self.check(i, ref, usage)
        key = (i, usage.out)
        out = self._conv.get(key)
        if out is None:
            out = self.convert(self.raw(i), h.component_type, h.normalized, usage.out, f"accessors[{i}]")
            self._conv[key] = out
        if usage.finite and i not in self._finite:
            if out.dtype.kind == "f" and not bool(np.isfinite(out).all()):
                raise self.src.error(f"accessors[{i}]", f"{usage.name} contains NaN or infinite values")
            self._finite.add(i)
        return out

    def convert(self, raw: np.ndarray, ctype: int, normalized: bool, out: str, path: str) -> np.ndarray:
        if out == "float32":
            if raw.dtype != np.float32:
                self.budget.charge_decoded(raw.size * 4, path)
            return to_float32(raw, ctype, normalized)
        dt = np.dtype(np.uint32 if out == "uint32" else np.uint16)
        if raw.dtype != dt:
            self.budget.charge_decoded(raw.size * dt.itemsize, path)
        return raw.astype(dt, copy=False)

    def count(self, i: int) -> int:
        return self.header(i).count

    def name_of(self, i: int) -> str | None:
        a = self.items[i]
        return str_field(self.src, a, "name", f"accessors[{i}]", None) if isinstance(a, dict) else None
