"""Per-vertex tangents (``ggl_cli.assets.tangents``): MikkTSpace-compatible, which way they point.

Two kinds of checks. Independent expectations written from the uv mapping alone: planes whose
uvs are an affine map of the plane's coordinates (so dP/du and dP/dv are known exactly), a
mirrored mapping (w = -1), the UV sphere and torus (tangent along the parametric direction of
u), unit length and orthogonality, degenerate input without NaN, and the convention with the
project's image rows (bitangent toward increasing v, which is the top row of the image file).
And a comparison with the MikkTSpace reference implementation (the ``pymikktspace`` binding of
Morten Mikkelsen's C code), corner by corner, on the built-in meshes and a real OBJ; those
tests skip where the binding is not installed (its sdist needs Cython < 3 to build).
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from conftest import shared_assets

from ggl_cli.assets.library import TANGENTS_PREFIX, AssetLibrary
from ggl_cli.assets.meshdata import MeshData
from ggl_cli.assets.primitives import builtin_mesh, plane, sphere, torus
from ggl_cli.assets.tangents import vertex_tangents


def tangents_of(mesh: MeshData) -> np.ndarray:
    return vertex_tangents(mesh.positions, mesh.normals, mesh.uvs, mesh.indices)


def bitangents(mesh: MeshData, t: np.ndarray) -> np.ndarray:
    """What the shader builds: ``w * cross(normal, tangent)``."""
    return t[:, 3:] * np.cross(mesh.normals, t[:, :3])


def degrees(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The angle between ``a`` and ``b`` row by row (float64, atan2: exact near 0 too)."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1)))


def assert_frame(mesh: MeshData, t: np.ndarray) -> None:
    """float32 (N, 4), finite, unit tangents orthogonal to the unit normals, w exactly +-1."""
    assert t.dtype == np.float32 and t.shape == (mesh.vertex_count, 4)
    assert np.isfinite(t).all()
    np.testing.assert_allclose(np.linalg.norm(t[:, :3], axis=1), 1.0, atol=1e-5)
    n = mesh.normals / np.linalg.norm(mesh.normals, axis=1, keepdims=True)
    assert np.abs(np.sum(n * t[:, :3], axis=1)).max() < 1e-5
    assert set(np.unique(t[:, 3])) <= {-1.0, 1.0}


def planar_mesh(uv_of: np.ndarray, rotation: np.ndarray | None = None, subdivisions: int = 3) -> MeshData:
    """The built-in XZ plane, its uvs replaced by ``uv_of @ (x, -z, 1)`` (a 2 x 3 affine map),
    the whole mesh turned by ``rotation``."""
    base = plane(subdivisions)
    a, b = base.positions[:, 0], -base.positions[:, 2]
    uv = (uv_of @ np.stack([a, b, np.ones_like(a)])).T.astype(np.float32)
    r = np.eye(3) if rotation is None else rotation
    return MeshData(positions=(base.positions @ r.T).astype(np.float32),
                    normals=(base.normals @ r.T).astype(np.float32), uvs=uv, indices=base.indices)


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


# --------------------------------------------------------------------- independent expectations

def test_plane_tangent_is_x_and_bitangent_points_to_increasing_v():
    # the built-in plane: u = x + 0.5, v = 0.5 - z, normal +Y; uv (0, 0) at the image's
    # bottom-left, so increasing v (toward -z) is toward the top row of the image file
    mesh = plane(4)
    t = tangents_of(mesh)
    assert_frame(mesh, t)
    np.testing.assert_allclose(t, np.tile([1.0, 0.0, 0.0, 1.0], (mesh.vertex_count, 1)), atol=1e-6)
    b = bitangents(mesh, t)
    np.testing.assert_allclose(b, np.tile([0.0, 0.0, -1.0], (mesh.vertex_count, 1)), atol=1e-6)
    top = mesh.positions[np.argmax(mesh.uvs[:, 1])]       # where v = 1: the image's top row
    bottom = mesh.positions[np.argmin(mesh.uvs[:, 1])]
    assert np.dot(top - bottom, b[0]) > 0


def test_quad_and_cube_faces_follow_their_uv_axes():
    quad = builtin_mesh("quad")                 # XY, normal +Z, u along +x, v along +y
    t = tangents_of(quad)
    np.testing.assert_allclose(t, np.tile([1.0, 0.0, 0.0, 1.0], (4, 1)), atol=1e-6)
    np.testing.assert_allclose(bitangents(quad, t), np.tile([0.0, 1.0, 0.0], (4, 1)), atol=1e-6)
    cube = builtin_mesh("cube")                 # per face, corners at uv (0,0) (1,0) (1,1) (0,1)
    t = tangents_of(cube)
    assert_frame(cube, t)
    face = cube.positions.reshape(6, 4, 3)
    np.testing.assert_allclose(t[:, :3], (face[:, 1] - face[:, 0]).repeat(4, 0), atol=1e-6)   # the u axis
    np.testing.assert_allclose(t[:, 3], 1.0)
    np.testing.assert_allclose(bitangents(cube, t), (face[:, 3] - face[:, 0]).repeat(4, 0), atol=1e-6)


@pytest.mark.parametrize("mirror", ["u", "v"])
def test_mirrored_uvs_give_w_minus_one(mirror):
    flip_u = mirror == "u"
    mesh = planar_mesh(np.array([[-1.0, 0.0, 1.0], [0.0, 1.0, 0.0]]) if flip_u else
                       np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 1.0]]))
    t = tangents_of(mesh)
    assert_frame(mesh, t)
    np.testing.assert_allclose(t[:, 3], -1.0)
    np.testing.assert_allclose(t[:, :3], np.tile([-1.0 if flip_u else 1.0, 0.0, 0.0], (mesh.vertex_count, 1)),
                               atol=1e-6)
    # the bitangent still points along increasing v: toward z = -0.5 unmirrored, +0.5 mirrored
    b = bitangents(mesh, t)
    np.testing.assert_allclose(b, np.tile([0.0, 0.0, -1.0 if flip_u else 1.0], (mesh.vertex_count, 1)),
                               atol=1e-6)


@pytest.mark.parametrize("seed", range(6))
def test_affine_uv_mapping_gives_the_rotated_tangent(seed):
    # uv = A (a, b) + c on a plane turned anywhere: dP/du and dP/dv are the columns of A^-1,
    # carried by the plane's axes; a shear is included, so dP/dv is not perpendicular to dP/du
    rng = np.random.default_rng(seed)
    angle = rng.uniform(-np.pi, np.pi)
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    lin = rot @ np.diag(rng.uniform(0.3, 4.0, 2)) @ np.array([[1.0, rng.uniform(-0.5, 0.5)], [0.0, 1.0]])
    if seed % 2:
        lin = lin @ np.diag([1.0, -1.0])                       # and mirrored
    r = random_rotation(rng)
    mesh = planar_mesh(np.column_stack([lin, rng.uniform(-2, 2, 2)]), r)
    t = tangents_of(mesh)
    assert_frame(mesh, t)
    inv = np.linalg.inv(lin)
    axes = r @ np.array([[1.0, 0.0], [0.0, 0.0], [0.0, -1.0]])  # plane coordinates (a, b) -> world
    dpdu, dpdv = axes @ inv[:, 0], axes @ inv[:, 1]
    expect = dpdu / np.linalg.norm(dpdu)
    assert degrees(t[:, :3], np.broadcast_to(expect, t[:, :3].shape)).max() < 1e-3
    w = 1.0 if np.linalg.det(lin) > 0 else -1.0
    np.testing.assert_allclose(t[:, 3], w)
    b = bitangents(mesh, t)
    assert (b @ dpdv > 0).all()                                 # toward increasing v


def test_uv_sphere_tangent_follows_the_longitude_direction():
    mesh = sphere(64, 32)
    t = tangents_of(mesh)
    assert_frame(mesh, t)
    phi = mesh.uvs[:, 0].astype(np.float64) * 2 * np.pi       # u = phi / 2 pi, v = 1 - theta / pi
    east = np.stack([np.cos(phi), np.zeros_like(phi), -np.sin(phi)], axis=1)   # d position / d phi
    rows = np.abs(mesh.normals[:, 1]) < np.cos(np.pi / 32) - 1e-3                # not the pole rows
    seam = rows & ((mesh.uvs[:, 0] == 0.0) | (mesh.uvs[:, 0] == 1.0))
    inner = rows & ~seam
    assert degrees(t[inner, :3], east[inner]).max() < 0.1
    # a seam vertex has its triangles on one side: its tangent leans half a segment (as MikkTSpace's)
    assert degrees(t[seam, :3], east[seam]).max() < 360 / 64 / 2 + 0.05
    np.testing.assert_allclose(t[:, 3], 1.0)
    north = bitangents(mesh, t)
    theta = np.pi * (1.0 - mesh.uvs[:, 1].astype(np.float64))
    up = -np.stack([np.cos(theta) * np.sin(phi), -np.sin(theta), np.cos(theta) * np.cos(phi)], axis=1)
    assert degrees(north[inner], up[inner]).max() < 0.1      # -d position / d theta: increasing v
    assert degrees(north[seam], up[seam]).max() < 360 / 64 / 2 + 0.05


def test_torus_tangent_follows_the_major_circle():
    mesh = torus()
    t = tangents_of(mesh)
    assert_frame(mesh, t)
    a = mesh.uvs[:, 0].astype(np.float64) * 2 * np.pi
    along = np.stack([np.cos(a), np.zeros_like(a), -np.sin(a)], axis=1)
    seam = (mesh.uvs[:, 0] == 0.0) | (mesh.uvs[:, 0] == 1.0)
    assert degrees(t[~seam, :3], along[~seam]).max() < 0.1
    assert degrees(t[seam, :3], along[seam]).max() < 360 / 64 / 2 + 0.05    # one-sided, as on the sphere
    np.testing.assert_allclose(t[:, 3], 1.0)


@pytest.mark.parametrize("name", ["cube", "sphere", "lowpoly_sphere", "plane", "quad", "cylinder", "cone", "torus"])
def test_builtin_meshes_get_unit_orthogonal_tangents(name):
    mesh = builtin_mesh(name)
    assert_frame(mesh, tangents_of(mesh))


def test_degenerate_uvs_and_geometry_give_no_nan():
    rng = np.random.default_rng(1)
    pos = rng.normal(size=(9, 3)).astype(np.float32)
    nrm = rng.normal(size=(9, 3)).astype(np.float32)
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    uv = rng.uniform(size=(9, 2)).astype(np.float32)
    uv[0:3] = 0.25                                   # triangle 0: every corner at one uv
    uv[3:6] = [[0, 0], [0.5, 0.5], [1, 1]]           # triangle 1: collinear uvs
    pos[7] = pos[6]                                  # triangle 2: two corners at one point
    idx = np.arange(9, dtype=np.uint32).reshape(3, 3)
    t = vertex_tangents(pos, nrm, uv, idx)
    mesh = MeshData(positions=pos, normals=nrm, uvs=uv, indices=idx)
    assert_frame(mesh, t)
    np.testing.assert_allclose(t[:, 3], 1.0)         # nothing to go by (MikkTSpace skips all three): w = +1


def test_vertices_without_a_usable_triangle_get_a_perpendicular_tangent():
    normals = np.array([[0, 1, 0], [1, 0, 0], [0, 0, -1], [0.6, 0.8, 0], [0, 0, 0]], np.float32)
    pos = np.zeros((5, 3), np.float32)
    t = vertex_tangents(pos, normals, np.zeros((5, 2), np.float32), np.zeros((0, 3), np.uint32))
    assert t.shape == (5, 4) and np.isfinite(t).all()
    np.testing.assert_allclose(np.linalg.norm(t[:, :3], axis=1), 1.0, atol=1e-6)
    assert np.abs(np.sum(normals * t[:, :3], axis=1)).max() < 1e-6
    np.testing.assert_allclose(t[:, 3], 1.0)
    assert vertex_tangents(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 2)), np.zeros((0, 3))).shape == (0, 4)


def test_the_larger_of_two_fans_gives_the_vertex_its_tangent():
    # vertex 0 is shared by two triangles with no edge in common (two fans, which MikkTSpace
    # would give a tangent each): A has 90 degrees there and u = x; B has 30 degrees and u = y
    # (its uvs are the plane turned by -90 degrees). The vertex takes A's tangent, unblended.
    c60, s60, c30, s30 = np.cos(np.pi / 3), np.sin(np.pi / 3), np.cos(np.pi / 6), np.sin(np.pi / 6)
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [c60, -s60, 0], [c30, -s30, 0]], np.float32)
    uv = pos[:, :2].copy()
    uv[3:] = np.stack([pos[3:, 1], -pos[3:, 0]], axis=1)
    nrm = np.tile([0, 0, 1], (5, 1)).astype(np.float32)
    t = vertex_tangents(pos, nrm, uv, np.array([[0, 1, 2], [0, 3, 4]], np.uint32))
    np.testing.assert_allclose(t[0], [1, 0, 0, 1], atol=1e-6)
    np.testing.assert_allclose(t[3], [0, 1, 0, 1], atol=1e-6)


def test_corners_of_one_fan_are_weighted_by_their_angle():
    # a closed fan around the origin on z = 0 with a curved uv map, so each triangle has its
    # own dP/du: the centre gets the corner-angle-weighted sum of the normalised dP/du
    ang = np.array([0.0, 1.0, 2.3, 3.5, 4.9])
    k = len(ang)
    ring = np.stack([np.cos(ang), np.sin(ang), np.zeros(k)], axis=1)
    pos = np.concatenate([[[0.0, 0.0, 0.0]], ring]).astype(np.float32)
    uv = pos[:, :2] * np.array([1.0, 0.5], np.float32) + np.float32(0.5)
    uv[:, 1] += 0.3 * pos[:, 0] ** 2
    idx = np.array([[0, 1 + i, 1 + (i + 1) % k] for i in range(k)], np.uint32)
    nrm = np.tile([0, 0, 1], (k + 1, 1)).astype(np.float32)
    t = vertex_tangents(pos, nrm, uv, idx)
    expect = np.zeros(3)
    for a, b, c in idx.astype(int):
        d1, d2 = pos[b] - pos[a], pos[c] - pos[a]
        t21, t31 = uv[b] - uv[a], uv[c] - uv[a]
        dpdu = (t31[1] * d1 - t21[1] * d2) * np.sign(t21[0] * t31[1] - t21[1] * t31[0])
        corner = np.arccos(np.dot(d1, d2) / np.linalg.norm(d1) / np.linalg.norm(d2))
        expect += corner * dpdu / np.linalg.norm(dpdu)
    blend = np.zeros(3)
    for a, b, c in idx.astype(int):                          # what plain area weighting would give
        d1, d2 = pos[b] - pos[a], pos[c] - pos[a]
        t21, t31 = uv[b] - uv[a], uv[c] - uv[a]
        blend += t31[1] * d1 - t21[1] * d2
    assert degrees(t[0, :3], expect) < 1e-3
    assert degrees(blend, expect) > 0.1                       # the weighting is what the test sees


def test_fifty_thousand_triangles_take_well_under_100_ms():
    mesh = sphere(200, 126)
    assert 49_000 <= mesh.triangle_count <= 51_000
    args = (mesh.positions, mesh.normals, mesh.uvs, mesh.indices)
    vertex_tangents(*args)
    best = float("inf")
    for _ in range(5):
        t0 = time.perf_counter()
        vertex_tangents(*args)
        best = min(best, time.perf_counter() - t0)
    assert best < 0.1, f"{best * 1e3:.1f} ms for {mesh.triangle_count} triangles"


def test_asset_library_serves_meshes_with_these_tangents():
    lib = AssetLibrary(use_disk_cache=False)
    mesh = lib.mesh(TANGENTS_PREFIX + "builtin:torus")
    assert mesh.tangents is not None
    np.testing.assert_array_equal(mesh.tangents, tangents_of(lib.mesh("builtin:torus")))


# --------------------------------------------------------------------- against MikkTSpace itself

def mikktspace_corners(mesh: MeshData) -> np.ndarray:
    """The reference's (3M, 4) tangents, one per corner (in index-buffer order).

    The mesh goes in unindexed, as MikkTSpace asks (it welds identical corners itself and
    returns a tangent per corner); the binding writes one result per index it is given."""
    mikktspace = pytest.importorskip("mikktspace", reason="pymikktspace is not installed")
    corners = mesh.indices.reshape(-1).astype(np.int64)
    out = mikktspace.gen_default(np.arange(len(corners), dtype=np.int64),
                                 np.ascontiguousarray(mesh.positions[corners], np.float32).ravel(),
                                 np.ascontiguousarray(mesh.normals[corners], np.float32).ravel(),
                                 np.ascontiguousarray(mesh.uvs[corners], np.float32).ravel())
    assert out is not None, "MikkTSpace failed"
    return np.asarray(out, np.float32).reshape(-1, 4)


def compare(mesh: MeshData) -> dict[str, float]:
    ref = mikktspace_corners(mesh)
    ours = tangents_of(mesh)[mesh.indices.reshape(-1)]
    err = degrees(ours[:, :3], ref[:, :3])
    # vertices the reference does not split: all their corners have one tangent and one w
    v = mesh.indices.reshape(-1)
    first = np.full(mesh.vertex_count, len(v))
    np.minimum.at(first, v, np.arange(len(v)))
    spread = np.zeros(mesh.vertex_count)
    np.maximum.at(spread, v, degrees(ref[:, :3], ref[first[v], :3])
                  + 180.0 * (ref[:, 3] != ref[first[v], 3]))
    whole = (spread[v] < 0.01)
    return {
        "within_2deg": float(np.mean(err < 2.0)),
        "same_w": float(np.mean(ours[:, 3] == ref[:, 3])),
        "max_err_unsplit": float(err[whole].max()) if whole.any() else 0.0,
        "same_w_unsplit": float(np.mean(ours[whole, 3] == ref[whole, 3])) if whole.any() else 1.0,
        "unsplit": float(np.mean(whole)),
    }


@pytest.mark.parametrize("name", ["sphere", "torus", "cube", "lowpoly_sphere", "plane", "quad", "cylinder"])
def test_builtin_meshes_match_mikktspace(name):
    r = compare(builtin_mesh(name))
    assert r["within_2deg"] == 1.0 and r["same_w"] == 1.0, r
    assert r["unsplit"] == 1.0 and r["max_err_unsplit"] < 0.05, r


def test_cone_matches_mikktspace_where_it_does_not_split():
    # the cone's apex is one vertex per side triangle, so the triangles around a bottom-rim
    # vertex share no edge: MikkTSpace gives each its own tangent (3.4 degrees apart), a vertex
    # has one here (the first of the tied pair)
    r = compare(builtin_mesh("cone"))
    assert r["same_w"] == 1.0 and r["max_err_unsplit"] < 0.05, r
    assert r["within_2deg"] > 0.8, r


@pytest.mark.parametrize("path", ["spot/spot_triangulated.obj", "spot/spot_quadrangulated.obj", "fuze/fuze.obj"])
def test_real_obj_matches_mikktspace(path):
    assets = shared_assets()
    lib = AssetLibrary(use_disk_cache=False)
    mesh = lib.mesh(lib.mesh_key(str(assets / path), assets))
    r = compare(mesh)
    # where MikkTSpace keeps one tangent per vertex, the same one; where it splits a vertex (a
    # mirrored sliver, fans meeting only at the vertex) the largest fan's, so the split-off
    # corners differ: under 1 % of them on these models
    assert r["max_err_unsplit"] < 0.1 and r["same_w_unsplit"] == 1.0, r
    assert r["within_2deg"] >= 0.99 and r["same_w"] >= 0.999, r
