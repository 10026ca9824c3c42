"""PLY loader: the sample files of two importers' test suites, files written here in every
encoding, point clouds, polygons and triangle strips, generated normals, and hostile headers.

Expected values come from the geometry the tests write, from an independent reading of the
ASCII samples' text (see :func:`raw_ascii_ply`) and from trimesh, never from the loader itself.
The sample files are read where they lie (``/work/shared/assets/ply-stl-samples``).
"""

from __future__ import annotations

import os
import struct
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from conftest import SHARED_ASSETS

from ggl_cli.assets.diskcache import CacheStats, MeshDiskCache
from ggl_cli.assets.files import read_mesh_bytes
from ggl_cli.assets.ply import load_ply, parse_ply
from ggl_cli.assets.registry import load_mesh_file, supported_mesh_extensions
from ggl_cli.errors import AssetError, Warnings

SAMPLES = SHARED_ASSETS / "ply-stl-samples"
SUZANNE = SAMPLES / "trimesh" / "suzanne.ply"

needs_samples = pytest.mark.skipif(not SAMPLES.is_dir(), reason=f"{SAMPLES} missing")

# ----------------------------------------------------------------------------- a PLY writer

_STRUCT = {"char": "b", "int8": "b", "uchar": "B", "uint8": "B", "short": "h", "int16": "h",
           "ushort": "H", "uint16": "H", "int": "i", "int32": "i", "uint": "I", "uint32": "I",
           "float": "f", "float32": "f", "double": "d", "float64": "d"}
ENDIAN = {"binary_little_endian": "<", "binary_big_endian": ">"}


def ply_bytes(fmt: str, elements: list, comments: tuple[str, ...] = (), eol: str = "\n") -> bytes:
    """A PLY file. ``elements``: ``(name, props, rows)``; a property is ``(type, name)`` or
    ``("list", count type, item type, name)``; a row has a sequence for each list."""
    head = ["ply", f"format {fmt} 1.0", *[f"comment {c}" for c in comments]]
    for name, props, rows in elements:
        head.append(f"element {name} {len(rows)}")
        head.extend("property " + " ".join(p) for p in props)
    head.append("end_header")
    out = bytearray(eol.join(head).encode() + eol.encode())
    for _name, props, rows in elements:
        for row in rows:
            if fmt == "ascii":
                words = []
                for p, v in zip(props, row):
                    if p[0] == "list":
                        words.append(str(len(v)))
                        words.extend(_word(p[2], x) for x in v)
                    else:
                        words.append(_word(p[0], v))
                out += (" ".join(words) + eol).encode()
            else:
                e = ENDIAN[fmt]
                for p, v in zip(props, row):
                    if p[0] == "list":
                        out += struct.pack(e + _STRUCT[p[1]], len(v))
                        out += struct.pack(e + _STRUCT[p[2]] * len(v), *v)
                    else:
                        out += struct.pack(e + _STRUCT[p[0]], v)
    return bytes(out)


def _word(t: str, v) -> str:
    return repr(float(v)) if _STRUCT[t] in "fd" else str(int(v))


XYZ = [("float", "x"), ("float", "y"), ("float", "z")]
FACE = [("list", "uchar", "int", "vertex_indices")]


def write(tmp_path: Path, data: bytes, name: str = "m.ply") -> Path:
    p = tmp_path / name
    p.write_bytes(data)
    return p


def load(path: Path) -> tuple:
    w = Warnings()
    return load_ply(path, w), w


def raw_ascii_ply(path: Path) -> tuple[list[str], np.ndarray, list[list[int]]]:
    """(vertex property names, vertex rows (float64), faces) read straight from an ASCII
    PLY's text, for files whose header is just a vertex element and a face element."""
    lines = path.read_text().splitlines()
    end = lines.index("end_header")
    names = [ln.split()[2] for ln in lines[:end] if ln.startswith("property ") and "list" not in ln]
    nv = next(int(ln.split()[2]) for ln in lines if ln.startswith("element vertex"))
    nf = next(int(ln.split()[2]) for ln in lines if ln.startswith("element face"))
    verts = np.array([[float(x) for x in ln.split()] for ln in lines[end + 1:end + 1 + nv]])
    faces = [[int(x) for x in ln.split()[1:]] for ln in lines[end + 1 + nv:end + 1 + nv + nf]]
    return names, verts, faces


def fan(faces: list[list[int]]) -> np.ndarray:
    return np.array([(f[0], f[i], f[i + 1]) for f in faces for i in range(1, len(f) - 1)])


def canonical(tris: np.ndarray) -> np.ndarray:
    """Triangles rotated to start at their smallest index (winding kept), sorted."""
    t = np.asarray(tris, np.int64)
    r = np.argmin(t, axis=1)
    rolled = np.stack([np.roll(row, -k) for row, k in zip(t, r)])
    return rolled[np.lexsort(rolled.T[::-1])]


# ----------------------------------------------------------------------------- encodings

def suzanne_elements(ftype="float", ctype="uchar", itype="uint", extra=False):
    names, verts, faces = raw_ascii_ply(SUZANNE)
    props = [(ftype, n) for n in names]
    els = [("vertex", props, [tuple(r) for r in verts.tolist()]),
           ("face", [("list", ctype, itype, "vertex_indices")], [(f,) for f in faces])]
    if extra:      # elements nobody reads, with lists of varying length: skipped by size
        els.insert(0, ("material", [("list", "uchar", "double", "data"), ("short", "flag")],
                       [([1.5] * (i % 4), i) for i in range(7)]))
        els.append(("edge", [("int", "vertex1"), ("list", "int", "uchar", "ids"), ("uchar", "red")],
                    [(i, list(range(i % 5)), 200) for i in range(9)]))
    return els


@needs_samples
@pytest.mark.parametrize("fmt,ftype,ctype,itype,extra", [
    ("ascii", "float", "uchar", "uint", True),
    ("binary_little_endian", "float", "uchar", "uint", False),
    ("binary_little_endian", "float32", "ushort", "int32", True),
    ("binary_big_endian", "float", "uchar", "int", False),
    ("binary_big_endian", "double", "int", "uint32", True),
    ("binary_little_endian", "float64", "uint8", "uint16", False),
])
def test_every_encoding_of_one_model_gives_identical_arrays(tmp_path, fmt, ftype, ctype, itype, extra):
    base, _ = load(SUZANNE)                       # the ASCII sample itself
    mesh, _ = load(write(tmp_path, ply_bytes(fmt, suzanne_elements(ftype, ctype, itype, extra))))
    for attr in ("positions", "normals", "uvs", "indices"):
        a, b = getattr(base, attr), getattr(mesh, attr)
        assert a.dtype == b.dtype and np.array_equal(a, b), attr
    assert mesh.colors is None and mesh.mode == "triangles" and mesh.source_positions == 1966


@needs_samples
def test_suzanne_against_its_text():
    names, verts, faces = raw_ascii_ply(SUZANNE)
    mesh, _ = load(SUZANNE)
    col = {n: verts[:, i] for i, n in enumerate(names)}
    assert np.array_equal(mesh.positions, np.column_stack([col["x"], col["y"], col["z"]]).astype(np.float32))
    # UVs as in the file: s, t with no flip (like OBJ's vt)
    assert np.array_equal(mesh.uvs, np.column_stack([col["s"], col["t"]]).astype(np.float32))
    n = np.column_stack([col["nx"], col["ny"], col["nz"]])
    assert np.allclose(mesh.normals, n / np.linalg.norm(n, axis=1, keepdims=True), atol=1e-6)
    assert {len(f) for f in faces} == {3, 4}                 # mixed: bucketed by size
    assert np.array_equal(mesh.indices, fan(faces))          # fan, in file order
    assert mesh.groups[0].count == mesh.triangle_count == 968


# ----------------------------------------------------------------------------- samples

MESH_SAMPLES = ["assimp/cube_binary.ply", "assimp/cube_binary_header_with_RN_newline.ply",
                "assimp/cube_binary_starts_with_nl.ply", "assimp/float-color.ply",
                "trimesh/reference.ply", "trimesh/suzanne.ply"]


@needs_samples
@pytest.mark.parametrize("name", MESH_SAMPLES)
def test_samples_match_trimesh(name):
    trimesh = pytest.importorskip("trimesh")
    path = SAMPLES / name
    mesh, w = load(path)
    tm = trimesh.load(path, process=False)
    assert np.array_equal(mesh.positions, np.asarray(tm.vertices, np.float32))
    assert np.array_equal(canonical(mesh.indices), canonical(tm.faces))
    assert mesh.indices.dtype == np.uint32 and mesh.indices.shape[1] == 3
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-5)
    assert not w.items


@needs_samples
def test_header_line_ends():
    """end_header followed by CR LF, and a body whose first byte is a newline (0x0a)."""
    cube, _ = load(SAMPLES / "assimp" / "cube_binary.ply")
    rn, _ = load(SAMPLES / "assimp" / "cube_binary_header_with_RN_newline.ply")
    nl, _ = load(SAMPLES / "assimp" / "cube_binary_starts_with_nl.ply")
    assert np.array_equal(cube.positions, rn.positions) and np.array_equal(cube.indices, rn.indices)
    data = (SAMPLES / "assimp" / "cube_binary_starts_with_nl.ply").read_bytes()
    assert data[data.index(b"end_header\n") + 11] == 0x0a
    first = struct.unpack("<3f", data[data.index(b"end_header\n") + 11:][:12])
    assert tuple(nl.positions[0].tolist()) == pytest.approx(first)
    assert nl.triangle_count == 12 and nl.vertex_count == 8


@pytest.mark.parametrize("eol", ["\r\n", "\r"])
@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian"])
def test_other_line_ends(tmp_path, eol, fmt):
    els = [("vertex", XYZ, [(0, 0, 0), (1, 0, 0), (0, 1, 0), (10, 0, 0)]), ("face", FACE, [([0, 1, 2],)])]
    mesh, _ = load(write(tmp_path, ply_bytes(fmt, els, ("a comment",), eol)))
    assert mesh.positions.tolist() == [[0, 0, 0], [1, 0, 0], [0, 1, 0], [10, 0, 0]]
    assert mesh.indices.tolist() == [[0, 1, 2]]


def test_cr_header_with_a_body_starting_with_lf(tmp_path):
    """Header lines ending in CR alone: the LF after 'end_header\\r' is the body's first byte."""
    x0 = struct.unpack("<f", b"\n\x00\x80\x3f")[0]           # a float whose first byte is 0x0a
    els = [("vertex", XYZ, [(x0, 0, 0), (1, 0, 0), (0, 1, 0)]), ("face", FACE, [([0, 1, 2],)])]
    data = ply_bytes("binary_little_endian", els, eol="\r")
    assert b"end_header\r\n" in data
    mesh, _ = load(write(tmp_path, data))
    assert mesh.positions[:, 0].tolist() == [np.float32(x0), 1, 0]


@needs_samples
def test_colours_uchar_rgba_and_float():
    trimesh = pytest.importorskip("trimesh")
    ref = SAMPLES / "trimesh" / "reference.ply"
    mesh, _ = load(ref)
    tm = trimesh.load(ref, process=False)
    want = np.asarray(tm.visual.vertex_colors)[:, :3] / 255.0       # alpha ignored
    assert mesh.colors is not None and mesh.colors.shape == (845, 3) and mesh.colors.dtype == np.float32
    assert np.allclose(mesh.colors, want, atol=1e-7)
    fc, _ = load(SAMPLES / "assimp" / "float-color.ply")
    assert fc.colors.tolist() == [[0, 0, 1]] * 3                     # floats as they are


@pytest.mark.parametrize("names,ctype,values,want", [
    (("red", "green", "blue"), "uchar", (255, 51, 0), (1.0, 0.2, 0.0)),
    (("r", "g", "b"), "uchar", (0, 255, 102), (0.0, 1.0, 0.4)),
    (("diffuse_red", "diffuse_green", "diffuse_blue"), "ushort", (65535, 0, 13107), (1.0, 0.0, 0.2)),
    (("red", "green", "blue"), "float", (0.25, 2.0, 0.5), (0.25, 2.0, 0.5)),
])
def test_colour_properties(tmp_path, names, ctype, values, want):
    props = XYZ + [(ctype, n) for n in names] + [(ctype, "alpha")]
    rows = [(0, 0, 0, *values, 7), (1, 0, 0, *values, 7), (0, 1, 0, *values, 7)]
    for fmt in ("ascii", "binary_big_endian"):
        mesh, _ = load(write(tmp_path, ply_bytes(fmt, [("vertex", props, rows), ("face", FACE, [([0, 1, 2],)])])))
        assert np.allclose(mesh.colors, [want] * 3, atol=1e-7) and mesh.colors.shape == (3, 3)


@pytest.mark.parametrize("names", [("s", "t"), ("u", "v"), ("texture_u", "texture_v"), ("texture_s", "texture_t")])
def test_uv_properties_as_in_the_file(tmp_path, names):
    props = XYZ + [("float", names[0]), ("float", names[1])]
    rows = [(0, 0, 0, 0.0, 0.25), (1, 0, 0, 1.0, 0.25), (0, 1, 0, 0.0, 1.0)]
    els = [("vertex", props, rows), ("face", FACE, [([0, 1, 2],)])]
    mesh, _ = load(write(tmp_path, ply_bytes("binary_little_endian", els)))
    assert mesh.uvs.tolist() == [[0.0, 0.25], [1.0, 0.25], [0.0, 1.0]]


def test_every_scalar_type_name(tmp_path):
    types = list(_STRUCT)
    props = [("float32", "x"), ("float64", "y"), ("double", "z")] + [(t, f"p_{t}") for t in types]
    row_vals = [1 if _STRUCT[t] not in "fd" else 0.5 for t in types]
    rows = [(0, 0, 0, *row_vals), (1, 0, 0, *row_vals), (0, 1, 0, *row_vals)]
    ints = [t for t in types if _STRUCT[t] not in "fd"]
    for fmt in ("ascii", "binary_little_endian", "binary_big_endian"):
        for it in ints:
            els = [("vertex", props, rows), ("face", [("list", "uint8", it, "vertex_index")], [([0, 1, 2],)])]
            mesh, _ = load(write(tmp_path, ply_bytes(fmt, els)))
            assert mesh.positions.tolist() == [[0, 0, 0], [1, 0, 0], [0, 1, 0]], (fmt, it)
            assert mesh.indices.tolist() == [[0, 1, 2]]


# ----------------------------------------------------------------------------- faces, strips

POLY_VERTS = [(0, 0, 0), (1, 0, 0), (2, 1, 0), (1, 2, 0), (0, 1, 0), (3, 0, 0), (3, 3, 0)]
POLYS = [[0, 1, 2, 3, 4], [1, 5, 2], [0, 1, 6, 4], [2, 5, 6]]
POLY_TRIS = [[0, 1, 2], [0, 2, 3], [0, 3, 4], [1, 5, 2], [0, 1, 6], [0, 6, 4], [2, 5, 6]]


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian", "binary_big_endian"])
def test_polygons_fan_in_file_order(tmp_path, fmt):
    els = [("vertex", XYZ, POLY_VERTS), ("face", FACE, [(f,) for f in POLYS])]
    mesh, w = load(write(tmp_path, ply_bytes(fmt, els)))
    assert mesh.indices.tolist() == POLY_TRIS
    assert not w.items


def test_many_mixed_faces_binary(tmp_path):
    """Runs of one size, alternating sizes, long polygons: the scan and the buckets."""
    rng = np.random.default_rng(5)
    sizes = np.concatenate([np.full(3000, 3), rng.integers(3, 9, 2000), np.full(500, 4),
                            np.tile([3, 4], 700), [40, 3]])
    nv = 60
    verts = [tuple(v) for v in rng.random((nv, 3)).tolist()]
    faces = [list(rng.choice(nv, int(k), replace=False)) for k in sizes]
    for fmt in ("binary_little_endian", "ascii"):
        els = [("vertex", XYZ, verts), ("face", [("list", "uchar", "int", "vertex_indices"),
                                                ("uchar", "flags")], [(f, 1) for f in faces])]
        mesh, _ = load(write(tmp_path, ply_bytes(fmt, els)))
        assert np.array_equal(mesh.indices, fan(faces)), fmt


def test_faces_with_fewer_than_three_vertices_are_skipped(tmp_path):
    els = [("vertex", XYZ, POLY_VERTS), ("face", FACE, [([0, 1],), ([0, 1, 2],), ([],)])]
    mesh, w = load(write(tmp_path, ply_bytes("binary_little_endian", els)))
    assert mesh.indices.tolist() == [[0, 1, 2]]
    assert any("fewer than 3" in d.message for d in w.items)


STRIP_VERTS = [(0, 0, 0), (0, 1, 0), (1, 0, 0), (1, 1, 0), (2, 0, 0), (2, 1, 0)]


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian", "binary_big_endian"])
def test_tristrips(tmp_path, fmt):
    strips = [([0, 1, 2, 3, -1, 2, 3, 4, 5],), ([0, 1, 2, 2, 3, 4],)]
    els = [("vertex", XYZ, STRIP_VERTS), ("tristrips", [("list", "int", "int", "vertex_indices")], strips)]
    mesh, _ = load(write(tmp_path, ply_bytes(fmt, els)))
    # even triangles (a, b, c), odd ones (b, a, c); restarts and rows begin new strips;
    # triangles that repeat a vertex (stitching) are dropped but keep their place
    assert mesh.indices.tolist() == [[0, 1, 2], [2, 1, 3], [2, 3, 4], [4, 3, 5], [0, 1, 2], [3, 2, 4]]
    p = mesh.positions[mesh.indices[:4].astype(np.int64)]
    z = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])[:, 2]
    assert (z < 0).all()                            # one winding all along the first row's strips


def test_tristrips_unsigned_restart(tmp_path):
    els = [("vertex", XYZ, STRIP_VERTS),
           ("tristrips", [("list", "uchar", "uint", "vertex_indices")], [([0, 1, 2, 2 ** 32 - 1, 3, 4, 5],)])]
    mesh, _ = load(write(tmp_path, ply_bytes("binary_big_endian", els)))
    assert mesh.indices.tolist() == [[0, 1, 2], [3, 4, 5]]


def test_faces_and_strips_together(tmp_path):
    els = [("vertex", XYZ, STRIP_VERTS), ("face", FACE, [([0, 2, 4],)]),
           ("tristrips", [("list", "uchar", "uint", "vertex_indices")], [([1, 3, 5],)])]
    mesh, _ = load(write(tmp_path, ply_bytes("ascii", els)))
    assert mesh.indices.tolist() == [[0, 2, 4], [1, 3, 5]]


# ----------------------------------------------------------------------------- normals

def test_generated_normals_are_area_weighted(tmp_path):
    verts = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 2), (0, 2, 0),
             (5, 5, 5), (6, 6, 6), (7, 7, 7),            # a zero-area face
             (9, 9, 9)]                                  # in no face
    faces = [([0, 1, 2],), ([0, 3, 4],), ([5, 6, 7],)]
    mesh, _ = load(write(tmp_path, ply_bytes("binary_little_endian", [("vertex", XYZ, verts), ("face", FACE, faces)])))
    n = mesh.normals
    # face 0: cross = (0, 0, 1) (area 1/2); face 1: cross = (-4, 0, 0) (area 2)
    assert np.allclose(n[0], np.array([-4, 0, 1]) / np.sqrt(17), atol=1e-6)
    assert np.allclose(n[1], [0, 0, 1]) and np.allclose(n[3], [-1, 0, 0])
    assert np.allclose(n[5:], [[0, 0, 1]] * 4)          # no area, no face: (0, 0, 1)
    assert n.dtype == np.float32


def test_file_normals_are_normalised_and_zero_ones_generated(tmp_path):
    props = XYZ + [("float", "nx"), ("float", "ny"), ("float", "nz")]
    rows = [(0, 0, 0, 0, 0, 2), (1, 0, 0, 0, 3, 4), (0, 1, 0, 0, 0, 0)]
    mesh, _ = load(write(tmp_path, ply_bytes("ascii", [("vertex", props, rows), ("face", FACE, [([0, 1, 2],)])])))
    assert np.allclose(mesh.normals, [[0, 0, 1], [0, 0.6, 0.8], [0, 0, 1]], atol=1e-6)


# ----------------------------------------------------------------------------- point clouds

@needs_samples
def test_point_clouds():
    pts, _ = load(SAMPLES / "assimp" / "points.ply")
    assert pts.mode == "points" and pts.indices.tolist() == [[0], [1], [2], [3]]
    assert pts.indices.dtype == np.uint32 and pts.groups[0].count == 4
    assert pts.colors.tolist() == [[1, 1, 1], [1, 0, 1], [1, 1, 0], [0, 1, 1]]
    s = 1 / np.sqrt(2)
    assert np.allclose(pts.normals, [[0, 1, 0], [0, 0, 1], [1, 0, 0], [s, s, 0]], atol=1e-6)
    trimesh = pytest.importorskip("trimesh")
    for name in ("points_bin.ply", "points_emptyface.ply"):
        path = SAMPLES / "trimesh" / name
        m, _ = load(path)
        tm = trimesh.load(path, process=False)
        assert m.mode == "points" and m.triangle_count == m.vertex_count == len(tm.vertices)
        assert np.array_equal(m.positions, np.asarray(tm.vertices, np.float32))
        assert np.array_equal(m.indices[:, 0], np.arange(m.vertex_count))
        assert not m.normals.any()                       # no normals in the file: unlit


# ----------------------------------------------------------------------------- registry, cache

@needs_samples
def test_registry_and_disk_cache(tmp_path):
    assert {".ply", ".stl", ".obj"} <= set(supported_mesh_extensions())
    upper = tmp_path / "CUBE.PLY"
    upper.write_bytes((SAMPLES / "assimp" / "cube_binary.ply").read_bytes())
    pts = tmp_path / "pts.Ply"
    pts.write_bytes((SAMPLES / "assimp" / "points.ply").read_bytes())
    for path in (upper, pts):
        parsed = load_mesh_file(path, Warnings(), use_cache=False)
        assert parsed.source == str(path)
        stats = CacheStats()
        cache = MeshDiskCache(tmp_path / "cache", stats)
        first = load_mesh_file(path, Warnings(), disk_cache=cache)
        hit = load_mesh_file(path, Warnings(), disk_cache=cache)
        assert (stats.misses, stats.hits) == (1, 1)
        for m in (first, hit):
            assert m.mode == parsed.mode
            for attr in ("positions", "normals", "uvs", "indices"):
                assert np.array_equal(getattr(m, attr), getattr(parsed, attr)), attr


# ----------------------------------------------------------------------------- hostile files

def _header(fmt: str, body: str) -> bytes:
    return f"ply\nformat {fmt} 1.0\n{body}end_header\n".encode()


TRI_ASCII = ("element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
             "element face 1\nproperty list uchar int vertex_indices\n")
HOSTILE = [
    # id, file bytes, message pattern, line (None: no line)
    ("not-ply", b"solid x\nendsolid x\n", "not a PLY file", 1),
    ("obj-text", b"v 0 0 0\nv 1 0 0\nf 1 2 3\n", "not a PLY file", 1),
    ("empty", b"", "empty file", 1),
    ("no-end-header", b"ply\nformat ascii 1.0\nelement vertex 1\n", "no end_header", None),
    ("no-format", b"ply\nelement vertex 1\nproperty float x\nend_header\n0\n", "no format line", None),
    ("bad-format-line", _header("ascii", "").replace(b"ascii 1.0", b"ascii"), "bad format line", 2),
    ("unknown-format", _header("binary_middle_endian", ""), "unknown PLY format", 2),
    ("bad-version", _header("ascii", "").replace(b"1.0", b"2.0"), "unsupported PLY version", 2),
    ("unknown-type", _header("ascii", "element vertex 1\nproperty float128 x\n") + b"0\n",
     "unknown property type 'float128'", 4),
    ("float-list-count", _header("ascii", TRI_ASCII.replace("list uchar int", "list float int"))
     + b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "list count type 'float' must be an integer", 8),
    ("float-indices", _header("ascii", TRI_ASCII.replace("list uchar int", "list uchar float"))
     + b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "must hold integers", 8),
    ("unknown-keyword", _header("ascii", "elephant 3\n"), "unknown header line 'elephant 3'", 3),
    ("property-first", _header("ascii", "property float x\n"), "property before any element", 3),
    ("bad-count", _header("ascii", "element vertex -3\n"), "bad element line", 3),
    ("huge-count", _header("ascii", "element vertex " + "9" * 5000 + "\n"), "absurdly large", 3),
    ("duplicate-property", _header("ascii", "element vertex 1\nproperty float x\nproperty float x\n"),
     "declared twice", 5),
    ("no-xyz", _header("ascii", "element vertex 1\nproperty float x\nproperty float y\n") + b"0 0\n",
     "no z property", 3),
    ("no-index-list", _header("ascii", TRI_ASCII.replace("vertex_indices", "corners"))
     + b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "no vertex_indices list", 7),
    ("ascii-index-range", _header("ascii", TRI_ASCII) + b"0 0 0\n1 0 0\n0 1 0\n3 0 1 99\n",
     r"face 0: vertex index 99 out of range \(3 vertices\)", 13),
    ("ascii-negative", _header("ascii", TRI_ASCII) + b"0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n",
     "vertex index -1 is negative", 13),
    ("ascii-fraction", _header("ascii", TRI_ASCII) + b"0 0 0\n1 0 0\n0 1 0\n3 0 1.5 2\n",
     "not a whole number", 13),
    ("ascii-nan", _header("ascii", TRI_ASCII) + b"0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n",
     "vertex 1: position is not finite", 11),
    ("ascii-inf", _header("ascii", TRI_ASCII) + b"0 0 0\n1 0 0\n0 1e999 0\n3 0 1 2\n",
     "vertex 2: position is not finite", 12),
    ("ascii-word", _header("ascii", TRI_ASCII) + b"0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n",
     "'zero' is not a number", 11),
    ("ascii-nbsp", _header("ascii", TRI_ASCII) + b"0 0 0\n1 0 0\n0 1 0\n3 0 \xa0 2\n",
     "face 0: '\xa0' is not a number", 13),
    ("list-position", _header("ascii", TRI_ASCII.replace("property float y", "property list uchar float y"))
     + b"0 1 0 0\n1 1 0 0\n0 1 1 0\n3 0 1 2\n", "vertex property 'y' must be a number, not a list", 5),
    ("ascii-short-row", _header("ascii", TRI_ASCII) + b"0 0 0\n1 0\n0 1 0\n3 0 1 2\n",
     "vertex 1: expected 3 values, found 2", 11),
    ("ascii-list-count", _header("ascii", TRI_ASCII) + b"0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n",
     "expected 5 values", 13),
    ("ascii-truncated", _header("ascii", TRI_ASCII.replace("face 1", "face 4"))
     + b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n", "truncated file: it ends after 2 of the 4 'face' rows", 14),
    ("no-vertex-element", _header("ascii", ""), "no vertices", 3),
    ("zero-vertices", _header("binary_little_endian", "element vertex 0\nproperty float x\n"
                              "property float y\nproperty float z\n"), "no vertices", 3),
]


@pytest.mark.parametrize("name,data,pattern,line", HOSTILE, ids=[h[0] for h in HOSTILE])
def test_hostile_ascii_and_headers(tmp_path, name, data, pattern, line):
    path = write(tmp_path, data)
    with pytest.raises(AssetError, match=pattern) as e:
        load_ply(path, Warnings())
    d = e.value.diagnostics[0]
    assert d.file == str(path)
    if line is not None:
        assert d.line == line, e.value.format()


def _tri_binary(fmt="binary_little_endian", faces=([0, 1, 2],), verts=((0, 0, 0), (1, 0, 0), (0, 1, 0)),
                ctype="uchar") -> bytes:
    return ply_bytes(fmt, [("vertex", XYZ, list(verts)),
                           ("face", [("list", ctype, "int", "vertex_indices")], [(f,) for f in faces])])


BINARY_HOSTILE = [
    ("index-range", _tri_binary(faces=([0, 1, 2], [0, 1, 99])), r"face 1: vertex index 99 out of range \(3 vertices\)"),
    ("index-negative", _tri_binary(faces=([0, 1, 2], [2, -7, 1])), "face 1: vertex index -7 is negative"),
    ("index-range-mixed", _tri_binary(faces=([0, 1, 2, 1], [0, 1, 2], [0, 5, 1])),
     "face 2: vertex index 5 out of range"),
    ("nan", _tri_binary(verts=((0, 0, 0), (1, float("nan"), 0), (0, 1, 0))), "vertex 1: position is not finite"),
    ("inf-big-endian", _tri_binary("binary_big_endian", verts=((0, 0, 0), (1, 0, 0), (float("inf"), 1, 0))),
     "vertex 2: position is not finite"),
    ("negative-count", _header("binary_little_endian", TRI_ASCII.replace("face 1", "face 2").replace(
        "list uchar", "list char")) + struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
     + struct.pack("<b3i", 3, 0, 1, 2) + struct.pack("<b3i", -3, 0, 1, 2), "face 1: negative list count -3"),
    ("truncated-face", _tri_binary(faces=[[0, 1, 2]] * 5)[:-7], "truncated file: it ends inside face 4"),
    ("lying-count", _tri_binary(faces=[[0, 1, 2]] * 5).replace(b"element face 5", b"element face 9"),
     "truncated file: it ends inside face 5"),
]


@pytest.mark.parametrize("name,data,pattern", BINARY_HOSTILE, ids=[h[0] for h in BINARY_HOSTILE])
def test_hostile_binary_names_element_and_index(tmp_path, name, data, pattern):
    path = write(tmp_path, data)
    with pytest.raises(AssetError, match=pattern) as e:
        load_ply(path, Warnings())
    assert e.value.diagnostics[0].file == str(path)


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian"])
@pytest.mark.parametrize("which", ["vertex", "face"])
def test_billion_elements_in_a_tiny_file_fail_fast(tmp_path, fmt, which):
    head = (f"element vertex {10 ** 9 if which == 'vertex' else 3}\nproperty float x\nproperty float y\n"
            f"property float z\nelement face {10 ** 9 if which == 'face' else 1}\n"
            "property list uchar int vertex_indices\n")
    data = _header(fmt, head)
    data += b"\0" * (300 - len(data))
    path = write(tmp_path, data)
    tracemalloc.start()
    t = time.perf_counter()
    try:
        with pytest.raises(AssetError, match=rf"declares 1000000000 '{which}' elements.*only \d+ bytes follow") as e:
            load_ply(path, Warnings())
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert time.perf_counter() - t < 0.5
    assert peak < 1 << 20, peak
    assert e.value.diagnostics[0].line == (3 if which == "vertex" else 7)


@needs_samples
@pytest.mark.parametrize("name,pattern", [("ply_empty_header.ply", "no vertices"),
                                          ("ply_empty_ascii.ply", "no vertices"),
                                          ("ply_empty_bin.ply", "no vertices")])
def test_empty_samples(name, pattern):
    with pytest.raises(AssetError, match=pattern):
        load_ply(SAMPLES / "trimesh" / name, Warnings())


def test_not_a_regular_file_or_too_big(tmp_path):
    with pytest.raises(AssetError, match="is a directory, not a PLY file"):
        load_ply(tmp_path, Warnings())
    with pytest.raises(AssetError, match="not found"):
        load_ply(tmp_path / "missing.ply", Warnings())
    if hasattr(os, "mkfifo"):
        os.mkfifo(tmp_path / "pipe.ply")
        with pytest.raises(AssetError, match="not a regular file"):
            load_ply(tmp_path / "pipe.ply", Warnings())
    big = write(tmp_path, _tri_binary())
    with pytest.raises(AssetError, match=r"files over .* GiB are not loaded"):
        read_mesh_bytes(big, "PLY", limit=100)


def test_parse_returns_no_links(tmp_path):
    mesh, links = parse_ply(tmp_path / "x.ply", _tri_binary(), Warnings())
    assert links == [] and mesh.source_positions == 3
