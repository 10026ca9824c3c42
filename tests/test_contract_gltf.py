"""Checks of the numpy glTF reference (``contract_gltf.py``) itself, against the Khronos sample
models, trimesh and hand-computed values, so that the glTF render tests can trust it."""

from __future__ import annotations

import base64
import json
import struct

import contract_gltf as cg
import numpy as np
import pytest
from conftest import SHARED_ASSETS

SAMPLES = SHARED_ASSETS / "gltf-khronos-samples"


def sample_path(model: str, variant: str = "glTF") -> str:
    ext = ".glb" if variant == "glTF-Binary" else ".gltf"
    path = SAMPLES / model / variant / f"{model}{ext}"
    if not path.exists():
        pytest.skip(f"sample model missing: {path}")
    return str(path)


@pytest.fixture(scope="module")
def interpolation():
    return cg.read(sample_path("InterpolationTest"))


def canonical_triangles(tris: np.ndarray, decimals: int = 5) -> np.ndarray:
    """Triangles as a sorted array, each with its vertices sorted: comparable as sets."""
    t = np.round(np.asarray(tris, np.float64), decimals) + 0.0   # + 0.0: no -0.0
    t = np.array([sorted(map(tuple, tri)) for tri in t])
    return t[np.lexsort(t.reshape(len(t), -1).T[::-1])]


# --------------------------------------------------------------------------------------------
# Reading
# --------------------------------------------------------------------------------------------

def test_box_variants_decode_alike():
    variants = [cg.read(sample_path("Box", v)) for v in ("glTF", "glTF-Binary", "glTF-Embedded")]
    first = variants[0]
    assert len(first.accessors) == 3
    for other in variants[1:]:
        assert len(other.accessors) == len(first.accessors)
        for i in range(len(first.accessors)):
            np.testing.assert_array_equal(other.accessor(i), first.accessor(i))
        np.testing.assert_array_equal(cg.scene_triangles(other), cg.scene_triangles(first))
    pos = first.accessor(first.meshes[0]["primitives"][0]["attributes"]["POSITION"])
    assert pos.shape == (24, 3) and pos.dtype == np.float64
    np.testing.assert_array_equal(np.abs(pos), 0.5)
    idx = first.accessor(first.meshes[0]["primitives"][0]["indices"])
    assert idx.shape == (36,) and idx.dtype == np.int64 and idx.max() == 23


def test_box_matches_trimesh_scene():
    trimesh = pytest.importorskip("trimesh")
    path = sample_path("Box")
    scene = trimesh.load(path, force="scene")
    geom = scene.to_geometry() if hasattr(scene, "to_geometry") else scene.dump(concatenate=True)
    theirs = np.asarray(geom.vertices)[np.asarray(geom.faces)]
    g = cg.read(path)
    ours = cg.scene_triangles(g)
    assert ours.shape == theirs.shape == (12, 3, 3)
    np.testing.assert_allclose(canonical_triangles(ours), canonical_triangles(theirs), atol=1e-6)
    # the root node's matrix (Z-up to Y-up) is what makes them agree: raw POSITION does not
    raw = g.accessor(g.meshes[0]["primitives"][0]["attributes"]["POSITION"])
    world = cg.world_matrices(g)
    np.testing.assert_allclose(np.unique(np.round(cg._apply(world[1], raw), 6), axis=0),
                               np.unique(np.round(np.asarray(geom.vertices), 6), axis=0), atol=1e-6)
    assert not np.allclose(world[1], np.eye(4))


@pytest.mark.parametrize("model, variant", [("Box With Spaces", "glTF"), ("BoxAnimated", "glTF"),
                                            ("MultipleScenes", "glTF"), ("Cameras", "glTF"),
                                            ("TextureSettingsTest", "glTF"), ("AlphaBlendModeTest", "glTF-Binary")])
def test_static_scenes_match_trimesh(model, variant):
    # trimesh reads the default scene at rest (no animation, TRIANGLES only): the same triangles
    trimesh = pytest.importorskip("trimesh")
    path = sample_path(model, variant)
    geom = trimesh.load(path, force="scene", process=False).to_geometry()
    theirs = np.asarray(geom.vertices)[np.asarray(geom.faces)]
    ours = cg.scene_triangles(cg.read(path))
    assert ours.shape == theirs.shape
    np.testing.assert_allclose(canonical_triangles(ours, 4), canonical_triangles(theirs, 4), atol=2e-4)


def test_sparse_accessor_substitutes_values():
    g = cg.read(sample_path("SimpleSparseAccessor"))
    acc = g.accessors[1]
    dense = np.frombuffer(g.buffer_view(acc["bufferView"]), "<f4").reshape(-1, 3).astype(np.float64)
    sparse_idx = np.frombuffer(g.buffer_view(acc["sparse"]["indices"]["bufferView"]), "<u2")[:3]
    sparse_val = np.frombuffer(g.buffer_view(acc["sparse"]["values"]["bufferView"]), "<f4").reshape(-1, 3)
    pos = g.accessor(1)
    assert pos.shape == dense.shape == (14, 3)
    changed = np.any(pos != dense, axis=1)
    assert sorted(np.nonzero(changed)[0]) == sorted(sparse_idx.tolist()) == [8, 10, 12]
    np.testing.assert_array_equal(pos[sparse_idx], sparse_val)
    np.testing.assert_array_equal(pos[~changed], dense[~changed])
    np.testing.assert_array_equal(pos.max(0), acc["max"])   # the accessor's max is the sparse one
    assert dense.max(0)[1] < acc["max"][1]


def _synthetic(accessors, data: bytes, views) -> cg.Gltf:
    return cg.Gltf({"asset": {"version": "2.0"}, "accessors": accessors,
                    "bufferViews": [dict(buffer=0, **v) for v in views],
                    "buffers": [{"byteLength": len(data)}]}, [data])


def test_accessor_stride_normalized_and_matrix_padding():
    # interleaved: per vertex 3 floats + 4 normalized bytes + 2 normalized shorts = 20 bytes
    rows = [((1.0, 2.0, 3.0), (255, 0, 128, 51), (-32767, 16384)),
            ((4.0, 5.0, 6.0), (0, 255, 1, 102), (32767, -32768))]
    data = b"".join(struct.pack("<3f4B2h", *p, *c, *s) for p, c, s in rows)
    # MAT2 of signed bytes, normalized: each column padded to 4 bytes
    mat = struct.pack("<2b2x2b2x", 127, -127, 0, -128)
    g = _synthetic([
        dict(bufferView=0, byteOffset=0, componentType=5126, count=2, type="VEC3"),
        dict(bufferView=0, byteOffset=12, componentType=5121, normalized=True, count=2, type="VEC4"),
        dict(bufferView=0, byteOffset=16, componentType=5122, normalized=True, count=2, type="VEC2"),
        dict(bufferView=0, byteOffset=12, componentType=5121, count=2, type="VEC4"),
        dict(bufferView=1, componentType=5120, normalized=True, count=1, type="MAT2"),
        dict(componentType=5126, count=4, type="VEC3"),       # no bufferView: zeros
    ], data + mat, [dict(byteOffset=0, byteLength=len(data), byteStride=20),
                    dict(byteOffset=len(data), byteLength=len(mat))])
    np.testing.assert_array_equal(g.accessor(0), [[1, 2, 3], [4, 5, 6]])
    np.testing.assert_allclose(g.accessor(1), np.array([[255, 0, 128, 51], [0, 255, 1, 102]]) / 255.0)
    np.testing.assert_allclose(g.accessor(2), [[-1.0, 16384 / 32767], [1.0, -1.0]])   # -32768 clamps to -1
    np.testing.assert_array_equal(g.accessor(3), [[255, 0, 128, 51], [0, 255, 1, 102]])
    assert g.accessor(3).dtype == np.int64
    # column-major storage: column 0 = (127, -127), column 1 = (0, -128) -> m[row, col]
    np.testing.assert_allclose(g.accessor(4), [[[1.0, 0.0], [-1.0, -1.0]]])
    np.testing.assert_array_equal(g.accessor(5), np.zeros((4, 3)))


def test_data_uri_and_percent_encoded_uri(tmp_path):
    values = np.arange(9, dtype="<f4")
    doc = {"asset": {"version": "2.0"},
           "buffers": [{"uri": "my%20data.bin", "byteLength": 36},
                       {"uri": "data:application/gltf-buffer;base64," + base64.b64encode(values.tobytes()).decode(),
                        "byteLength": 36}],
           "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 1, "byteLength": 36}],
           "accessors": [{"bufferView": b, "componentType": 5126, "count": 3, "type": "VEC3"} for b in (0, 1)]}
    (tmp_path / "my data.bin").write_bytes(values[::-1].tobytes())
    (tmp_path / "a.gltf").write_text(json.dumps(doc))
    g = cg.read(tmp_path / "a.gltf")
    np.testing.assert_array_equal(g.accessor(0).reshape(-1), values[::-1])
    np.testing.assert_array_equal(g.accessor(1).reshape(-1), values)
    spaces = cg.read(sample_path("Box With Spaces"))          # a raw space in its buffer uri
    assert cg.scene_triangles(spaces).shape == (12, 3, 3)


def test_primitive_modes_and_scenes():
    np.testing.assert_array_equal(cg.triangle_indices(5, np.arange(6)),
                                  [[0, 1, 2], [1, 3, 2], [2, 3, 4], [3, 5, 4]])
    np.testing.assert_array_equal(cg.triangle_indices(6, [7, 1, 2, 3]), [[1, 2, 7], [2, 3, 7]])
    assert cg.triangle_indices(1, np.arange(6)).shape == (0, 3)
    g = cg.read(sample_path("MeshPrimitiveModes"))
    assert len(cg.scene_triangles(g)) == 18 // 3 + (6 - 2) + (8 - 2)   # points and lines draw no triangles
    assert cg.scene_triangles(cg.read(sample_path("TriangleWithoutIndices"))).shape == (1, 3, 3)
    multi = cg.read(sample_path("MultipleScenes"))
    assert multi.doc["scene"] == 1
    assert len(cg.scene_triangles(multi)) == len(cg.scene_triangles(multi, scene=1)) == 2
    assert len(cg.scene_triangles(multi, scene=0)) == 1


def test_gpu_instancing_expands_instances():
    g = cg.read(sample_path("SimpleInstancing"))
    tris = cg.scene_triangles(g)
    assert tris.shape == (125 * 12, 3, 3)
    inst = cg.instance_matrices(g, 0)
    attrs = g.nodes[0]["extensions"]["EXT_mesh_gpu_instancing"]["attributes"]
    # the unit cube's corner (0, 0, 0) lands on each instance's TRANSLATION
    np.testing.assert_allclose(inst[:, :3, 3], g.accessor(attrs["TRANSLATION"]))
    first = tris[:12].reshape(-1, 3)
    np.testing.assert_allclose(first.min(0), cg._apply(inst[0], g.accessor(1)).min(0))


# --------------------------------------------------------------------------------------------
# Animation sampling: InterpolationTest
# --------------------------------------------------------------------------------------------

def _channel(g, name):
    anim_index = next(i for i, a in enumerate(g.animations) if a["name"] == name)
    anim = g.animations[anim_index]
    ch = anim["channels"][0]
    sampler = anim["samplers"][ch["sampler"]]
    times = g.accessor(sampler["input"])
    out = g.accessor(sampler["output"])
    key = (ch["target"]["node"], ch["target"]["path"])
    if sampler["interpolation"] == "CUBICSPLINE":
        out = out.reshape(len(times), 3, -1)   # in-tangent, value, out-tangent
    return anim_index, key, times, out


def _at(g, anim_index, key, t):
    return cg.sample(g, anim_index, t)[key]


@pytest.mark.parametrize("name", [f"{i} {p}" for i in ("Step", "Linear", "CubicSpline")
                                  for p in ("Scale", "Rotation", "Translation")])
def test_interpolation_keys_are_hit(interpolation, name):
    g = interpolation
    a, key, times, out = _channel(g, name)
    values = out[:, 1] if out.ndim == 3 else out
    assert len(times) >= 5
    for t, v in zip(times, values):
        expect = cg.quat_normalize(v) if key[1] == "rotation" else v
        np.testing.assert_allclose(_at(g, a, key, t), expect, atol=1e-6)
    # outside the keys, t clamps
    np.testing.assert_allclose(_at(g, a, key, times[0] - 5.0), _at(g, a, key, times[0]), atol=1e-12)
    np.testing.assert_allclose(_at(g, a, key, times[-1] + 5.0), _at(g, a, key, times[-1]), atol=1e-12)


@pytest.mark.parametrize("path", ["Scale", "Rotation", "Translation"])
def test_interpolation_step_holds_the_earlier_key(interpolation, path):
    a, key, times, out = _channel(interpolation, f"Step {path}")
    for k in range(len(times) - 1):
        for s in (0.01, 0.5, 0.99):
            t = times[k] + s * (times[k + 1] - times[k])
            np.testing.assert_allclose(_at(interpolation, a, key, t), out[k], atol=1e-6)


@pytest.mark.parametrize("path", ["Scale", "Translation"])
def test_interpolation_linear_midpoints_are_averages(interpolation, path):
    a, key, times, out = _channel(interpolation, f"Linear {path}")
    for k in range(len(times) - 1):
        mid = 0.5 * (times[k] + times[k + 1])
        np.testing.assert_allclose(_at(interpolation, a, key, mid), 0.5 * (out[k] + out[k + 1]), atol=1e-6)
        quarter = times[k] + 0.25 * (times[k + 1] - times[k])
        np.testing.assert_allclose(_at(interpolation, a, key, quarter), 0.75 * out[k] + 0.25 * out[k + 1],
                                   atol=1e-6)


def test_interpolation_linear_rotation_is_slerp(interpolation):
    a, key, times, out = _channel(interpolation, "Linear Rotation")
    for k in range(len(times) - 1):
        q0, q1 = out[k], out[k + 1]
        assert np.dot(q0, q1) > 0
        mid = 0.5 * (times[k] + times[k + 1])
        # halfway along the arc between unit quaternions: the normalized sum
        np.testing.assert_allclose(_at(interpolation, a, key, mid), cg.quat_normalize(q0 + q1), atol=1e-6)
        # keys 45 degrees apart about z (quaternion angle 22.5 degrees): a quarter of the way = 5.625 degrees more
        quarter = times[k] + 0.25 * (times[k + 1] - times[k])
        half0 = np.arctan2(-q0[2], q0[3])
        half1 = np.arctan2(-q1[2], q1[3])
        h = half0 + 0.25 * (half1 - half0)
        np.testing.assert_allclose(_at(interpolation, a, key, quarter), [0, 0, -np.sin(h), np.cos(h)], atol=1e-6)


def test_slerp_takes_the_shorter_arc():
    q0 = np.array([0.0, 0.0, 0.0, 1.0])
    q1 = np.array([0.0, 0.0, np.sin(np.pi / 8), np.cos(np.pi / 8)])     # 45 degrees about z
    mid = cg.slerp(q0, q1, 0.5)
    np.testing.assert_allclose(mid, cg.quat_normalize(q0 + q1), atol=1e-12)
    np.testing.assert_allclose(cg.slerp(q0, -q1, 0.5), mid, atol=1e-12)     # -q1 is the same rotation
    np.testing.assert_allclose(cg.slerp(q0, q1, 0.0), q0, atol=1e-12)
    np.testing.assert_allclose(cg.slerp(q0, q1, 1.0), q1, atol=1e-12)
    assert abs(np.linalg.norm(cg.slerp(q0, q1, 0.3)) - 1.0) < 1e-12


@pytest.mark.parametrize("path", ["Scale", "Translation"])
def test_interpolation_cubic_hermite(interpolation, path):
    a, key, times, out = _channel(interpolation, f"CubicSpline {path}")
    in_tan, values, out_tan = out[:, 0], out[:, 1], out[:, 2]
    assert np.all(in_tan == 0) and np.all(out_tan == 0)
    for k in range(len(times) - 1):
        # zero tangents: h00(s) v0 + h01(s) v1 with h00(0.5) = 0.5, h00(0.25) = 27/32
        mid = 0.5 * (times[k] + times[k + 1])
        np.testing.assert_allclose(_at(interpolation, a, key, mid), 0.5 * (values[k] + values[k + 1]), atol=1e-6)
        quarter = times[k] + 0.25 * (times[k + 1] - times[k])
        np.testing.assert_allclose(_at(interpolation, a, key, quarter),
                                   27 / 32 * values[k] + 5 / 32 * values[k + 1], atol=1e-6)


def test_interpolation_cubic_rotation_uses_scaled_tangents(interpolation):
    a, key, times, out = _channel(interpolation, "CubicSpline Rotation")
    in_tan, values, out_tan = out[:, 0], out[:, 1], out[:, 2]
    assert np.any(out_tan[:-1] != 0)
    for k in range(len(times) - 1):
        td = times[k + 1] - times[k]
        mid = 0.5 * (times[k] + times[k + 1])
        # s = 1/2: h00 = h01 = 1/2, h10 = 1/8, h11 = -1/8; tangents times the key interval
        hand = 0.5 * values[k] + td / 8 * out_tan[k] + 0.5 * values[k + 1] - td / 8 * in_tan[k + 1]
        np.testing.assert_allclose(_at(interpolation, a, key, mid), hand / np.linalg.norm(hand), atol=1e-6)


def test_clip_time_and_duration(interpolation):
    assert cg.clip_time(2.5, 2.0, loop=True) == pytest.approx(0.5)
    assert cg.clip_time(-0.5, 2.0, loop=True) == pytest.approx(1.5)
    assert cg.clip_time(2.5, 2.0, loop=False) == 2.0
    assert cg.clip_time(-1.0, 2.0, loop=False) == 0.0
    assert cg.clip_time(3.0, 0.0) == 0.0
    a, _, times, _ = _channel(interpolation, "Step Scale")
    assert cg.animation_duration(interpolation, a) == pytest.approx(times[-1])


def test_animated_node_transform_reaches_world_matrix(interpolation):
    a, key, times, out = _channel(interpolation, "Linear Translation")
    node = key[0]
    world = cg.world_matrices(interpolation, None, cg.sample(interpolation, a, times[1]))
    np.testing.assert_allclose(world[node][:3, 3], out[1], atol=1e-6)
    rest = cg.world_matrices(interpolation)
    np.testing.assert_allclose(rest[node][:3, 3], interpolation.nodes[node]["translation"], atol=1e-6)


def test_local_matrix_trs_order_and_matrix():
    q = [0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)]                     # 90 degrees about z
    m = cg.local_matrix({"translation": [1, 2, 3], "rotation": q, "scale": [2, 1, 1]})
    # T * R * S: (1, 0, 0) -> scaled (2, 0, 0) -> rotated (0, 2, 0) -> translated (1, 4, 3)
    np.testing.assert_allclose(m @ [1, 0, 0, 1], [1, 4, 3, 1], atol=1e-12)
    np.testing.assert_allclose(cg.local_matrix({"translation": [1, 2, 3]}, {"translation": [5, 6, 7]})[:3, 3],
                               [5, 6, 7])
    column_major = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 7, 8, 9, 1]
    np.testing.assert_allclose(cg.local_matrix({"matrix": column_major})[:3, 3], [7, 8, 9])
    with pytest.raises(ValueError):
        cg.local_matrix({"matrix": column_major}, {"rotation": q})


# --------------------------------------------------------------------------------------------
# Skins
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("model", ["SimpleSkin", "RiggedSimple"])
def test_skin_bind_pose_and_motion(model):
    g = cg.read(sample_path(model))
    node = next(i for i, n in enumerate(g.nodes) if "skin" in n)
    prim = g.meshes[g.nodes[node]["mesh"]]["primitives"][0]
    pos = g.accessor(prim["attributes"]["POSITION"])
    _, weights = cg.skin_weights(g, prim)
    np.testing.assert_allclose(weights.sum(1), 1.0, atol=1e-6)
    # rest pose = bind pose: every joint matrix is one and the same rigid placement B, so
    # the skinned mesh is B @ POSITION (identity for SimpleSkin; Z_UP's matrix for RiggedSimple,
    # NOT the Cylinder node's own world matrix, which the spec says to ignore)
    rest = cg.world_matrices(g)
    jm = cg.joint_matrices(g, g.nodes[node]["skin"], rest)
    np.testing.assert_allclose(jm, np.broadcast_to(jm[0], jm.shape), atol=1e-5)
    bind = cg._apply(jm[0], pos)
    np.testing.assert_allclose(cg.skinned_positions(g, node, rest), bind, atol=1e-5)
    if model == "SimpleSkin":
        np.testing.assert_allclose(jm[0], np.eye(4), atol=1e-6)
    else:
        np.testing.assert_allclose(jm[0], rest[0], atol=1e-5)
        assert np.abs(cg._apply(rest[node], pos) - bind).max() > 1.0
    times = g.accessor(g.animations[0]["samplers"][0]["input"])
    # the first key: joint rotations (as good as) at rest
    first = cg.sample(g, 0, times[0])
    assert all(abs(abs(v[3]) - 1.0) < 1e-6 for (_, p), v in first.items() if p == "rotation")
    np.testing.assert_allclose(cg.skinned_positions(g, node, cg.world_matrices(g, None, first)), bind, atol=1e-4)
    # later (the key where a joint turns farthest): the mesh bends, finitely
    turn = [max(1.0 - abs(v[3]) for (_, p), v in cg.sample(g, 0, t).items() if p == "rotation") for t in times]
    t_bent = times[int(np.argmax(turn))]
    assert max(turn) > 0.04
    moved = cg.skinned_positions(g, node, cg.world_matrices(g, None, cg.sample(g, 0, t_bent)))
    assert np.all(np.isfinite(moved))
    assert np.abs(moved - bind).max() > 0.3
    assert np.abs(moved - bind).min() < 1e-4          # vertices bound to the root joint alone stay
    tris = cg.scene_triangles(g, t=t_bent)
    idx = g.accessor(prim["indices"])
    np.testing.assert_allclose(tris, moved[cg.triangle_indices(4, idx)], atol=1e-9)


def test_simple_skin_hand_computed():
    g = cg.read(sample_path("SimpleSkin"))
    # t = 1.0: skin joint 1 (node 2, at y = 1) is rotated +90 degrees about z, joint 0 stays;
    # a vertex bound only to joint 1 at (x, y) goes to (-(y - 1), 1 + x)
    joints, weights = cg.skin_weights(g, g.meshes[0]["primitives"][0])
    pos = g.accessor(1)
    world = cg.world_matrices(g, None, cg.sample(g, 0, 1.0))
    got = cg.skinned_positions(g, 0, world)
    w1 = np.where(joints == 1, weights, 0.0).sum(1)          # weight on the rotated joint
    rotated = np.stack([-(pos[:, 1] - 1.0), 1.0 + pos[:, 0], pos[:, 2]], axis=1)
    expect = (1.0 - w1)[:, None] * pos + w1[:, None] * rotated
    np.testing.assert_allclose(got, expect, atol=1e-5)


# --------------------------------------------------------------------------------------------
# Morph targets
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("model", ["AnimatedMorphCube", "SimpleMorph"])
def test_morph_targets(model):
    g = cg.read(sample_path(model))
    prim = g.meshes[0]["primitives"][0]
    base = g.accessor(prim["attributes"]["POSITION"])
    targets = [g.accessor(t["POSITION"]) for t in prim["targets"]]
    assert len(targets) == 2 and all(np.abs(t).max() > 0 for t in targets)
    np.testing.assert_array_equal(cg.morphed_positions(g, 0, 0, [0.0, 0.0]), base)
    np.testing.assert_array_equal(cg.morphed_positions(g, 0, 0, None), base)
    for i, target in enumerate(targets):
        w = np.eye(2)[i]
        np.testing.assert_allclose(cg.morphed_positions(g, 0, 0, w), base + target, atol=1e-12)
    np.testing.assert_allclose(cg.morphed_positions(g, 0, 0, [0.25, 0.5]),
                               base + 0.25 * targets[0] + 0.5 * targets[1], atol=1e-12)
    # where the weights come from: the animation, else node.weights, else mesh.weights, else 0
    mesh_weights = np.asarray(g.meshes[0].get("weights", [0.0, 0.0]))
    np.testing.assert_array_equal(cg.morph_weights(g, 0), mesh_weights)
    sampler = g.animations[0]["samplers"][0]
    times, out = g.accessor(sampler["input"]), g.accessor(sampler["output"]).reshape(-1, 2)
    k = len(times) // 3
    overrides = cg.sample(g, 0, times[k])
    np.testing.assert_allclose(cg.morph_weights(g, 0, overrides), out[k], atol=1e-12)
    mid = 0.5 * (times[k] + times[k + 1])
    np.testing.assert_allclose(cg.sample(g, 0, mid)[(0, "weights")], 0.5 * (out[k] + out[k + 1]), atol=1e-12)
    node_weights = cg.Gltf(dict(g.doc, nodes=[dict(g.nodes[0], weights=[0.75, 0.125])]), g.buffers)
    np.testing.assert_array_equal(cg.morph_weights(node_weights, 0), [0.75, 0.125])
    np.testing.assert_allclose(cg.morph_weights(node_weights, 0, overrides), out[k], atol=1e-12)
    # and the scene's triangles carry them
    world = cg.world_matrices(g)[0]
    morphed = cg._apply(world, cg.morphed_positions(g, 0, 0, out[k]))
    np.testing.assert_allclose(cg.scene_triangles(g, t=times[k]),
                               morphed[cg.triangle_indices(4, g.accessor(prim["indices"]))], atol=1e-9)


# --------------------------------------------------------------------------------------------
# The rasteriser
# --------------------------------------------------------------------------------------------

def test_rasteriser_half_triangle_pixel_count():
    w = h = 64
    tri = np.array([[[-1, -1, 0], [1, -1, 0], [-1, 1, 0]]], float)   # NDC = world (identity matrices)
    img = cg.silhouette(tri, np.eye(4), np.eye(4), w, h)
    assert img.shape == (h, w) and img.dtype == bool
    area = w * h / 2
    ring = w + h + np.hypot(w, h)                                   # pixels along the boundary
    assert abs(img.sum() - area) <= ring
    # exactly: centre (c + 1/2, r + 1/2) with r counted from the top is inside when c <= r
    r, c = np.mgrid[0:h, 0:w]
    np.testing.assert_array_equal(img, c <= r)
    # either winding
    np.testing.assert_array_equal(cg.silhouette(tri[:, ::-1], np.eye(4), np.eye(4), w, h), img)


def test_rasteriser_row_zero_is_top():
    up = np.array([[[-0.5, 0.2, 0], [0.5, 0.2, 0], [0.0, 0.9, 0]]], float)
    img = cg.silhouette(up, np.eye(4), np.eye(4), 32, 32)
    rows = np.nonzero(img.any(1))[0]
    assert len(rows) and rows.max() < 16
    # and through a camera: +y (up) stays at the top
    view = cg.look_at([0, 0, 3], [0, 0, 0], [0, 1, 0])
    img = cg.silhouette(up, view, cg.perspective(60, 1.0, 0.1, 10), 32, 32)
    rows = np.nonzero(img.any(1))[0]
    assert len(rows) and rows.max() < 16
    cols = np.nonzero(img.any(0))[0]
    assert cols.min() + cols.max() == 31          # symmetric about the centre column


def test_rasteriser_unit_quad_head_on():
    quad = np.array([[[-0.5, -0.5, 0], [0.5, -0.5, 0], [0.5, 0.5, 0]],
                     [[-0.5, -0.5, 0], [0.5, 0.5, 0], [-0.5, 0.5, 0]]], float)
    view = cg.look_at([0, 0, 2], [0, 0, 0], [0, 1, 0])
    proj = cg.perspective(90.0, 1.0, 0.1, 100.0)
    # tan(45) = 1: at distance 2 the view spans [-2, 2], so the quad covers the middle quarter
    img = cg.silhouette(quad, view, proj, 128, 128)
    expect = np.zeros((128, 128), bool)
    expect[48:80, 48:80] = True
    np.testing.assert_array_equal(img, expect)
    # a wider image (aspect 2) keeps it square in pixels
    img = cg.silhouette(quad, view, cg.perspective(90.0, 2.0, 0.1, 100.0), 256, 128)
    expect = np.zeros((128, 256), bool)
    expect[48:80, 112:144] = True
    np.testing.assert_array_equal(img, expect)
    # orthographic: half-extent 1 -> the quad covers the middle half
    img = cg.silhouette(quad, view, cg.orthographic(1.0, 1.0, 0.1, 100.0), 64, 64)
    assert img.sum() == 32 * 32 and img[16:48, 16:48].all()


def test_rasteriser_near_and_far():
    quad = np.array([[[-0.5, -0.5, 0], [0.5, -0.5, 0], [0.5, 0.5, 0]]], float)
    proj = cg.perspective(90.0, 1.0, 0.1, 100.0)
    behind = cg.look_at([0, 0, -2], [0, 0, -4], [0, 1, 0])          # looking away
    assert not cg.silhouette(quad, behind, proj, 32, 32).any()
    too_far = cg.look_at([0, 0, 200], [0, 0, 0], [0, 1, 0])
    assert not cg.silhouette(quad, too_far, proj, 32, 32).any()
    crossing = cg.look_at([0, 0, 0.05], [0, 0, 0], [0, 1, 0])        # the triangle pokes through near
    big = np.array([[[-5, -5, 0], [5, -5, 0], [0, 5, 0.5]]], float)
    assert not cg.silhouette(big, crossing, proj, 32, 32).any()
    assert cg.silhouette(np.zeros((0, 3, 3)), crossing, proj, 32, 32).shape == (32, 32)


def test_rasteriser_box_silhouette():
    g = cg.read(sample_path("Box"))
    tris = cg.scene_triangles(g)
    view = cg.look_at([0, 0, 3], [0, 0, 0], [0, 1, 0])
    img = cg.silhouette(tris, view, cg.perspective(45.0, 1.0, 0.1, 10.0), 100, 100)
    # the front face z = 0.5 at distance 2.5: half size 0.5 / 2.5 / tan(22.5 deg) of the half width
    half = 0.5 / 2.5 / np.tan(np.radians(22.5)) * 50
    rows, cols = np.nonzero(img.any(1))[0], np.nonzero(img.any(0))[0]
    assert abs((rows.max() - rows.min() + 1) - 2 * half) <= 2
    assert abs((cols.max() - cols.min() + 1) - 2 * half) <= 2
    assert abs(img.sum() - (2 * half) ** 2) <= 8 * half
