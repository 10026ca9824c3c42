"""Compressed glTF geometry: KHR_draco_mesh_compression (through ``DracoPy``) and
EXT_meshopt_compression (through the ``meshopt`` package: ``meshopt.decode_gltf_buffer``,
shaped like meshoptimizer's JavaScript decoder).

Both decoders are optional and imported lazily, on the first compressed primitive or
bufferView: without them, an asset that needs them fails with an AssetError that names the
extension and the package to install (``pip install 'ggl[compression]'``). Anything a decoder
raises on hostile bytes becomes an AssetError at the extension's JSON path.

:func:`decode_draco` gives the decoded points' attributes by Draco unique id (each with its
Draco data type, so normalized integers can be scaled) and the triangle indices;
:func:`decode_meshopt` gives a bufferView's decompressed bytes (``count * byteStride``).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from .reader import Src

DRACO = "KHR_draco_mesh_compression"
MESHOPT = "EXT_meshopt_compression"
INSTALL_HINT = "pip install 'ggl[compression]'"

#: Draco's DataType enum -> (numpy dtype, divisor when normalized; None: cannot be normalized)
DRACO_TYPES: dict[int, tuple[str, float | None]] = {
    1: ("i1", 127.0), 2: ("u1", 255.0), 3: ("i2", 32767.0), 4: ("u2", 65535.0),
    5: ("i4", None), 6: ("u4", None), 7: ("i8", None), 8: ("u8", None),
    9: ("f4", None), 10: ("f8", None), 11: ("u1", None),
}


def _import(names: tuple[str, ...]) -> ModuleType | None:
    for name in names:
        try:
            return importlib.import_module(name)
        except ImportError:
            continue
    return None


def have_draco() -> bool:
    return _import(("DracoPy",)) is not None


def have_meshopt() -> bool:
    return _import(("meshopt",)) is not None


# ----------------------------------------------------------------------------- Draco

@dataclass(frozen=True)
class DracoAttribute:
    data: np.ndarray            # (N, k) as DracoPy gives it
    data_type: int              # Draco DataType (see DRACO_TYPES)


@dataclass(frozen=True)
class DracoData:
    points: int
    faces: np.ndarray | None                    # (3F,) uint32, None for a point cloud
    attributes: dict[int, DracoAttribute]       # unique id -> attribute


def decode_draco(src: Src, data: bytes | memoryview, path: str) -> DracoData:
    mod = _import(("DracoPy",))
    if mod is None:
        raise src.error(path, f"{DRACO} needs the DracoPy package, which is not installed: {INSTALL_HINT} "
                              f"(or pip install DracoPy)")
    try:
        m: Any = mod.decode(bytes(data))
        attrs: dict[int, DracoAttribute] = {}
        npoints = -1
        for a in m.attributes:
            arr = np.asarray(a["data"])
            if arr.ndim == 1:
                arr = arr.reshape(-1, 1)
            attrs[int(a["unique_id"])] = DracoAttribute(arr, int(a["data_type"]))
            npoints = max(npoints, arr.shape[0])
        faces = getattr(m, "faces", None)
        flat = None if faces is None else np.asarray(faces).astype(np.uint32, copy=False).reshape(-1)
        if npoints < 0:
            npoints = int(np.asarray(m.points).reshape(-1, 3).shape[0])
    except Exception as e:          # DracoPy raises FileTypeException, ValueError, ... on bad bytes
        raise src.error(path, f"Draco data cannot be decoded: {type(e).__name__}: {str(e)[:200]}") from None
    return DracoData(npoints, flat, attrs)


def draco_to(src: Src, attr: DracoAttribute, normalized: bool, out: str, path: str) -> np.ndarray:
    """A Draco attribute converted for its accessor: float32 (normalized integers scaled as
    glTF does), uint16 (joints) or uint32."""
    dt, divisor = DRACO_TYPES.get(attr.data_type, ("", None))
    if not dt:
        raise src.error(path, f"Draco attribute has an unknown data type {attr.data_type}")
    a = attr.data
    if out == "float32":
        if dt in ("f4", "f8"):
            return np.ascontiguousarray(a, dtype=np.float32)
        f = a.astype(np.float32)
        if normalized:
            if divisor is None:
                raise src.error(path, f"Draco attribute of data type {attr.data_type} cannot be normalized")
            f /= np.float32(divisor)
            if dt in ("i1", "i2"):
                np.maximum(f, np.float32(-1.0), out=f)
        return f
    if dt in ("f4", "f8"):
        raise src.error(path, "Draco attribute is floating point where integers are needed")
    target = np.dtype(np.uint16 if out == "uint16" else np.uint32)
    if a.size and (int(a.min()) < 0 or int(a.max()) > np.iinfo(target).max):
        raise src.error(path, f"Draco attribute values do not fit {target.name}")
    return np.ascontiguousarray(a, dtype=target)


# ----------------------------------------------------------------------------- meshopt

def decode_meshopt(src: Src, data: bytes | memoryview, count: int, stride: int, mode: str, filt: str,
                   path: str) -> memoryview:
    """An EXT_meshopt_compression bufferView's bytes: ``count * stride`` of them."""
    mod = _import(("meshopt",))
    if mod is None:
        raise src.error(path, f"{MESHOPT} needs the meshopt package, which is not installed: {INSTALL_HINT} "
                              f"(or pip install meshopt)")
    try:
        out = mod.decode_gltf_buffer(bytes(data), count, stride, mode, None if filt == "NONE" else filt)
        arr = np.ascontiguousarray(out).view(np.uint8).reshape(-1)
    except Exception as e:          # malformed streams raise ValueError (or the binding's own error)
        raise src.error(path, f"meshopt data cannot be decoded: {type(e).__name__}: {str(e)[:200]}") from None
    if arr.size != count * stride:
        raise src.error(path, f"meshopt decoder gave {arr.size} bytes, expected {count * stride}")
    return arr.data
