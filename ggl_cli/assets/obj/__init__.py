"""Wavefront OBJ loader: ``.obj`` bytes -> :class:`MeshData`, vectorised with numpy.

Owns reading and validating OBJ files (every error names ``file:line``), triangulating
polygons (fan for convex ones, ear clipping for concave ones), generating normals where the
file has none (per smoothing group), and merging unique ``(v, vt, vn, normal)`` corners into
vertices. MTL files are parsed by :mod:`..mtl`; :func:`attach_materials` joins the two.
Caching lives in :mod:`..diskcache`, dispatch by extension in :mod:`..registry`.

How it stays fast on million-face files: the file is read as bytes, lines are classified by
their first bytes with numpy, the ``v``/``vt``/``vn``/``f`` lines of each kind are joined into
one buffer and parsed with ``np.fromstring`` (faces in ~4 MB pieces), and faces are bucketed by
(corner format, corner count) so triangulation and index checks run per bucket, not per face.
Python loops only touch the rare lines (``usemtl``, ``s``, ``o``, irregular faces, errors).

This module is the public API (and :data:`PARSER_VERSION`); the work is done, in pipeline
order, by :mod:`.text` (reading, text prep, line table), :mod:`.records` (``v``/``vt``/``vn``
numbers and the other lines), :mod:`.faces` (face parsing and buckets), :mod:`.geometry` (the
pipeline itself and index resolution), :mod:`.triangulate`, :mod:`.vertices` (normals, unique
corners) and :mod:`.mtllib` (``mtllib`` scanning and :func:`attach_materials`).
"""

from __future__ import annotations

from pathlib import Path

from ...errors import Warnings
from ..meshdata import MeshData
from .faces import MAX_FACE_CORNERS
from .geometry import parse_obj_geometry
from .mtllib import attach_materials, scan_mtllibs
from .text import MAX_OBJ_BYTES, read_obj_bytes
from .vertices import AUTO_CREASE_DEGREES

__all__ = [
    "AUTO_CREASE_DEGREES",
    "MAX_FACE_CORNERS",
    "MAX_OBJ_BYTES",
    "PARSER_VERSION",
    "attach_materials",
    "load_obj",
    "parse_obj_geometry",
    "read_obj_bytes",
    "scan_mtllibs",
]

#: Bump when the parser's output changes: the disk cache keys entries with it.
PARSER_VERSION = 1


def load_obj(path: str | Path, warnings: Warnings) -> MeshData:
    """Parse an OBJ file and its MTL files (no disk cache)."""
    p = Path(path)
    mesh, mtllibs = parse_obj_geometry(p, read_obj_bytes(p), warnings)
    return attach_materials(p, mesh, mtllibs, warnings)
