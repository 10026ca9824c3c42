"""STL loader and flat shading: the sample files against trimesh, binary and ASCII copies of
one model, welding and smooth normals, several solids, hostile files; ``flat_shaded``.

Expected values come from the geometry written here and from trimesh; the sample files are
read where they lie (``/work/shared/assets/ply-stl-samples``).
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest
from conftest import SHARED_ASSETS

from ggl_cli.assets.facets import flat_shaded, weld
from ggl_cli.assets.meshdata import MeshData, MeshGroup
from ggl_cli.assets.registry import load_mesh_file
from ggl_cli.assets.stl import load_stl
from ggl_cli.errors import AssetError, Warnings

SAMPLES = SHARED_ASSETS / "ply-stl-samples"
needs_samples = pytest.mark.skipif(not SAMPLES.is_dir(), reason=f"{SAMPLES} missing")


# ----------------------------------------------------------------------------- writers

def stl_binary(tris, header: bytes = b"binary", count: int | None = None) -> bytes:
    tris = np.asarray(tris, np.float32).reshape(-1, 3, 3)
    out = bytearray(header.ljust(80, b" ")[:80])
    out += struct.pack("<I", len(tris) if count is None else count)
    for t in tris:
        out += struct.pack("<3f", 0, 0, 0) + t.astype("<f4").tobytes() + b"\0\0"
    return bytes(out)


def stl_ascii(solids: list[tuple[str, np.ndarray]], normal: str = "0 0 0", case=str.lower,
              indent: str = "  ") -> bytes:
    lines = []
    for name, tris in solids:
        lines.append(f"{case('solid')} {name}")
        for t in np.asarray(tris, np.float64).reshape(-1, 3, 3):
            lines.append(f"{indent}{case('facet normal')} {normal}")
            lines.append(f"{indent * 2}{case('outer loop')}")
            lines.extend(f"{indent * 3}{case('vertex')} {v[0]!r} {v[1]!r} {v[2]!r}" for v in t.tolist())
            lines.append(f"{indent * 2}{case('endloop')}")
            lines.append(f"{indent}{case('endfacet')}")
        lines.append(f"{case('endsolid')} {name}")
    return ("\n".join(lines) + "\n").encode()


def write(tmp_path: Path, data: bytes, name: str = "m.stl") -> Path:
    p = tmp_path / name
    p.write_bytes(data)
    return p


def load(path: Path) -> MeshData:
    return load_stl(path, Warnings())


def corners(mesh: MeshData) -> np.ndarray:
    return mesh.positions[mesh.indices.astype(np.int64)]


# a unit cube, 12 triangles, counter-clockwise seen from outside
CUBE_V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
CUBE_F = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
                   [2, 3, 7], [2, 7, 6], [1, 2, 6], [1, 6, 5], [3, 0, 4], [3, 4, 7]])
CUBE = CUBE_V[CUBE_F]


# ----------------------------------------------------------------------------- samples

STL_SAMPLES = ["assimp/sphereWithHole.stl", "assimp/triangle_with_two_solids.stl", "trimesh/box.STL",
               "trimesh/multibody.stl", "trimesh/teapot.stl", "trimesh/two_objects_mixed_case_names.stl",
               "trimesh/unit_cube.STL"]


@needs_samples
@pytest.mark.parametrize("name", STL_SAMPLES)
def test_samples_match_trimesh(name):
    trimesh = pytest.importorskip("trimesh")
    path = SAMPLES / name
    mesh = load(path)
    tm = trimesh.load(path, process=False)
    if isinstance(tm, trimesh.Scene):            # one geometry per solid
        tm = trimesh.util.concatenate(list(tm.geometry.values()))
    want = np.asarray(tm.vertices, np.float32)[tm.faces]
    got = corners(mesh)
    key = lambda c: np.lexsort(c.reshape(len(c), 9).T[::-1])   # noqa: E731  (solid order may differ)
    assert np.array_equal(got[key(got)], want[key(want)])
    assert mesh.source_positions == 3 * mesh.triangle_count
    assert len(np.unique(mesh.positions, axis=0)) == mesh.vertex_count      # welded
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-5)
    assert mesh.groups == (MeshGroup(None, 0, mesh.triangle_count),) and mesh.mode == "triangles"


@needs_samples
@pytest.mark.parametrize("name", ["unit_cube.STL", "box.STL"])
def test_binary_told_by_size_even_when_header_says_solid(name):
    path = SAMPLES / "trimesh" / name
    data = path.read_bytes()
    assert 84 + 50 * int.from_bytes(data[80:84], "little") == len(data)
    mesh = load(path)
    assert mesh.triangle_count == int.from_bytes(data[80:84], "little")
    if name == "unit_cube.STL":
        assert data.startswith(b"solid") and mesh.vertex_count == 8


def test_binary_and_ascii_of_one_model_agree(tmp_path):
    rng = np.random.default_rng(3)
    tris = np.concatenate([CUBE, rng.random((20, 3, 3)).astype(np.float32)]).astype(np.float32)
    b = load(write(tmp_path, stl_binary(tris, header=b"solid pretending"), "b.stl"))
    a = load(write(tmp_path, stl_ascii([("model", tris)]), "a.stl"))
    for attr in ("positions", "normals", "uvs", "indices"):
        assert np.array_equal(getattr(a, attr), getattr(b, attr)), attr
    assert np.array_equal(corners(b), tris)


# ----------------------------------------------------------------------------- welding, normals

def test_welding_and_smooth_normals(tmp_path):
    mesh = load(write(tmp_path, stl_binary(CUBE)))
    assert mesh.vertex_count == 8 and mesh.triangle_count == 12
    assert np.array_equal(corners(mesh), CUBE.astype(np.float32))
    # area-weighted: each corner's normal is the sum of its triangles' (cross products)
    fn = np.cross(CUBE[:, 1] - CUBE[:, 0], CUBE[:, 2] - CUBE[:, 0])
    for v in range(8):
        pos = mesh.positions[v]
        acc = sum(fn[t] for t in range(12) if any((CUBE[t][k] == pos).all() for k in range(3)))
        assert np.allclose(mesh.normals[v], acc / np.linalg.norm(acc), atol=1e-6)
        assert np.dot(mesh.normals[v], pos - 0.5) > 0          # pointing out of the cube


def test_facet_normals_in_the_file_are_ignored(tmp_path):
    right = load(write(tmp_path, stl_ascii([("c", CUBE)], normal="0 0 0"), "a.stl"))
    wrong = load(write(tmp_path, stl_ascii([("c", CUBE)], normal="1 2 3"), "b.stl"))
    assert np.array_equal(right.normals, wrong.normals)


def test_weld_counts_minus_zero_as_zero_and_keeps_first_order():
    pts = np.array([[1, 2, 3], [0.0, 0, 0], [-0.0, 0, 0], [1, 2, 3], [5, 5, 5]], np.float32)
    uniq, inv = weld(pts)
    assert uniq.tolist() == [[1, 2, 3], [0, 0, 0], [5, 5, 5]]
    assert inv.tolist() == [0, 1, 1, 0, 2]


def test_zero_area_triangle_gets_a_fallback_normal(tmp_path):
    tri = np.array([[[0, 0, 0], [1, 1, 1], [2, 2, 2]]], np.float32)
    mesh = load(write(tmp_path, stl_binary(tri)))
    assert mesh.normals.tolist() == [[0, 0, 1]] * 3


# ----------------------------------------------------------------------------- ascii variants

def test_several_solids_and_letter_case(tmp_path):
    a, b = CUBE[:6], CUBE[6:] + 5
    for case in (str.lower, str.upper, str.title):
        mesh = load(write(tmp_path, stl_ascii([("First", a), ("SECOND one", b)], case=case, indent="\t")))
        assert np.array_equal(corners(mesh), np.concatenate([a, b]).astype(np.float32)), case


def test_crlf_and_no_final_newline(tmp_path):
    text = stl_ascii([("x", CUBE[:2])]).replace(b"\n", b"\r\n").rstrip()
    mesh = load(write(tmp_path, text))
    assert mesh.triangle_count == 2


def test_missing_final_endsolid_is_a_warning(tmp_path):
    text = stl_ascii([("x", CUBE[:2])]).rsplit(b"endsolid", 1)[0]
    w = Warnings()
    mesh = load_stl(write(tmp_path, text), w)
    assert mesh.triangle_count == 2 and any("endsolid" in d.message for d in w.items)


# ----------------------------------------------------------------------------- hostile

def _ascii_lines(tris=CUBE[:2]) -> list[bytes]:
    return stl_ascii([("x", tris)]).splitlines()


def _edit(lines: list[bytes], i: int, new: bytes | None) -> bytes:
    out = list(lines)
    if new is None:
        del out[i]
    else:
        out[i] = new
    return b"\n".join(out) + b"\n"


ASCII_HOSTILE = [
    ("missing-endloop", _edit(_ascii_lines(), 6, None), "expected 'endloop', found 'endfacet'", 7),
    ("unknown-word", _edit(_ascii_lines(), 3, b"    vortex 1 2 3"), "unexpected 'vortex'", 4),
    ("two-coordinates", _edit(_ascii_lines(), 3, b"vertex 1 2"), "a vertex needs 3 coordinates, found 2", 4),
    ("bad-number", _edit(_ascii_lines(), 4, b"vertex 1 two 3"), "'two' is not a number", 5),
    ("nan", _edit(_ascii_lines(), 5, b"vertex 1 nan 3"), "not finite", 6),
    ("overflow", _edit(_ascii_lines(), 5, b"vertex 1 1e60 3"), "not finite", 6),
    ("no-solid", b"\n".join(_ascii_lines()[1:]), "expected 'solid', found 'facet'", 1),
    ("facet-cut-short", stl_ascii([("x", CUBE[:1])]) + b"facet normal 0 0 0\n", "ends inside a facet", 10),
    ("ends-in-facet", b"\n".join(_ascii_lines()[:-3]), "ends inside a facet", None),
    ("solid-in-facet", _edit(_ascii_lines(), 3, b"solid y"), "'solid' inside a facet", 4),
    ("double-solid", b"solid a\n" + stl_ascii([("x", CUBE[:1])]), "'solid' before the previous solid's 'endsolid'", 2),
]


@pytest.mark.parametrize("name,data,pattern,line", ASCII_HOSTILE, ids=[h[0] for h in ASCII_HOSTILE])
def test_hostile_ascii(tmp_path, name, data, pattern, line):
    path = write(tmp_path, data)
    with pytest.raises(AssetError, match=pattern) as e:
        load(path)
    d = e.value.diagnostics[0]
    assert d.file == str(path)
    assert d.line == line if line is not None else d.line > 0


def test_facet_after_endsolid(tmp_path):
    one = stl_ascii([("x", CUBE[:1])])
    facet = b"\n".join(one.splitlines()[1:8]) + b"\n"
    with pytest.raises(AssetError, match="facet outside a solid") as e:
        load(write(tmp_path, one + facet))
    assert e.value.diagnostics[0].line == 10


BINARY_HOSTILE = [
    ("truncated", stl_binary(CUBE)[:-30],
     "truncated binary STL: the header declares 12 triangles .* ends inside triangle 11"),
    ("lying-count", stl_binary(CUBE, count=40), "truncated binary STL: the header declares 40 triangles"),
    ("too-long", stl_binary(CUBE, count=3), "declares 3 triangles .* more than the triangles take"),
    ("lying-solid-header", stl_binary(CUBE, header=b"solid lies", count=13), "truncated binary STL"),
    ("nan", stl_binary(np.where(np.arange(36).reshape(12, 3, 1) == 20, np.nan, CUBE)),
     "triangle 6: vertex 2 is not finite"),
    ("short", b"\x00\x01\x02", "not an STL file"),
    ("text-junk", b"hello world\n", "unexpected 'hello'"),
]


@pytest.mark.parametrize("name,data,pattern", BINARY_HOSTILE, ids=[h[0] for h in BINARY_HOSTILE])
def test_hostile_binary(tmp_path, name, data, pattern):
    path = write(tmp_path, data)
    with pytest.raises(AssetError, match=pattern) as e:
        load(path)
    assert e.value.diagnostics[0].file == str(path)


@needs_samples
@pytest.mark.parametrize("name", ["stl_empty_ascii.stl", "stl_empty_bin.stl"])
def test_empty_samples_have_no_triangles(name):
    with pytest.raises(AssetError, match="no triangles"):
        load(SAMPLES / "trimesh" / name)


def test_empty_file(tmp_path):
    with pytest.raises(AssetError, match="empty file: no triangles"):
        load(write(tmp_path, b""))


def test_registry_any_letter_case(tmp_path):
    p = write(tmp_path, stl_binary(CUBE), "CUBE.Stl")
    mesh = load_mesh_file(p, Warnings(), use_cache=False)
    assert mesh.triangle_count == 12 and mesh.source == str(p)


# ----------------------------------------------------------------------------- flat shading

def test_flat_shaded_cube(tmp_path):
    mesh = load(write(tmp_path, stl_binary(CUBE)))
    flat = flat_shaded(mesh)
    assert flat.vertex_count == 36 and flat.triangle_count == 12
    assert np.array_equal(flat.indices, np.arange(36, dtype=np.uint32).reshape(12, 3))
    assert np.array_equal(corners(flat), corners(mesh))
    fn = np.cross(CUBE[:, 1] - CUBE[:, 0], CUBE[:, 2] - CUBE[:, 0])
    fn /= np.linalg.norm(fn, axis=1, keepdims=True)
    assert np.allclose(flat.normals, np.repeat(fn, 3, axis=0), atol=1e-6)
    assert flat.groups == mesh.groups and flat.source == mesh.source


def test_flat_shaded_carries_attributes_and_groups():
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 0]], np.float32)
    uvs = np.array([[0, 0], [1, 0], [0, 1], [0.5, 0.5]], np.float32)
    col = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]], np.float32)
    idx = np.array([[0, 1, 2], [3, 2, 1]], np.uint32)
    groups = (MeshGroup("a", 0, 1), MeshGroup("b", 1, 1))
    m = MeshData(positions=pos, normals=np.zeros((4, 3), np.float32), uvs=uvs, indices=idx, colors=col,
                 groups=groups, tangents=np.ones((4, 4), np.float32))
    f = flat_shaded(m)
    flat_idx = idx.reshape(-1)
    assert np.array_equal(f.uvs, uvs[flat_idx]) and np.array_equal(f.colors, col[flat_idx])
    assert np.array_equal(f.positions, pos[flat_idx]) and f.groups == groups and f.tangents is None
    assert np.allclose(f.normals[:3], [[0, 0, 1]] * 3) and np.allclose(f.normals[3:], [[0, 0, -1]] * 3)


def test_flat_shaded_leaves_points_alone():
    pos = np.zeros((3, 3), np.float32)
    m = MeshData(positions=pos, normals=pos, uvs=np.zeros((3, 2), np.float32),
                 indices=np.arange(3, dtype=np.uint32)[:, None], mode="points")
    assert flat_shaded(m) is m
