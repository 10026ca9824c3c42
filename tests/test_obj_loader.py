"""OBJ/MTL loader behaviour on small files written by the tests themselves.

Expected values come from the geometry the tests write (shoelace areas, hand-worked normals,
per-corner attributes of arrays generated here), never from running the loader.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pytest

from ggl_cli.assets.meshdata import MeshGroup
from ggl_cli.assets.mtl import load_mtl, resolve_mtllib
from ggl_cli.assets.obj import load_obj
from ggl_cli.errors import AssetError, Warnings

HOSTILE = Path(__file__).parent / "hostile"


# ----------------------------------------------------------------------------- helpers

def write(tmp_path: Path, name: str, text: str | bytes) -> Path:
    p = tmp_path / name
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_bytes(text.encode("utf-8") if isinstance(text, str) else text)
    return p


def load(path: Path, strict: bool = False):
    w = Warnings(strict=strict)
    return load_obj(path, w), w


def corners(mesh, attr: str = "positions") -> np.ndarray:
    """(T, 3, k) attribute values at every triangle corner."""
    return getattr(mesh, attr)[mesh.indices]


def tri_areas(mesh) -> np.ndarray:
    P = corners(mesh).astype(np.float64)
    return np.linalg.norm(np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]), axis=1) / 2


def shoelace(xy: np.ndarray) -> float:
    x, y = xy[:, 0], xy[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def inside(pt: np.ndarray, poly: np.ndarray) -> bool:
    """Even-odd rule point in polygon (2D)."""
    x, y = pt
    c = False
    for (x1, y1), (x2, y2) in zip(poly, np.roll(poly, -1, axis=0)):
        if (y1 > y) != (y2 > y):
            xi = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
            if xi > x:
                c = not c
    return c


def assert_error(path: Path, line: int, fragment: str, strict: bool = False):
    with pytest.raises(AssetError) as ei:
        load_obj(path, Warnings(strict=strict))
    text = ei.value.format()
    assert text.startswith(f"{path}:{line}: "), text
    assert fragment.lower() in text.lower(), text
    return text


TRI = "v 0 0 0\nv 1 0 0\nv 0 1 0\n"


# ----------------------------------------------------------------------------- basics

def test_single_triangle(tmp_path):
    mesh, w = load(write(tmp_path, "t.obj", TRI + "f 1 2 3\n"))
    assert mesh.triangle_count == 1 and mesh.vertex_count == 3 and mesh.source_positions == 3
    np.testing.assert_array_equal(corners(mesh)[0], [[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    np.testing.assert_allclose(mesh.normals, [[0, 0, 1]] * 3, atol=1e-6)
    np.testing.assert_array_equal(mesh.uvs, np.zeros((3, 2)))
    assert mesh.groups == (MeshGroup(None, 0, 1),)
    assert mesh.materials == {} and mesh.colors is None and w.items == []
    assert mesh.positions.dtype == np.float32 and mesh.indices.dtype == np.uint32
    assert mesh.uvs.dtype == np.float32 and mesh.normals.dtype == np.float32


def test_quad_becomes_two_triangles_covering_it(tmp_path):
    mesh, _ = load(write(tmp_path, "q.obj", "v 0 0 0\nv 2 0 0\nv 2 2 0\nv 0 2 0\nf 1 2 3 4\n"))
    assert mesh.triangle_count == 2 and mesh.vertex_count == 4
    assert tri_areas(mesh).sum() == pytest.approx(4.0)
    P = corners(mesh).astype(np.float64)
    z = np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])[:, 2]
    assert (z > 0).all()                       # winding kept


def _rotation() -> np.ndarray:
    a, b = 0.7, -0.4
    rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    return ry @ rx


CONCAVE = {
    # a dart (concave quad): fanning from corner 0 would cover the notch
    "dart": [(0, 0), (2, 1), (4, 0), (2, 3)],
    # a notch in the bottom edge
    "notch": [(0, 0), (2, 2), (4, 0), (4, 4), (0, 4)],
    # a comb with two notches
    "comb": [(0, 0), (1, 2), (2, 0), (3, 2), (4, 0), (4, 4), (0, 4)],
    # a spiral-ish polygon with several reflex corners
    "hook": [(0, 0), (6, 0), (6, 6), (1, 6), (1, 2), (4, 2), (4, 4), (3, 4), (3, 3), (2, 3),
             (2, 5), (5, 5), (5, 1), (0, 1)],
}


@pytest.mark.parametrize("name", sorted(CONCAVE))
@pytest.mark.parametrize("reverse", [False, True])
def test_concave_polygon_triangles_stay_inside(tmp_path, name, reverse):
    xy = np.array(CONCAVE[name], float)
    if reverse:
        xy = xy[::-1]
    area = abs(shoelace(xy))
    R = _rotation()
    P3 = np.column_stack([xy, np.zeros(len(xy))]) @ R.T + [10, -3, 7]
    text = "".join(f"v {x:.17g} {y:.17g} {z:.17g}\n" for x, y, z in P3)
    text += "f " + " ".join(str(i + 1) for i in range(len(xy))) + "\n"
    mesh, _ = load(write(tmp_path, f"{name}.obj", text))
    assert mesh.triangle_count == len(xy) - 2
    assert tri_areas(mesh).sum() == pytest.approx(area, rel=1e-5)
    # back to the polygon's plane: every triangle inside, none flipped
    local = (corners(mesh).astype(np.float64) - [10, -3, 7]) @ R
    assert np.abs(local[:, :, 2]).max() < 1e-4
    sign = np.sign(shoelace(xy))
    for tri in local[:, :, :2]:
        assert np.sign(shoelace(tri)) == sign
        assert inside(tri.mean(axis=0), xy)


def test_convex_ngon_is_fanned_completely(tmp_path):
    k = 12
    ang = np.linspace(0, 2 * np.pi, k, endpoint=False)
    xy = np.column_stack([np.cos(ang), np.sin(ang)])
    text = "".join(f"v {x:.17g} {y:.17g} 0\n" for x, y in xy)
    text += "f " + " ".join(map(str, range(1, k + 1))) + "\n"
    mesh, _ = load(write(tmp_path, "ngon.obj", text))
    assert mesh.triangle_count == k - 2
    assert tri_areas(mesh).sum() == pytest.approx(shoelace(xy), rel=1e-6)


def test_negative_indices_are_relative_to_the_records_so_far(tmp_path):
    text = TRI + "f -3 -2 -1\nv 5 0 0\nv 6 0 0\nv 5 1 0\nf -3 -2 -1\n"
    mesh, _ = load(write(tmp_path, "neg.obj", text))
    P = corners(mesh)
    np.testing.assert_array_equal(P[0], [[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    np.testing.assert_array_equal(P[1], [[5, 0, 0], [6, 0, 0], [5, 1, 0]])


def test_negative_vt_and_vn_indices(tmp_path):
    text = (TRI + "vt 0.1 0.2\nvt 0.3 0.4\nvt 0.5 0.6\nvn 0 0 1\n"
            "f -3/-3/-1 -2/-2/-1 -1/-1/-1\n")
    mesh, _ = load(write(tmp_path, "negvt.obj", text))
    np.testing.assert_allclose(corners(mesh, "uvs")[0], [[0.1, 0.2], [0.3, 0.4], [0.5, 0.6]])


# ----------------------------------------------------------------------------- corner formats

def test_v_vt_corners_carry_their_uvs(tmp_path):
    text = TRI + "vt 0.25 0.5\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n"
    mesh, _ = load(write(tmp_path, "vt.obj", text))
    np.testing.assert_allclose(corners(mesh, "uvs")[0], [[0.25, 0.5], [1, 0], [0, 1]])


def test_v_vn_corners_use_file_normals_normalised(tmp_path):
    text = TRI + "vn 0 0 2\nvn 0 3 0\nf 1//1 2//2 3//1\n"
    mesh, _ = load(write(tmp_path, "vn.obj", text))
    np.testing.assert_allclose(corners(mesh, "normals")[0], [[0, 0, 1], [0, 1, 0], [0, 0, 1]],
                               atol=1e-6)


def test_v_vt_vn_and_three_component_vt(tmp_path):
    text = TRI + "vt 0.1 0.9 0.5\nvt 0.2 0.8 0.5\nvt 0.3 0.7 0\nvn 1 0 0\nf 1/1/1 2/2/1 3/3/1\n"
    mesh, _ = load(write(tmp_path, "vtvn.obj", text))
    np.testing.assert_allclose(corners(mesh, "uvs")[0], [[0.1, 0.9], [0.2, 0.8], [0.3, 0.7]])
    np.testing.assert_allclose(mesh.normals, [[1, 0, 0]] * mesh.vertex_count, atol=1e-6)


def test_one_component_vt_gets_v_zero(tmp_path):
    mesh, _ = load(write(tmp_path, "vt1.obj", TRI + "vt 0.5\nf 1/1 2/1 3/1\n"))
    np.testing.assert_allclose(mesh.uvs, [[0.5, 0]] * mesh.vertex_count)


def test_mixed_corner_formats_between_and_within_faces(tmp_path):
    text = ("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0.5 0.5\n"
            "f 1/1 2/1 3/1\nf 1 3 4\nf 1/1 3 4/1\n")
    mesh, _ = load(write(tmp_path, "mixed.obj", text))
    uv = corners(mesh, "uvs")
    np.testing.assert_allclose(uv[0], [[0.5, 0.5]] * 3)
    np.testing.assert_allclose(uv[1], [[0, 0]] * 3)
    np.testing.assert_allclose(uv[2], [[0.5, 0.5], [0, 0], [0.5, 0.5]])


def test_random_mesh_round_trip(tmp_path):
    """A generated mesh of triangles and quads: every corner keeps its v, vt and vn."""
    rng = np.random.default_rng(7)
    nv, nt, nn = 60, 45, 30
    P = rng.normal(size=(nv, 3))
    T = rng.random((nt, 2))
    N = rng.normal(size=(nn, 3))
    faces = []
    for _i in range(80):
        k = 3
        faces.append([(int(rng.integers(nv)), int(rng.integers(nt)), int(rng.integers(nn)))
                      for _ in range(k)])
    lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in P]
    lines += [f"vt {u:.17g} {v:.17g}" for u, v in T]
    lines += [f"vn {x:.17g} {y:.17g} {z:.17g}" for x, y, z in N]
    lines += ["f " + " ".join(f"{a + 1}/{b + 1}/{c + 1}" for a, b, c in f) for f in faces]
    mesh, _ = load(write(tmp_path, "rand.obj", "\n".join(lines) + "\n"))
    assert mesh.triangle_count == len(faces)
    f = np.array(faces)
    np.testing.assert_allclose(corners(mesh), P[f[:, :, 0]], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(corners(mesh, "uvs"), T[f[:, :, 1]], rtol=1e-6, atol=1e-6)
    Nu = N / np.linalg.norm(N, axis=1, keepdims=True)
    np.testing.assert_allclose(corners(mesh, "normals"), Nu[f[:, :, 2]], atol=1e-5)
    # each distinct (v, vt, vn) triple is one vertex
    assert mesh.vertex_count == len({tuple(c) for face in faces for c in face})


@pytest.mark.parametrize("fmt", ["%.6f", "%.3f", "%.9f", "%.1f"])
def test_fixed_decimal_numbers_parse_exactly(tmp_path, fmt):
    """Exporters write a fixed number of decimals; those take a fast integer path that must
    give the same value as parsing each number on its own."""
    rng = np.random.default_rng(3)
    P = rng.uniform(-5000, 5000, (300, 3))
    P[:10] = rng.uniform(-1, 1, (10, 3))
    T = rng.uniform(0, 1, (300, 2))
    vlines = ["v " + " ".join(fmt % x for x in p) for p in P]
    tlines = ["vt " + " ".join(fmt % x for x in q) for q in T]
    faces = rng.integers(1, 301, (100, 3))
    flines = ["f " + " ".join(f"{i}/{i}" for i in f) for f in faces]
    mesh, _ = load(write(tmp_path, "fx.obj", "\n".join(vlines + tlines + flines) + "\n"))
    want_p = np.array([[float(x) for x in ln.split()[1:]] for ln in vlines], np.float32)
    want_t = np.array([[float(x) for x in ln.split()[1:]] for ln in tlines], np.float32)
    np.testing.assert_array_equal(corners(mesh), want_p[faces - 1])
    np.testing.assert_array_equal(corners(mesh, "uvs"), want_t[faces - 1])


def test_stray_letters_in_fixed_decimal_numbers_are_errors(tmp_path):
    text = TRI + "vt 0.50t 0.20t\nf 1/1 2/1 3/1\n"
    assert_error(write(tmp_path, "st.obj", text), 4, "not a number")
    text = "v 0.50v 0.20 0.00\nv 1.00 0.00 0.00\nv 0.00 1.00 0.00\nf 1 2 3\n"
    assert_error(write(tmp_path, "sv.obj", text), 1, "not a number")


def test_shared_corners_merge_and_uv_seams_split(tmp_path):
    base = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\n"
    shared, _ = load(write(tmp_path, "a.obj", base + "f 1/1 2/2 3/3\nf 1/1 3/3 4/4\n"))
    assert shared.vertex_count == 4
    seam, _ = load(write(tmp_path, "b.obj", base + "f 1/1 2/2 3/3\nf 1/5 3/3 4/4\n"))
    assert seam.vertex_count == 5


# ----------------------------------------------------------------------------- normals

HINGE = ("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 -1\n")   # faces meet at 90 degrees along v1-v2


def _hinge(tmp_path, s1: str, s2: str, name: str):
    text = HINGE + (f"s {s1}\n" if s1 else "") + "f 1 2 3\n" + (f"s {s2}\n" if s2 else "") \
        + "f 2 1 4\n"
    return load(write(tmp_path, name, text))[0]


def test_smoothing_group_averages_normals_across_the_hinge(tmp_path):
    mesh = _hinge(tmp_path, "1", "1", "smooth.obj")
    assert mesh.vertex_count == 4
    by_pos = {tuple(p): n for p, n in zip(mesh.positions.tolist(), mesh.normals)}
    diag = np.array([0, -1, 1]) / np.sqrt(2)         # equal angles at both shared corners
    np.testing.assert_allclose(by_pos[(0, 0, 0)], diag, atol=1e-5)
    np.testing.assert_allclose(by_pos[(1, 0, 0)], diag, atol=1e-5)
    np.testing.assert_allclose(by_pos[(0, 1, 0)], [0, 0, 1], atol=1e-5)
    np.testing.assert_allclose(by_pos[(0, 0, -1)], [0, -1, 0], atol=1e-5)


@pytest.mark.parametrize("s1,s2", [("off", "off"), ("0", "0"), ("1", "2"), ("", "")])
def test_faceted_when_smoothing_is_off_or_groups_differ(tmp_path, s1, s2):
    mesh = _hinge(tmp_path, s1, s2, f"flat-{s1}-{s2}.obj")
    assert mesh.vertex_count == 6
    n = corners(mesh, "normals")
    np.testing.assert_allclose(n[0], [[0, 0, 1]] * 3, atol=1e-5)
    np.testing.assert_allclose(n[1], [[0, -1, 0]] * 3, atol=1e-5)


def test_without_s_records_gentle_bends_are_smooth(tmp_path):
    a = np.radians(10)
    text = (f"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 {-np.cos(a):.17g} {np.sin(a):.17g}\n"
            "f 1 2 3\nf 2 1 4\n")
    mesh, _ = load(write(tmp_path, "gentle.obj", text))
    assert mesh.vertex_count == 4


def test_cube_without_normals_gets_flat_axis_normals(tmp_path):
    text = ("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
            "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n")
    mesh, _ = load(write(tmp_path, "cube.obj", text))
    assert mesh.vertex_count == 24 and mesh.triangle_count == 12
    P = corners(mesh).astype(np.float64)
    face_n = np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])
    face_n /= np.linalg.norm(face_n, axis=1, keepdims=True)
    centre = P.mean(axis=1) - 0.5
    assert (np.einsum("ij,ij->i", face_n, centre) > 0).all()     # outward faces
    for t in range(12):
        for c in range(3):
            np.testing.assert_allclose(mesh.normals[mesh.indices[t, c]], face_n[t], atol=1e-5)


def test_generated_normals_are_unit_and_follow_winding(tmp_path):
    # a smooth cap: a fan of triangles around the pole of a shallow dome
    k = 16
    ang = np.linspace(0, 2 * np.pi, k, endpoint=False)
    ring = np.column_stack([np.cos(ang), np.sin(ang), np.full(k, -0.2)])
    text = "v 0 0 0.1\n" + "".join(f"v {x:.17g} {y:.17g} {z:.17g}\n" for x, y, z in ring)
    text += "s 1\n" + "".join(f"f 1 {i + 2} {(i + 1) % k + 2}\n" for i in range(k))
    mesh, _ = load(write(tmp_path, "dome.obj", text))
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-6)
    pole = [i for i, p in enumerate(mesh.positions.tolist()) if p == [0, 0, np.float32(0.1)]]
    np.testing.assert_allclose(mesh.normals[pole[0]], [0, 0, 1], atol=1e-5)
    assert (mesh.normals[:, 2] > 0).all()


# ----------------------------------------------------------------------------- text quirks

CLEAN = ("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
         "usemtl a b\nf 1/1 2/2 3/3 4/4\n")


def _same_mesh(a, b):
    for attr in ("positions", "normals", "uvs", "indices"):
        np.testing.assert_array_equal(getattr(a, attr), getattr(b, attr))
    assert a.groups == b.groups


@pytest.mark.parametrize("variant", [
    CLEAN.replace("\n", "\r\n"),
    CLEAN.replace(" ", "\t"),
    CLEAN.replace("\n", "   \n"),
    "  " + CLEAN.replace("\n", "\n   "),
    CLEAN.replace(" ", "  "),
    "# header\n\n" + CLEAN.replace("\n", " # trailing comment\n", 3),
    CLEAN.replace("f 1/1 2/2", "f 1/1 \\\n 2/2"),
    CLEAN.rstrip("\n"),
    CLEAN.replace("\n", "\r"),
])
def test_whitespace_comments_and_line_endings_do_not_matter(tmp_path, variant):
    ref, _ = load(write(tmp_path, "clean.obj", CLEAN))
    got, _w = load(write(tmp_path, "variant.obj", variant))
    _same_mesh(ref, got)
    assert got.groups[0].material == "a b"


def test_continuation_keeps_physical_line_numbers(tmp_path):
    text = "v 0 0 0\nv 1 0 \\\n0\nv 0 1 0\nf 1 2 3\nf 1 2 0\n"
    assert_error(write(tmp_path, "cont.obj", text), 6, "index 0")


def test_vertex_colours_and_w(tmp_path):
    text = ("v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nf 1 2 3\n"
            "v 5 0 0 0.5\nv 6 0 0 0.5\nv 5 1 0 0.5\nf 4 5 6\n")
    mesh, _ = load(write(tmp_path, "col.obj", text))
    P = corners(mesh)
    np.testing.assert_array_equal(P[1], [[5, 0, 0], [6, 0, 0], [5, 1, 0]])   # w dropped
    C = corners(mesh, "colors")
    np.testing.assert_allclose(C[0], np.eye(3))
    np.testing.assert_allclose(C[1], np.ones((3, 3)))          # no colour given -> white


def test_vertex_colours_0_255_are_scaled(tmp_path):
    mesh, _ = load(write(tmp_path, "c255.obj",
                         "v 0 0 0 255 0 0\nv 1 0 0 0 255 0\nv 0 1 0 0 0 51\nf 1 2 3\n"))
    np.testing.assert_allclose(corners(mesh, "colors")[0], [[1, 0, 0], [0, 1, 0], [0, 0, 0.2]],
                               atol=1e-6)


def test_latin1_names_are_text_not_binary(tmp_path):
    mesh, _ = load(write(tmp_path, "l1.obj", TRI.encode() + b"usemtl caf\xe9\nf 1 2 3\n"))
    assert mesh.groups[0].material == "caf\xe9"


# ----------------------------------------------------------------------------- materials

def test_triangles_are_grouped_by_material_in_order_of_first_use(tmp_path):
    text = ("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nv 3 0 0\nv 2 1 0\n"
            "v 4 0 0\nv 5 0 0\nv 4 1 0\nv 6 0 0\nv 7 0 0\nv 6 1 0\n"
            "f 1 2 3\nusemtl A\nf 4 5 6\nusemtl B\nf 7 8 9\nusemtl A\nf 10 11 12 \n")
    mesh, w = load(write(tmp_path, "m.obj", text))
    assert mesh.groups == (MeshGroup(None, 0, 1), MeshGroup("A", 1, 2), MeshGroup("B", 3, 1))
    xs = corners(mesh)[:, 0, 0]
    np.testing.assert_array_equal(xs, [0, 2, 6, 4])     # A's faces stay in file order
    assert set(mesh.materials) == {"A", "B"}           # undefined -> default materials
    assert any("not defined" in d.message for d in w.items)


def _mtl_scene(tmp_path, mtl_text: str, obj_extra: str = "usemtl m\n"):
    write(tmp_path, "scene.mtl", mtl_text)
    return write(tmp_path, "scene.obj", "mtllib scene.mtl\n" + TRI + obj_extra + "f 1 2 3\n")


def test_mtl_values_and_texture_options(tmp_path):
    write(tmp_path, "tex.png", b"png")
    write(tmp_path, "alpha.png", b"png")
    write(tmp_path, "rough.png", b"png")
    write(tmp_path, "n.png", b"png")
    path = _mtl_scene(tmp_path, (
        "# comment\nnewmtl m\nKa 0.1 0.2 0.3\nKd 0.4 0.5 0.6 # inline\nKs 1 1 1\nNs 77\n"
        "Ke 0.5 0 0\nd 0.8\nillum 1\n"
        "map_Kd -s 2 3 1 -o 0.5 0.25 -clamp on -bm 1.5 -blendu off -mm 0 1 -t 0 0 0 "
        "-texres 512 -imfchan r tex.png\nmap_d alpha.png\n"
        "Pr 0.5\nPm 0.1\naniso 0.3\nmap_Pr rough.png\nnorm n.png\nNi 1.5\nTf 1 1 1\n"))
    mesh, w = load(path)
    m = mesh.materials["m"]
    assert m.ambient == (0.1, 0.2, 0.3) and m.diffuse == (0.4, 0.5, 0.6)
    assert m.specular == (1, 1, 1) and m.shininess == 77 and m.emissive == (0.5, 0, 0)
    assert m.opacity == 0.8 and m.illum == 1
    assert m.texture == str((tmp_path / "tex.png").resolve())
    assert m.alpha_texture == str((tmp_path / "alpha.png").resolve())
    assert m.texture_scale == (2, 3) and m.texture_offset == (0.5, 0.25) and m.texture_clamp
    assert m.roughness == 0.5 and m.metallic == 0.1          # the PBR extension (shading: pbr)
    assert m.roughness_texture == str((tmp_path / "rough.png").resolve())
    assert m.normal_texture == str((tmp_path / "n.png").resolve())
    assert w.items == []                      # aniso, Ni, Tf: silently ignored


@pytest.mark.parametrize("lines,opacity", [
    ("Tr 0.25", 0.75), ("d 0.5\nTr 0.9", 0.5), ("Tr 0.9\nd 0.5", 0.5), ("Tr 1", 1.0),
    ("Tr 0", 1.0), ("d 0", 0.0), ("", 1.0),
])
def test_opacity_from_d_and_tr(tmp_path, lines, opacity):
    mesh, _ = load(_mtl_scene(tmp_path, f"newmtl m\nKd 1 1 1\n{lines}\n"))
    assert mesh.materials["m"].opacity == pytest.approx(opacity)


@pytest.mark.parametrize("ref,stored", [
    (".\\tex.png", "tex.png"),
    ("sub\\deep\\tex.png", "sub/deep/tex.png"),
    ("my texture 01.png", "my texture 01.png"),
    ("-s 2 2 my texture 01.png", "my texture 01.png"),
    ("C:\\Users\\someone\\tex.png", "tex.png"),
])
def test_texture_paths_relative_backslash_and_spaces(tmp_path, ref, stored):
    write(tmp_path / "lib", stored, b"png")
    write(tmp_path / "lib", "scene.mtl", f"newmtl m\nmap_Kd {ref}\n")
    obj = write(tmp_path, "scene.obj", "mtllib lib/scene.mtl\n" + TRI + "usemtl m\nf 1 2 3\n")
    mesh, w = load(obj)
    assert mesh.materials["m"].texture == str((tmp_path / "lib" / stored).resolve())
    assert w.items == []


def test_missing_texture_warns_and_falls_back_to_colour(tmp_path):
    path = _mtl_scene(tmp_path, "newmtl m\nKd 1 0 0\nmap_Kd nowhere.png\n")
    mesh, w = load(path)
    assert mesh.materials["m"].texture is None and mesh.materials["m"].diffuse == (1, 0, 0)
    [d] = w.items
    assert d.file == str(tmp_path / "scene.mtl") and d.line == 3 and "nowhere.png" in d.message
    with pytest.raises(AssetError) as ei:
        load(path, strict=True)
    assert ei.value.format().startswith(f"{tmp_path / 'scene.mtl'}:3: ")


def test_missing_mtl_warns_then_strict_fails(tmp_path):
    path = write(tmp_path, "x.obj", "mtllib gone.mtl\n" + TRI + "usemtl m\nf 1 2 3\n")
    mesh, w = load(path)
    assert [d.line for d in w.items] == [1] and "gone.mtl" in w.items[0].message
    assert mesh.materials["m"].texture is None            # default material
    assert mesh.groups[0].material == "m"
    with pytest.raises(AssetError) as ei:
        load(path, strict=True)
    assert ei.value.format().startswith(f"{path}:1: ")


def test_undefined_material_warns(tmp_path):
    mesh, w = load(_mtl_scene(tmp_path, "newmtl other\nKd 1 1 1\n", "usemtl m\n"))
    assert "m" in mesh.materials and "other" in mesh.materials
    assert len(w.items) == 1 and "'m'" in w.items[0].message


def test_mtllib_names_with_spaces_and_several_files(tmp_path):
    write(tmp_path, "my file.mtl", "newmtl a\nKd 1 0 0\n")
    write(tmp_path, "two.mtl", "newmtl b\nKd 0 1 0\n")
    write(tmp_path, "esc aped.mtl", "newmtl c\nKd 0 0 1\n")
    text = ("mtllib my file.mtl\nmtllib two.mtl esc\\ aped.mtl missing.mtl\n" + TRI +
            "usemtl a\nf 1 2 3\nusemtl b\nf 1 2 3\nusemtl c\nf 1 2 3\n")
    mesh, w = load(write(tmp_path, "sp.obj", text))
    assert mesh.materials["a"].diffuse == (1, 0, 0)
    assert mesh.materials["b"].diffuse == (0, 1, 0)
    assert mesh.materials["c"].diffuse == (0, 0, 1)
    assert [(d.line, "missing.mtl" in d.message) for d in w.items] == [(2, True)]


def test_resolve_mtllib_joins_unescaped_spaces_only_for_existing_files(tmp_path):
    write(tmp_path, "a b.mtl", "")
    got = resolve_mtllib(tmp_path, "x.mtl a b.mtl")
    assert got == [("x.mtl", None), ("a b.mtl", tmp_path / "a b.mtl")]


def test_broken_mtl_is_an_error_with_its_line(tmp_path):
    path = _mtl_scene(tmp_path, "newmtl m\nKd 1 x 0\n")
    with pytest.raises(AssetError) as ei:
        load(path)
    assert ei.value.format().startswith(f"{tmp_path / 'scene.mtl'}:2: ")


def test_load_mtl_directly_and_leading_whitespace(tmp_path):
    p = write(tmp_path, "ws.mtl", " newmtl  aa\n  Kd 0.5 0.5 0.5\n\tNs 10\n")
    mats = load_mtl(p, Warnings())
    assert set(mats) == {"aa"} and mats["aa"].diffuse == (0.5, 0.5, 0.5)
    assert mats["aa"].shininess == 10


# ----------------------------------------------------------------------------- l, p and other records

def test_line_and_point_records_warn_once(tmp_path):
    text = TRI + "l 1 2\nf 1 2 3\nl 2 3\np 1\np 2\nl 1 3\n"
    mesh, w = load(write(tmp_path, "lp.obj", text))
    assert mesh.triangle_count == 1
    assert len(w.items) == 1 and w.items[0].line == 4 and "5" in w.items[0].message


def test_object_group_and_ignored_records(tmp_path):
    text = ("o thing\ng a b\nmg 1\n" + TRI + "vp 0.5\ns 1\nf 1 2 3\n"
            "vw 0 0 1\nt crease 2/1/0 1 2 4.7\n")
    mesh, w = load(write(tmp_path, "og.obj", text))
    assert mesh.triangle_count == 1 and w.items == []


def test_unknown_record_after_data_warns(tmp_path):
    mesh, w = load(write(tmp_path, "unk.obj", TRI + "frobnicate 1 2\nf 1 2 3\n"))
    assert mesh.triangle_count == 1 and [d.line for d in w.items] == [4]


# ----------------------------------------------------------------------------- errors

@pytest.mark.parametrize("text,line,fragment", [
    (TRI + "f 1 2 0\n", 4, "index 0 is invalid"),
    (TRI + "f 1 2 4\n", 4, "out of range"),
    (TRI + "f -1 -2 -4\n", 4, "out of range"),
    (TRI + "vt 0 0\nf 1/1 2/2 3/1\n", 5, "out of range"),
    (TRI + "vn 0 0 1\nf 1//1 2//1 3//2\n", 5, "out of range"),
    ("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", 2, "finite"),
    ("v 0 0 0\nv 1 inf 0\nv 0 1 0\nf 1 2 3\n", 2, "finite"),
    ("v 0 0 0\nv 1 1e999 0\nv 0 1 0\nf 1 2 3\n", 2, "finite"),
    ("v 0 0 0\nv 1 0 abc\nv 0 1 0\nf 1 2 3\n", 2, "not a number"),
    (TRI + "vt 0 zz\nf 1 2 3\n", 4, "not a number"),
    (TRI + "f 1 2 x\n", 4, "bad face vertex"),
    (TRI + "f 1/2/3/4 2 3\n", 4, "bad face vertex"),
    (TRI + "f 1/ 2 3\n", 4, "bad face vertex"),
    (TRI + "f 1 - 3\n", 4, "bad face vertex"),
    (TRI + "f 1 2\n", 4, "at least 3"),
    (TRI + "f\n", 4, "truncated face"),
    ("v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n", 2, "expected 3, 4, 6 or 7"),
    ("v 0 0 0\nv\nv 0 1 0\nf 1 2 3\n", 2, "truncated vertex"),
    (TRI + "vn 1 0\nf 1 2 3\n", 4, "expected 3"),
    (TRI + "f 1 2 99999999999999999999999\n", 4, "out of range"),
    (TRI, 3, "no triangles"),
    ("", 1, "no triangles"),
    ("\n \n\t\n", 1, "no triangles"),
    ("# only a comment\n", 1, "no triangles"),
    ('{"vertices": [1, 2, 3]}\n', 1, "not an OBJ"),
    ("solid cube\n  facet normal 0 0 1\n", 1, "not an OBJ"),
])
def test_bad_files_are_asset_errors_with_file_and_line(tmp_path, text, line, fragment):
    assert_error(write(tmp_path, "bad.obj", text), line, fragment)


def test_binary_data_is_rejected(tmp_path):
    data = TRI.encode() + b"f 1 2 3\n\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR"
    # the NUL is on line 7: the PNG signature itself holds two line breaks
    assert_error(write(tmp_path, "bin.obj", data), 7, "binary")
    noise = bytes(range(1, 256)) * 4
    assert_error(write(tmp_path, "noise.obj", noise), 1, "binary")


def test_absurd_polygon_is_refused(tmp_path, monkeypatch):
    from ggl_cli.assets.obj import faces
    monkeypatch.setattr(faces, "MAX_FACE_CORNERS", 8)
    ring = "".join(f"v {np.cos(a):.17g} {np.sin(a):.17g} 0\n" for a in np.linspace(0, 6, 10))
    assert_error(write(tmp_path, "big.obj", ring + "f " + " ".join(map(str, range(1, 11)))),
                 11, "at most 8")


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(AssetError, match="not found"):
        load_obj(tmp_path / "nope.obj", Warnings())
    d = tmp_path / "dir.obj"
    d.mkdir()
    with pytest.raises(AssetError, match="directory"):
        load_obj(d, Warnings())


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root reads anything")
def test_unreadable_file(tmp_path):
    p = write(tmp_path, "locked.obj", TRI + "f 1 2 3\n")
    p.chmod(0)
    try:
        with pytest.raises(AssetError, match="cannot read"):
            load_obj(p, Warnings())
    finally:
        p.chmod(0o644)


# ----------------------------------------------------------------------------- hostile corpus

# file -> (line, fragment of the message)
HOSTILE_OBJ = {
    "empty.obj": (1, "no triangles"),
    "whitespace-only.obj": (1, "no triangles"),
    "comments-only.obj": (3, "no triangles"),
    "lines-only.obj": (5, "no triangles"),
    "truncated-face.obj": (4, "at least 3"),
    "truncated-vertex.obj": (3, "expected 3, 4, 6 or 7"),
    "truncated-record.obj": (2, "truncated vertex"),
    "index-zero.obj": (4, "index 0"),
    "index-out-of-range.obj": (4, "out of range"),
    "negative-out-of-range.obj": (4, "out of range"),
    "vt-out-of-range.obj": (5, "out of range"),
    "nan.obj": (2, "finite"),
    "inf.obj": (3, "finite"),
    "overflow-float.obj": (1, "finite"),
    "garbage-number.obj": (2, "not a number"),
    "garbage-face.obj": (4, "bad face vertex"),
    "too-many-slashes.obj": (4, "bad face vertex"),
    "absurd-index.obj": (4, "out of range"),
    "absurd-components.obj": (2, "expected 3, 4, 6 or 7"),
    "nul-bytes.obj": (3, "binary"),
    "binary-noise.obj": (2, "binary"),           # a byte 10 comes before the first NUL
    "png-renamed.obj": (3, "binary"),            # the signature holds \r\n and \n
    "json.obj": (1, "not an OBJ"),
    "html.obj": (1, "not an OBJ"),
    "ascii-stl.obj": (1, "not an OBJ"),
    "bad-mtl.obj": (2, "not a number"),          # the error is in bad-kd.mtl line 2
    "binary-mtl.obj": (3, "binary"),             # binary.mtl
    "nan-mtl.obj": (3, "finite"),                # nan.mtl
    "bad-option-mtl.obj": (2, "needs"),          # bad-option.mtl
    "not-mtl.obj": (1, "not an MTL"),            # not-mtl.mtl
}
HOSTILE_MTL = {"bad-mtl.obj": "bad-kd.mtl", "binary-mtl.obj": "binary.mtl",
               "nan-mtl.obj": "nan.mtl", "bad-option-mtl.obj": "bad-option.mtl",
               "not-mtl.obj": "not-mtl.mtl"}


def test_hostile_corpus_is_complete():
    objs = {p.name for p in HOSTILE.glob("*.obj")}
    assert objs == set(HOSTILE_OBJ)
    assert {p.name for p in HOSTILE.glob("*.mtl")} == set(HOSTILE_MTL.values())


@pytest.mark.parametrize("name", sorted(HOSTILE_OBJ))
def test_hostile_file(name):
    line, fragment = HOSTILE_OBJ[name]
    path = HOSTILE / name
    where = HOSTILE / HOSTILE_MTL[name] if name in HOSTILE_MTL else path
    try:
        load_obj(path, Warnings())
    except AssetError as e:
        text = e.format()
        assert text.startswith(f"{where}:{line}: "), text
        assert fragment.lower() in text.lower(), text
        assert re.match(r"^.+:\d+: \S", text)
    except Exception as e:          # anything else is a bug
        pytest.fail(f"{name}: {type(e).__name__}: {e}")
    else:
        pytest.fail(f"{name} was accepted")
