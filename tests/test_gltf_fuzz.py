"""Property tests (seeded: ``derandomize=True``): mutated glTF / GLB files -- bytes flipped,
truncated and spliced, or JSON values replaced with random ones at random keys -- load as a
Document or fail with an AssetError naming the file; never another exception. Documents
that load are sane (indices in range, parents consistent)."""

from __future__ import annotations

import importlib.util
import json
import struct
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from test_gltf_loader import SAMPLES, GltfMaker, _draco_gltf, _meshopt_gltf, glb_bytes

from ggl_cli.assets.gltf import load_gltf
from ggl_cli.assets.gltf.document import Document
from ggl_cli.errors import AssetError, Warnings

pytestmark = pytest.mark.slow

SETTINGS = settings(derandomize=True, max_examples=200, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def rich_maker() -> GltfMaker:
    """One small file using most of what the loader decodes."""
    m = GltfMaker()
    inter = np.zeros(4, [("p", "<f4", 3), ("uv", "<u2", 2)])
    inter["p"] = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]
    inter["uv"] = [[0, 0], [65535, 0], [0, 65535], [65535, 65535]]
    v = m.view(inter.tobytes(), stride=16)
    pos = m.accessor(ctype=5126, type_="VEC3", count=4, view=v)
    uv = m.accessor(ctype=5123, type_="VEC2", count=4, view=v, offset=12, normalized=True)
    nrm = m.accessor(np.tile(np.array([0, 0, 127], np.int8), (4, 1)), normalized=True)
    col = m.accessor(np.full((4, 4), 200, np.uint8), normalized=True)
    jts = m.accessor(np.array([[0, 1, 0, 0]] * 4, np.uint8))
    wts = m.accessor(np.array([[0.5, 0.5, 0, 0]] * 4, np.float32))
    idx = m.accessor(np.array([0, 1, 2, 2, 1, 3], np.uint8))
    si = m.view(np.array([1, 3], np.uint16).tobytes())
    sv = m.view(np.array([[0, 0, 1], [0, 0, 2]], np.float32).tobytes())
    tgt = m.accessor(ctype=5126, type_="VEC3", count=4, sparse={
        "count": 2, "indices": {"bufferView": si, "componentType": 5123}, "values": {"bufferView": sv}})
    m.mesh({"POSITION": pos, "TEXCOORD_0": uv, "NORMAL": nrm, "COLOR_0": col, "JOINTS_0": jts, "WEIGHTS_0": wts},
           idx, material=0, targets=[{"POSITION": tgt}])
    m.doc["meshes"][0]["weights"] = [0.0]
    times = m.accessor(np.array([0, 0.5, 1], np.float32))
    rot = m.accessor(np.array([[0, 0, 0, 32767]] * 3, np.int16), normalized=True)
    mw = m.accessor(np.array([0, 1, 0], np.float32))
    ibm = m.accessor(np.tile(np.eye(4, dtype=np.float32).reshape(1, 16), (2, 1)))
    it = m.accessor(np.array([[0, 0, 0], [2, 0, 0]], np.float32))
    m.doc["nodes"][0].update(skin=0, name="body")
    m.doc["nodes"] += [{"name": "root", "children": [2], "translation": [0, 1, 0]},
                       {"name": "tip", "rotation": [0, 0, 0, 1], "camera": 0,
                        "extensions": {"KHR_lights_punctual": {"light": 0}}},
                       {"mesh": 0, "matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1],
                        "extensions": {"EXT_mesh_gpu_instancing": {"attributes": {"TRANSLATION": it}}}}]
    m.doc["scenes"][0]["nodes"] += [1, 3]
    m.doc["skins"] = [{"joints": [1, 2], "inverseBindMatrices": ibm, "skeleton": 1}]
    m.doc["animations"] = [{"samplers": [{"input": times, "output": rot, "interpolation": "STEP"},
                                         {"input": times, "output": mw}],
                            "channels": [{"sampler": 0, "target": {"node": 2, "path": "rotation"}},
                                         {"sampler": 1, "target": {"node": 0, "path": "weights"}}]}]
    m.doc["cameras"] = [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1, "zfar": 50}}]
    m.doc["extensions"] = {"KHR_lights_punctual": {"lights": [{"type": "spot", "spot": {"outerConeAngle": 0.6}}]}}
    m.doc["images"] = [{"bufferView": m.view(b"\x89PNG\r\n\x1a\n1234"), "mimeType": "image/png"}]
    m.doc["samplers"] = [{"wrapS": 33648, "magFilter": 9729}]
    m.doc["textures"] = [{"source": 0, "sampler": 0}]
    m.doc["materials"] = [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "extensions": {
        "KHR_texture_transform": {"offset": [0.5, 0], "rotation": 0.1}}}}, "alphaMode": "MASK",
        "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 2}}}]
    m.doc["extensionsUsed"] = ["KHR_texture_transform", "KHR_lights_punctual", "EXT_mesh_gpu_instancing",
                               "KHR_materials_emissive_strength"]
    return m


@pytest.fixture(scope="module")
def bases(tmp_path_factory) -> dict[str, Any]:
    """The valid starting points: (JSON, BIN) each, checked to load."""
    folder = tmp_path_factory.mktemp("bases")
    out: dict[str, Any] = {}
    rich = rich_maker()
    out["rich"] = (rich.finish(), bytes(rich.bin))
    tri = GltfMaker()
    tri.triangle()
    out["triangle"] = (tri.finish(), bytes(tri.bin))
    box = SAMPLES / "Box" / "glTF-Binary" / "Box.glb"
    if box.exists():
        out["box"] = _read_glb(box)
    # compressed primitives / bufferViews, when their decoders are installed: the decoders get hostile bytes too
    if importlib.util.find_spec("DracoPy") is not None:
        out["draco"] = _read_glb(_draco_gltf(folder, fallback=False)[0])
    if importlib.util.find_spec("meshopt") is not None:
        (folder / "mo").mkdir()
        out["meshopt"] = _read_glb(_meshopt_gltf(folder / "mo", with_fallback=False)[0])
    for name, (doc, binary) in out.items():
        p = folder / f"{name}.glb"
        p.write_bytes(glb_bytes(doc, binary))
        load_gltf(p, Warnings())
    return out


def _read_glb(p: Path) -> tuple[dict, bytes]:
    data = p.read_bytes()
    jlen = struct.unpack_from("<I", data, 12)[0]
    return json.loads(data[20:20 + jlen]), data[28 + jlen:]


def check_outcome(path: Path) -> None:
    try:
        doc = load_gltf(path, Warnings())
    except AssetError as e:
        event("rejected")
        assert e.format().startswith(str(path)) and e.diagnostics[0].message
        return
    event("loaded")
    sane(doc)


def sane(doc: Document) -> None:
    n = len(doc.nodes)
    assert len(doc.parents) == n
    for k, node in enumerate(doc.nodes):
        for c in node.children:
            assert doc.parents[c] == k
    for mesh in doc.meshes:
        for p in mesh.primitives:
            nv = len(p.positions)
            assert p.positions.shape == (nv, 3) and np.isfinite(p.positions).all()
            if p.indices is not None and p.indices.size:
                assert int(p.indices.max()) < nv
            for arr in (p.normals, p.uv0, p.colors, p.joints, p.weights):
                assert arr is None or len(arr) == nv
    for a in doc.animations:
        for s in a.samplers:
            assert s.input.ndim == 1 and (s.input >= 0).all()


# ---------------------------------------------------------------------------- byte mutations

byte_op = st.one_of(
    st.tuples(st.just("set"), st.integers(0, 10 ** 6), st.integers(0, 255)),
    st.tuples(st.just("truncate"), st.integers(0, 10 ** 6), st.just(0)),
    st.tuples(st.just("insert"), st.integers(0, 10 ** 6), st.binary(min_size=1, max_size=16)),
    st.tuples(st.just("dup"), st.integers(0, 10 ** 6), st.integers(1, 64)),
    st.tuples(st.just("int"), st.integers(0, 10 ** 6), st.sampled_from([0, 1, 3, 0xFFFFFFFF, 0x7FFFFFFF, 2 ** 20])),
    st.tuples(st.just("tail"), st.integers(0, 10 ** 6), st.integers(0, 255)),     # in the BIN chunk, mostly
)


def apply_bytes(data: bytes, ops: list[tuple]) -> bytes:
    b = bytearray(data)
    for op, pos, arg in ops:
        if not b:
            break
        i = pos % len(b)
        if op == "set":
            b[i] = arg
        elif op == "truncate":
            del b[i:]
        elif op == "insert":
            b[i:i] = arg
        elif op == "dup":
            b[i:i] = b[i:i + arg]
        elif op == "tail":
            b[len(b) - 1 - pos % max(1, len(b) // 3)] = arg
        elif op == "int":                               # a 4-byte field (lengths, counts) rewritten
            i -= i % 4
            b[i:i + 4] = struct.pack("<I", arg)
    return bytes(b)


@SETTINGS
@given(data=st.data(), ops=st.lists(byte_op, min_size=1, max_size=6))
def test_mutated_bytes_load_or_fail_cleanly(tmp_path_factory, bases, data, ops):
    name = data.draw(st.sampled_from(sorted(bases)))
    doc, binary = bases[name]
    as_gltf = data.draw(st.booleans())
    folder = tmp_path_factory.mktemp("bytes")
    if as_gltf:                                         # the JSON text itself mutated, BIN beside it
        (folder / "m.bin").write_bytes(binary)
        d = json.loads(json.dumps(doc))
        if d.get("buffers"):
            d["buffers"][0]["uri"] = "m.bin"
        raw = json.dumps(d, indent=data.draw(st.sampled_from([None, 1]))).encode()
        path = folder / "m.gltf"
    else:
        raw = glb_bytes(doc, binary)
        path = folder / "m.glb"
    path.write_bytes(apply_bytes(raw, ops))
    check_outcome(path)


# ---------------------------------------------------------------------------- JSON mutations

scalars = st.one_of(
    st.sampled_from([0, 1, -1, 2, 3, 4, 5121, 5126, 34962, 10497, 2 ** 31, 2 ** 32 + 1, 2 ** 64, -(2 ** 63), 10 ** 40]),
    st.integers(-5, 300),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.5, -0.0, 1e308, 1e-320, 3.0]),
    st.sampled_from(["", "x", "VEC3", "MAT3", "SCALAR", "BLEND", "CUBICSPLINE", "weights", "pointer", "data:,",
                     "data:application/octet-stream;base64,AAAA", "/dev/zero", "../m.bin", "http://x/y", "%00",
                     "KHR_draco_mesh_compression", "EXT_meshopt_compression", "\ud800"]),
    st.booleans(),
    st.none(),
)
values = st.recursive(scalars, lambda kids: st.one_of(st.lists(kids, max_size=4),
                                                      st.dictionaries(st.sampled_from(
                                                          ["bufferView", "count", "index", "nodes", "attributes",
                                                           "POSITION", "children", "byteLength", "uri", "type"]),
                                                          kids, max_size=3)),
                      max_leaves=6)


def containers(doc: Any, path: tuple = ()) -> list[tuple]:
    """Every (path, container) in the JSON, iteratively."""
    out = []
    stack = [(path, doc)]
    while stack:
        p, v = stack.pop()
        if isinstance(v, dict):
            out.append((p, v))
            stack.extend((p + (k,), x) for k, x in v.items())
        elif isinstance(v, list):
            out.append((p, v))
            stack.extend((p + (i,), x) for i, x in enumerate(v))
    return out


@SETTINGS
@given(data=st.data())
def test_mutated_json_loads_or_fails_cleanly(tmp_path_factory, bases, data):
    name = data.draw(st.sampled_from(sorted(bases)))
    doc, binary = bases[name]
    doc = json.loads(json.dumps(doc))
    for _ in range(data.draw(st.integers(1, 4))):
        places = containers(doc)
        _, c = places[data.draw(st.integers(0, len(places) - 1))]
        action = data.draw(st.sampled_from(["set", "set", "set", "delete", "append"]))
        if isinstance(c, dict):
            keys = sorted(c) + ["extensions", "sparse", "byteStride", "normalized", "matrix", "scene", "mode"]
            key = data.draw(st.sampled_from(keys))
            if action == "delete":
                c.pop(key, None)
            else:
                c[key] = data.draw(values)
        elif isinstance(c, list):
            if action == "append" or not c:
                c.append(data.draw(values))
            elif action == "delete":
                c.pop(data.draw(st.integers(0, len(c) - 1)))
            else:
                c[data.draw(st.integers(0, len(c) - 1))] = data.draw(values)
    folder = tmp_path_factory.mktemp("json")
    text = json.dumps(doc, allow_nan=True).encode("utf-8", "surrogatepass")
    if data.draw(st.booleans()):
        path = folder / "m.glb"
        path.write_bytes(_glb_raw(text, binary))
    else:
        (folder / "m.bin").write_bytes(binary)
        if isinstance(doc.get("buffers"), list) and doc["buffers"] and isinstance(doc["buffers"][0], dict) \
                and "uri" not in doc["buffers"][0]:
            doc["buffers"][0]["uri"] = "m.bin"
            text = json.dumps(doc, allow_nan=True).encode("utf-8", "surrogatepass")
        path = folder / "m.gltf"
        path.write_bytes(text)
    check_outcome(path)


def _glb_raw(j: bytes, binary: bytes) -> bytes:
    j += b" " * (-len(j) % 4)
    binary = binary + b"\0" * (-len(binary) % 4)
    chunks = struct.pack("<II", len(j), 0x4E4F534A) + j + struct.pack("<II", len(binary), 0x004E4942) + binary
    return struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks


def test_the_rich_base_exercises_the_decoder(tmp_path, bases):
    """The fuzzed starting point loads and uses what the mutations should reach."""
    doc, binary = bases["rich"]
    p = tmp_path / "rich.glb"
    p.write_bytes(glb_bytes(doc, binary))
    d = load_gltf(p, Warnings(strict=True))
    prim = d.meshes[0].primitives[0]
    np.testing.assert_array_equal(prim.targets[0]["POSITION"][:, 2], [0, 1, 0, 2])     # sparse
    np.testing.assert_allclose(prim.uv0[3], [1, 1])                                     # stride, normalized
    assert prim.joints is not None and d.skins[0].joints == (1, 2) and d.nodes[3].instancing is not None
    assert [c.path for c in d.animations[0].channels] == ["rotation", "weights"]
    assert d.images[0].mime_type == "image/png" and d.lights[0].type == "spot" and d.cameras[0].zfar == 50
    assert d.parents == (-1, -1, 1, -1)
