"""The glTF loader against the Khronos sample models (every one loads; decoded values agree
with an independent reading: a plain struct/JSON reader written here, trimesh for world
triangles, and hand-checked values) and against synthetic files built in tmp_path for what
the samples do not cover (byteStride, every component type, matrix padding, quantization,
data: URIs, Draco and meshopt).

Also home of :class:`GltfMaker`, the small glTF/GLB writer the hostile and fuzz tests use.
"""

from __future__ import annotations

import base64
import json
import math
import struct
import sys
import time
import urllib.parse
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import SHARED_ASSETS

from ggl_cli.assets.gltf import GLTF_PARSER_VERSION, SUPPORTED_EXTENSIONS, gltf_dependencies, load_gltf
from ggl_cli.assets.gltf.document import Document
from ggl_cli.errors import AssetError, Warnings

SAMPLES = SHARED_ASSETS / "gltf-khronos-samples"

# ============================================================================ a glTF writer

CTYPES = {np.dtype("i1"): 5120, np.dtype("u1"): 5121, np.dtype("i2"): 5122, np.dtype("u2"): 5123,
          np.dtype("u4"): 5125, np.dtype("f4"): 5126}
TYPES = {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4", 16: "MAT4"}


def glb_bytes(doc: dict[str, Any], binary: bytes = b"") -> bytes:
    j = json.dumps(doc).encode()
    j += b" " * (-len(j) % 4)
    binary = bytes(binary) + b"\0" * (-len(binary) % 4)
    chunks = struct.pack("<II", len(j), 0x4E4F534A) + j
    if binary:
        chunks += struct.pack("<II", len(binary), 0x004E4942) + binary
    return struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks


class GltfMaker:
    """Builds a glTF document and its one buffer; writes it as .glb, .gltf + .bin or embedded."""

    def __init__(self) -> None:
        self.bin = bytearray()
        self.doc: dict[str, Any] = {"asset": {"version": "2.0"}, "buffers": [], "bufferViews": [], "accessors": []}

    def view(self, data: bytes, stride: int | None = None, **extra: Any) -> int:
        self.bin += b"\0" * (-len(self.bin) % 4)
        bv: dict[str, Any] = {"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data), **extra}
        if stride is not None:
            bv["byteStride"] = stride
        self.bin += data
        self.doc["bufferViews"].append(bv)
        return len(self.doc["bufferViews"]) - 1

    def accessor(self, arr: np.ndarray | None = None, *, ctype: int | None = None, type_: str | None = None,
                 count: int | None = None, normalized: bool = False, view: int | None = None,
                 offset: int = 0, **extra: Any) -> int:
        a: dict[str, Any] = {}
        if arr is not None:
            arr = np.ascontiguousarray(arr)
            if view is None:
                view = self.view(arr.tobytes())
            ctype = ctype or CTYPES[arr.dtype]
            type_ = type_ or TYPES[1 if arr.ndim == 1 else arr.shape[1]]
            count = count if count is not None else len(arr)
        if view is not None:
            a["bufferView"] = view
        if offset:
            a["byteOffset"] = offset
        a.update(componentType=ctype, type=type_, count=count, **extra)
        if normalized:
            a["normalized"] = True
        self.doc["accessors"].append(a)
        return len(self.doc["accessors"]) - 1

    def mesh(self, attributes: dict[str, int], indices: int | None = None, mode: int | None = None,
             **extra: Any) -> int:
        prim: dict[str, Any] = {"attributes": attributes, **extra}
        if indices is not None:
            prim["indices"] = indices
        if mode is not None:
            prim["mode"] = mode
        self.doc.setdefault("meshes", []).append({"primitives": [prim]})
        self.doc.setdefault("nodes", []).append({"mesh": len(self.doc["meshes"]) - 1})
        self.doc.setdefault("scenes", [{"nodes": []}])[0]["nodes"].append(len(self.doc["nodes"]) - 1)
        return len(self.doc["meshes"]) - 1

    def triangle(self) -> int:
        """A one-triangle mesh (POSITION + indices)."""
        pos = self.accessor(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32))
        idx = self.accessor(np.array([0, 1, 2], np.uint16))
        return self.mesh({"POSITION": pos}, idx)

    def finish(self) -> dict[str, Any]:
        doc = json.loads(json.dumps(self.doc))
        if self.bin:
            doc["buffers"] = [{"byteLength": len(self.bin)}] + doc["buffers"][1:]
        else:
            doc.pop("buffers")
        return doc

    def glb(self) -> bytes:
        return glb_bytes(self.finish(), bytes(self.bin))

    def write(self, folder: Path, kind: str = "glb", name: str = "m") -> Path:
        doc = self.finish()
        if kind == "glb":
            p = folder / f"{name}.glb"
            p.write_bytes(glb_bytes(doc, bytes(self.bin)))
            return p
        if self.bin:
            if kind == "embedded":
                doc["buffers"][0]["uri"] = ("data:application/octet-stream;base64,"
                                            + base64.b64encode(bytes(self.bin)).decode())
            else:
                (folder / f"{name}.bin").write_bytes(bytes(self.bin))
                doc["buffers"][0]["uri"] = f"{name}.bin"
        p = folder / f"{name}.gltf"
        p.write_text(json.dumps(doc))
        return p


def load(path: str | Path, **kw: Any) -> Document:
    return load_gltf(path, Warnings(**kw))


# ============================================================================ an independent reader

_FMT = {5120: "b", 5121: "B", 5122: "h", 5123: "H", 5125: "I", 5126: "f"}
_NCOMP = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
_DIV = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0}


class RefGltf:
    """A deliberately simple reader (struct.unpack_from per element, no numpy views): the JSON
    and every buffer, and accessors as float64 / int64 arrays, normalized per the spec."""

    def __init__(self, path: Path):
        data = path.read_bytes()
        self.bin = b""
        if data[:4] == b"glTF":
            jlen = struct.unpack_from("<I", data, 12)[0]
            self.json = json.loads(data[20:20 + jlen])
            if len(data) > 20 + jlen:
                blen = struct.unpack_from("<I", data, 20 + jlen)[0]
                self.bin = data[28 + jlen:28 + jlen + blen]
        else:
            self.json = json.loads(data)
        self.buffers = []
        for b in self.json.get("buffers", []):
            uri = b.get("uri")
            if uri is None:
                self.buffers.append(self.bin)
            elif uri.startswith("data:"):
                self.buffers.append(base64.b64decode(uri.split(",", 1)[1]))
            else:
                self.buffers.append((path.parent / urllib.parse.unquote(uri)).read_bytes())

    def _read(self, view: int, offset: int, count: int, ctype: int, n: int, stride: int | None) -> np.ndarray:
        bv = self.json["bufferViews"][view]
        buf = self.buffers[bv["buffer"]]
        size = struct.calcsize(_FMT[ctype])
        step = stride or bv.get("byteStride") or n * size
        base = bv.get("byteOffset", 0) + offset
        if step == n * size:                                    # tightly packed: one unpack
            return np.array(struct.unpack_from("<" + _FMT[ctype] * (n * count), buf, base)).reshape(count, n)
        return np.array([struct.unpack_from("<" + _FMT[ctype] * n, buf, base + k * step) for k in range(count)])

    def accessor(self, i: int) -> np.ndarray:
        a = self.json["accessors"][i]
        ct, n, count = a["componentType"], _NCOMP[a["type"]], a["count"]
        assert a["type"] not in ("MAT2", "MAT3")            # no padding in the samples
        if "bufferView" in a:
            rows = self._read(a["bufferView"], a.get("byteOffset", 0), count, ct, n, None)
        else:
            rows = np.zeros((count, n))
        sp = a.get("sparse")
        if sp:
            ind = sp["indices"]
            idx = self._read(ind["bufferView"], ind.get("byteOffset", 0), sp["count"], ind["componentType"], 1,
                             _size(ind["componentType"]))[:, 0]
            vals = self._read(sp["values"]["bufferView"], sp["values"].get("byteOffset", 0), sp["count"], ct, n,
                              n * _size(ct))
            for k, v in zip(idx, vals):
                rows[k] = v
        out = np.array(rows, np.float64 if ct == 5126 or a.get("normalized") else np.int64)
        if a.get("normalized"):
            out = out / _DIV[ct]
            if ct in (5120, 5122):
                out = np.maximum(out, -1.0)
        return out


def _size(ctype: int) -> int:
    return struct.calcsize(_FMT[ctype])


def quat_matrix(q: tuple[float, ...]) -> np.ndarray:
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def local_matrix(node: Any) -> np.ndarray:
    if node.matrix is not None:
        return node.matrix
    m = np.eye(4)
    m[:3, :3] = quat_matrix(node.rotation) * np.array(node.scale)
    m[:3, 3] = node.translation
    return m


def world_triangles(doc: Document) -> np.ndarray:
    """The default scene's TRIANGLES as (T, 3, 3) world positions (no animation, skins, instancing)."""
    out = []
    stack = [(r, np.eye(4)) for r in doc.scenes[doc.scene]]
    while stack:
        k, parent = stack.pop()
        node = doc.nodes[k]
        world = parent @ local_matrix(node)
        stack.extend((c, world) for c in node.children)
        if node.mesh is None:
            continue
        for p in doc.meshes[node.mesh].primitives:
            assert p.mode == 4
            idx = p.indices if p.indices is not None else np.arange(len(p.positions), dtype=np.uint32)
            pos = p.positions.astype(np.float64) @ world[:3, :3].T + world[:3, 3]
            out.append(pos[idx.reshape(-1, 3)])
    return np.concatenate(out)


def canonical(tris: np.ndarray, decimals: int = 4) -> np.ndarray:
    t = np.round(np.asarray(tris, np.float64), decimals) + 0.0
    t = np.sort(t.view([("x", t.dtype), ("y", t.dtype), ("z", t.dtype)]).reshape(len(t), 3), axis=1)
    t = t.view(np.float64).reshape(len(t), 9)
    return t[np.lexsort(t.T[::-1])]


# ============================================================================ the sample models

SAMPLE_FILES = sorted(p for p in SAMPLES.glob("*/*/*") if p.suffix in (".gltf", ".glb")) if SAMPLES.is_dir() else []


def sample(model: str, variant: str = "glTF") -> Path:
    ext = ".glb" if variant == "glTF-Binary" else ".gltf"
    p = SAMPLES / model / variant / f"{model}{ext}"
    if not p.exists():
        pytest.skip(f"sample model missing: {p}")
    return p


def test_the_sample_set_is_complete():
    if not SAMPLES.is_dir():
        pytest.skip(f"shared assets missing: {SAMPLES}")
    models = {p.parent.parent.name for p in SAMPLE_FILES}
    assert len(models) == 24 and len(SAMPLE_FILES) == 27


@pytest.mark.parametrize("path", SAMPLE_FILES, ids=lambda p: f"{p.parent.parent.name}/{p.parent.name}")
def test_every_sample_loads_and_matches_an_independent_reading(path):
    w = Warnings(strict=True)                      # no warning either: every extension used is supported
    doc = load_gltf(path, w)
    ref = RefGltf(path)
    j = ref.json
    assert doc.path == str(path.absolute())
    assert len(doc.nodes) == len(j.get("nodes", [])) and len(doc.meshes) == len(j.get("meshes", []))
    assert len(doc.materials) == len(j.get("materials", [])) and len(doc.textures) == len(j.get("textures", []))
    assert len(doc.animations) == len(j.get("animations", [])) and len(doc.skins) == len(j.get("skins", []))
    assert doc.scene == j.get("scene", 0 if j.get("scenes") else -1)
    assert doc.extensions_used == tuple(j.get("extensionsUsed", ()))
    for mi, (mesh, mj) in enumerate(zip(doc.meshes, j["meshes"])):
        assert mesh.name == mj.get("name", str(mi))
        assert mesh.weights == tuple(mj.get("weights", ()))
        for p, pj in zip(mesh.primitives, mj["primitives"], strict=True):
            attrs = pj["attributes"]
            assert p.mode == pj.get("mode", 4) and p.material == pj.get("material")
            np.testing.assert_allclose(p.positions, ref.accessor(attrs["POSITION"]), rtol=1e-6)
            assert p.positions.dtype == np.float32 and p.positions.shape[1] == 3
            for field, key in (("normals", "NORMAL"), ("tangents", "TANGENT"), ("uv0", "TEXCOORD_0"),
                               ("uv1", "TEXCOORD_1"), ("weights", "WEIGHTS_0")):
                got = getattr(p, field)
                if key in attrs:
                    np.testing.assert_allclose(got, ref.accessor(attrs[key]), rtol=1e-6, atol=1e-7)
                    assert got.dtype == np.float32
                else:
                    assert got is None
            if "COLOR_0" in attrs:
                c = ref.accessor(attrs["COLOR_0"])
                if c.shape[1] == 3:
                    c = np.hstack([c, np.ones((len(c), 1))])
                np.testing.assert_allclose(p.colors, c, rtol=1e-6)
            if "JOINTS_0" in attrs:
                assert p.joints.dtype == np.uint16
                np.testing.assert_array_equal(p.joints, ref.accessor(attrs["JOINTS_0"]))
            if "indices" in pj:
                assert p.indices.dtype == np.uint32
                np.testing.assert_array_equal(p.indices, ref.accessor(pj["indices"]).reshape(-1))
            else:
                assert p.indices is None
            assert len(p.targets) == len(pj.get("targets", ()))
            for t, tj in zip(p.targets, pj.get("targets", ())):
                assert set(t) == set(tj) & {"POSITION", "NORMAL", "TANGENT"}
                for key, arr in t.items():
                    np.testing.assert_allclose(arr, ref.accessor(tj[key]), rtol=1e-6)
    for a, aj in zip(doc.animations, j.get("animations", ())):
        for s, sj in zip(a.samplers, aj["samplers"], strict=True):
            np.testing.assert_allclose(s.input, ref.accessor(sj["input"]).reshape(-1), rtol=1e-6)
            np.testing.assert_allclose(s.output.reshape(-1), ref.accessor(sj["output"]).reshape(-1), rtol=1e-6)
            assert s.interpolation == sj.get("interpolation", "LINEAR")
        assert [(c.sampler, c.node, c.path) for c in a.channels] == [
            (c["sampler"], c["target"]["node"], c["target"]["path"]) for c in aj["channels"]]
    for n, nj, par in zip(doc.nodes, j.get("nodes", ()), doc.parents):
        assert n.children == tuple(nj.get("children", ()))
        assert all(doc.parents[c] == doc.nodes.index(n) for c in n.children)
        assert par == -1 or doc.nodes.index(n) in doc.nodes[par].children


def test_box_three_forms_decode_alike():
    docs = [load(sample("Box", v)) for v in ("glTF", "glTF-Binary", "glTF-Embedded")]
    first = docs[0].meshes[0].primitives[0]
    assert first.positions.shape == (24, 3) and first.indices.shape == (36,)
    np.testing.assert_array_equal(np.abs(first.positions), 0.5)
    for d in docs[1:]:
        p = d.meshes[0].primitives[0]
        for field in ("positions", "normals", "indices"):
            np.testing.assert_array_equal(getattr(p, field), getattr(first, field))
        np.testing.assert_array_equal(d.nodes[0].matrix, docs[0].nodes[0].matrix)
    # the root's Z-up to Y-up matrix, column-major in the file: m @ [0, 0, 1, 0] = [0, 1, 0, 0]
    m = docs[0].nodes[0].matrix
    np.testing.assert_allclose(m @ [0, 0, 1, 0], [0, 1, 0, 0], atol=1e-12)
    assert docs[1].dependencies == () and docs[2].dependencies == ()
    assert docs[0].dependencies == (str(sample("Box").parent / "Box0.bin"),)


STATIC = [("Box", "glTF"), ("Box", "glTF-Binary"), ("BoxTextured", "glTF-Binary"), ("Box With Spaces", "glTF"),
          ("BoxVertexColors", "glTF"), ("Cameras", "glTF"), ("MultipleScenes", "glTF"), ("Triangle", "glTF"),
          ("TriangleWithoutIndices", "glTF"), ("TextureSettingsTest", "glTF"), ("TextureCoordinateTest", "glTF"),
          ("AlphaBlendModeTest", "glTF-Binary"), ("MetalRoughSpheresNoTextures", "glTF-Binary"),
          ("EmissiveStrengthTest", "glTF"), ("UnlitTest", "glTF")]      # (trimesh ignores sparse accessors)


@pytest.mark.parametrize("model, variant", STATIC)
def test_static_world_triangles_match_trimesh(model, variant):
    trimesh = pytest.importorskip("trimesh")
    path = sample(model, variant)
    geom = trimesh.load(path, force="scene").to_geometry()
    theirs = np.asarray(geom.vertices)[np.asarray(geom.faces)]
    ours = world_triangles(load(path))
    assert ours.shape == theirs.shape
    np.testing.assert_allclose(canonical(ours), canonical(theirs), atol=2e-4)


def test_simple_sparse_accessor_substitutes_values():
    p = sample("SimpleSparseAccessor")
    prim = load(p).meshes[0].primitives[0]
    raw = (p.parent / "SimpleSparseAccessor.bin").read_bytes()
    idx = struct.unpack_from("<3H", raw, 240)
    vals = np.array(struct.unpack_from("<9f", raw, 248)).reshape(3, 3)
    base = np.array(struct.unpack_from("<42f", raw, 72)).reshape(14, 3)
    assert idx == (8, 10, 12)
    expect = base.copy()
    expect[list(idx)] = vals
    np.testing.assert_array_equal(prim.positions, expect.astype(np.float32))
    assert not np.array_equal(prim.positions, base.astype(np.float32))      # the substitution happened
    assert prim.positions[:, 1].max() == 4.0


def test_mesh_primitive_modes():
    doc = load(sample("MeshPrimitiveModes"))
    assert [m.primitives[0].mode for m in doc.meshes] == [0, 1, 2, 3, 4, 5, 6]
    assert [n.mesh for n in doc.nodes] == list(range(7))


def test_multiple_scenes():
    doc = load(sample("MultipleScenes"))
    assert doc.scenes == ((0,), (1,)) and doc.scene == 1
    assert doc.parents == (-1, -1)


def test_cameras():
    doc = load(sample("Cameras"))
    persp, ortho = doc.cameras
    assert (persp.type, persp.yfov, persp.aspect_ratio, persp.znear, persp.zfar) == ("perspective", 0.7, 1.0, 0.01, 100)
    assert (ortho.type, ortho.xmag, ortho.ymag, ortho.znear, ortho.zfar) == ("orthographic", 1.0, 1.0, 0.01, 100)
    assert [n.camera for n in doc.nodes] == [None, 0, 1]
    assert doc.nodes[1].translation == (0.5, 0.5, 3.0)
    assert doc.nodes[0].rotation == (-0.383, 0.0, 0.0, 0.92375)


def test_interpolation_names_and_key_layout():
    doc = load(sample("InterpolationTest"))
    got = [(a.name, a.samplers[0].interpolation) for a in doc.animations]
    assert got == [("Step Scale", "STEP"), ("Linear Scale", "LINEAR"), ("CubicSpline Scale", "CUBICSPLINE"),
                   ("Step Rotation", "STEP"), ("CubicSpline Rotation", "CUBICSPLINE"),
                   ("Linear Rotation", "LINEAR"), ("Step Translation", "STEP"),
                   ("CubicSpline Translation", "CUBICSPLINE"), ("Linear Translation", "LINEAR")]
    for a in doc.animations:
        s, ch = a.samplers[0], a.channels[0]
        k = len(s.input)
        comps = 4 if ch.path == "rotation" else 3
        assert s.output.shape == ((3 * k if s.interpolation == "CUBICSPLINE" else k), comps)
        assert (np.diff(s.input) >= 0).all() and s.input[0] >= 0
        assert a.duration == float(s.input[-1])


def test_simple_skin():
    p = sample("SimpleSkin")
    doc = load(p)
    (skin,) = doc.skins
    assert skin.joints == (1, 2) and skin.skeleton is None
    assert doc.nodes[0].skin == 0 and doc.nodes[0].mesh == 0
    ref = RefGltf(p).accessor(4).reshape(2, 4, 4).transpose(0, 2, 1)       # column-major -> column vectors
    assert skin.inverse_bind.shape == (2, 4, 4) and skin.inverse_bind.dtype == np.float64
    np.testing.assert_allclose(skin.inverse_bind, ref)
    np.testing.assert_allclose(skin.inverse_bind[0], np.eye(4), atol=1e-7)
    np.testing.assert_allclose(skin.inverse_bind[1][:3, 3], [0, -1, 0], atol=1e-7)   # the joint at y = 1
    prim = doc.meshes[0].primitives[0]
    assert prim.joints.shape == (10, 4) and prim.weights.shape == (10, 4)
    assert prim.joints.max() <= 1
    np.testing.assert_allclose(prim.weights.sum(axis=1), 1.0, rtol=1e-6)
    assert doc.parents == (-1, -1, 1)


def test_animated_morph_cube_targets():
    doc = load(sample("AnimatedMorphCube"))
    mesh = doc.meshes[0]
    prim = mesh.primitives[0]
    assert mesh.weights == (0.0, 0.0) and len(prim.targets) == 2
    for t in prim.targets:
        assert set(t) == {"POSITION", "NORMAL", "TANGENT"}
        for arr in t.values():
            assert arr.shape == (len(prim.positions), 3) and arr.dtype == np.float32
    assert np.abs(prim.targets[0]["POSITION"]).max() > 0
    (anim,) = doc.animations
    assert anim.channels[0].path == "weights"
    assert anim.samplers[0].output.shape == (len(anim.samplers[0].input), 2)


def test_simple_instancing():
    p = sample("SimpleInstancing")
    ref = RefGltf(p)
    inst = load(p).nodes[0].instancing
    assert set(inst) == {"TRANSLATION", "ROTATION", "SCALE"}
    for key, i, n in (("TRANSLATION", 3, 3), ("ROTATION", 4, 4), ("SCALE", 5, 3)):
        assert inst[key].shape == (125, n) and inst[key].dtype == np.float32
        np.testing.assert_allclose(inst[key], ref.accessor(i), rtol=1e-6)


def test_texture_transforms():
    doc = load(sample("TextureTransformTest"))
    by_name = {m.name: m.base_color_texture for m in doc.materials}
    assert by_name["Offset U"].transform.offset == (0.5, 0.0)
    assert by_name["Offset V"].transform.offset == (0.0, 0.5)
    assert by_name["Rotation"].transform.rotation == pytest.approx(math.pi / 8)
    assert by_name["Scale"].transform.scale == (1.5, 1.5)
    t = by_name["All"].transform
    assert (t.offset, t.rotation, t.scale) == ((-0.2, -0.1), 0.3, (1.5, 1.5))
    assert by_name["Correct"].transform is None and by_name["Correct"].texture == 2
    assert [tx.image for tx in doc.textures] == [0, 1, 2, 3, 4]
    assert doc.images[1].path == str(sample("TextureTransformTest").parent / "Arrow.png")


def test_unlit():
    doc = load(sample("UnlitTest"))
    assert [m.unlit for m in doc.materials] == [True, True]
    assert doc.materials[0].base_color == (1, 0.217637640824031, 0, 1)
    assert not load(sample("Box")).materials[0].unlit


def test_emissive_strength():
    doc = load(sample("EmissiveStrengthTest"))
    assert [m.emissive_strength for m in doc.materials] == [4, 1, 2, 1, 8, 16]
    assert doc.materials[0].emissive == (0.1, 0.5, 0.9) and doc.materials[1].emissive == (0, 0, 0)


def test_box_with_spaces_percent_decoded_paths():
    p = sample("Box With Spaces")
    doc = load(p)
    folder = p.parent
    assert [im.path for im in doc.images] == [str(folder / "Normal Map.png"), str(folder / "glTF Logo With Spaces.png"),
                                              str(folder / "Roughness Metallic.png")]
    assert all(Path(im.path).is_file() for im in doc.images)
    assert [im.mime_type for im in doc.images] == ["image/png"] * 3
    assert [im.name for im in doc.images] == ["Normal Map", "glTF Logo With Spaces", "Roughness Metallic"]
    assert doc.dependencies[0] == str(folder / "Box With Spaces.bin")
    assert gltf_dependencies(p) == [folder / "Box With Spaces.bin", folder / "Normal Map.png",
                                    folder / "glTF Logo With Spaces.png", folder / "Roughness Metallic.png"]
    m = doc.materials[0]
    assert m.normal_texture is not None and m.metallic_roughness_texture is not None


def test_alpha_modes_and_cutoffs():
    p = sample("AlphaBlendModeTest", "glTF-Binary")
    doc = load(p)
    mats = RefGltf(p).json["materials"]
    assert [m.alpha_mode for m in doc.materials] == [m.get("alphaMode", "OPAQUE") for m in mats]
    assert [m.alpha_cutoff for m in doc.materials] == [m.get("alphaCutoff", 0.5) for m in mats]
    assert {m.alpha_mode for m in doc.materials} == {"OPAQUE", "MASK", "BLEND"}
    assert sorted({m.alpha_cutoff for m in doc.materials if m.alpha_mode == "MASK"}) == [0.25, 0.5, 0.75]
    assert doc.images[0].data is not None and doc.images[0].mime_type in ("image/png", "image/jpeg")
    assert gltf_dependencies(p) == []


def test_texture_settings_samplers_and_double_sided():
    p = sample("TextureSettingsTest")
    doc = load(p)
    j = RefGltf(p).json
    for t, tj in zip(doc.textures, j["textures"]):
        sj = j["samplers"][tj["sampler"]] if "sampler" in tj else {}
        assert (t.sampler.wrap_s, t.sampler.wrap_t) == (sj.get("wrapS", 10497), sj.get("wrapT", 10497))
        assert (t.sampler.mag_filter, t.sampler.min_filter) == (sj.get("magFilter"), sj.get("minFilter"))
    assert [m.double_sided for m in doc.materials] == [m.get("doubleSided", False) for m in j["materials"]]
    assert {t.sampler.wrap_s for t in doc.textures} >= {33071, 33648, 10497}


def test_box_vertex_colors_and_rigged_simple():
    colors = load(sample("BoxVertexColors")).meshes[0].primitives[0].colors
    assert colors.shape[1] == 4 and colors.dtype == np.float32
    doc = load(sample("RiggedSimple"))
    (skin,) = doc.skins
    assert len(skin.joints) == 2 and skin.inverse_bind.shape == (2, 4, 4)
    prim = doc.meshes[0].primitives[0]
    assert prim.joints.max() < len(skin.joints)


def test_public_constants():
    assert isinstance(GLTF_PARSER_VERSION, int) and GLTF_PARSER_VERSION >= 1
    expected = {"KHR_texture_transform", "KHR_materials_emissive_strength", "KHR_materials_unlit",
                "KHR_lights_punctual", "KHR_mesh_quantization", "EXT_mesh_gpu_instancing",
                "KHR_draco_mesh_compression", "EXT_meshopt_compression", "EXT_texture_webp"}
    assert isinstance(SUPPORTED_EXTENSIONS, frozenset) and set(SUPPORTED_EXTENSIONS) == expected


# ============================================================================ synthetic files


@pytest.mark.parametrize("kind", ["glb", "gltf", "embedded"])
def test_byte_stride_interleaved(tmp_path, kind):
    m = GltfMaker()
    pos = np.arange(12, dtype=np.float32).reshape(4, 3)
    nrm = -np.arange(12, dtype=np.float32).reshape(4, 3)
    uv = np.arange(8, dtype=np.uint16).reshape(4, 2) * 1000
    inter = np.zeros(4, [("p", "<f4", 3), ("n", "<f4", 3), ("uv", "<u2", 2), ("pad", "u1", 8)])
    inter["p"], inter["n"], inter["uv"] = pos, nrm, uv
    v = m.view(inter.tobytes(), stride=inter.itemsize)
    assert inter.itemsize == 36
    a_p = m.accessor(ctype=5126, type_="VEC3", count=4, view=v)
    a_n = m.accessor(ctype=5126, type_="VEC3", count=4, view=v, offset=12)
    a_uv = m.accessor(ctype=5123, type_="VEC2", count=4, view=v, offset=24, normalized=True)
    m.mesh({"POSITION": a_p, "NORMAL": a_n, "TEXCOORD_0": a_uv})
    doc = load(m.write(tmp_path, kind))
    prim = doc.meshes[0].primitives[0]
    np.testing.assert_array_equal(prim.positions, pos)
    np.testing.assert_array_equal(prim.normals, nrm)
    np.testing.assert_allclose(prim.uv0, uv / 65535.0, rtol=1e-6)
    assert prim.positions.flags.c_contiguous and prim.indices is None
    assert doc.nodes[0].name == "0" and doc.scene == 0


COMPONENTS = [
    (np.int8, [-128, -127, -1, 0, 1, 127], lambda c: np.maximum(c / 127.0, -1.0)),
    (np.uint8, [0, 1, 128, 254, 255, 7], lambda c: c / 255.0),
    (np.int16, [-32768, -32767, -1, 0, 1, 32767], lambda c: np.maximum(c / 32767.0, -1.0)),
    (np.uint16, [0, 1, 32768, 65534, 65535, 9], lambda c: c / 65535.0),
]


@pytest.mark.parametrize("dtype, values, formula", COMPONENTS, ids=["byte", "ubyte", "short", "ushort"])
@pytest.mark.parametrize("normalized", [False, True])
def test_every_component_type_normalized_and_not(tmp_path, dtype, values, formula, normalized):
    m = GltfMaker()
    c = np.array(values, dtype)
    pos = np.stack([c, c[::-1], c], axis=1)                       # (6, 3): KHR_mesh_quantization POSITION
    uv = np.stack([c, c[::-1]], axis=1)
    a_pos = m.accessor(pos, normalized=normalized)
    a_uv = m.accessor(uv, normalized=normalized)
    m.doc["extensionsUsed"] = m.doc["extensionsRequired"] = ["KHR_mesh_quantization"]
    m.mesh({"POSITION": a_pos, "TEXCOORD_0": a_uv})
    prim = load(m.write(tmp_path)).meshes[0].primitives[0]
    ci = c.astype(np.float64)
    expect = formula(ci) if normalized else ci
    assert prim.positions.dtype == np.float32 and prim.uv0.dtype == np.float32
    np.testing.assert_allclose(prim.positions[:, 0], expect, rtol=1e-6)
    np.testing.assert_allclose(prim.positions[:, 1], expect[::-1], rtol=1e-6)
    np.testing.assert_allclose(prim.uv0[:, 0], expect, rtol=1e-6)
    if normalized:
        assert prim.positions.min() >= -1.0 and prim.positions.max() <= 1.0


def test_quantized_normals_joints_weights_colors(tmp_path):
    m = GltfMaker()
    pos = m.accessor(np.array([[0, 0, 0], [100, 0, 0], [0, 100, 0]], np.int16))
    nrm = m.accessor(np.array([[0, 0, 127, 0], [0, -127, 0, 0], [-128, 0, 0, 0]], np.int8)[:, :3].copy(),
                     normalized=True)
    tan = m.accessor(np.array([[32767, 0, 0, 32767], [0, 32767, 0, -32767], [0, 0, -32768, 32767]], np.int16),
                     normalized=True)
    col = m.accessor(np.array([[255, 0, 0], [0, 255, 0], [0, 0, 51]], np.uint8), normalized=True)
    joints = m.accessor(np.array([[0, 1, 2, 3]] * 3, np.uint8))
    weights = m.accessor(np.array([[65535, 0, 0, 0], [32768, 32767, 0, 0], [0, 0, 0, 65535]], np.uint16),
                         normalized=True)
    m.mesh({"POSITION": pos, "NORMAL": nrm, "TANGENT": tan, "COLOR_0": col, "JOINTS_0": joints, "WEIGHTS_0": weights})
    prim = load(m.write(tmp_path)).meshes[0].primitives[0]
    np.testing.assert_array_equal(prim.positions, [[0, 0, 0], [100, 0, 0], [0, 100, 0]])
    np.testing.assert_allclose(prim.normals, [[0, 0, 1], [0, -1, 0], [-1, 0, 0]])
    np.testing.assert_allclose(prim.tangents[:, 3], [1, -1, 1])
    np.testing.assert_allclose(prim.colors, [[1, 0, 0, 1], [0, 1, 0, 1], [0, 0, 0.2, 1]], rtol=1e-6)
    assert prim.joints.dtype == np.uint16 and prim.joints.tolist() == [[0, 1, 2, 3]] * 3
    np.testing.assert_allclose(prim.weights.sum(axis=1), 1.0, rtol=1e-4)


def test_two_joint_sets_side_by_side(tmp_path):
    m = GltfMaker()
    pos = m.accessor(np.zeros((2, 3), np.float32))
    j0 = m.accessor(np.array([[0, 1, 2, 3], [4, 5, 6, 7]], np.uint16))
    j1 = m.accessor(np.array([[8, 9, 10, 11], [12, 13, 14, 15]], np.uint8))
    w0 = m.accessor(np.full((2, 4), 0.125, np.float32))
    w1 = m.accessor(np.full((2, 4), 0.125, np.float32))
    m.mesh({"POSITION": pos, "JOINTS_0": j0, "JOINTS_1": j1, "WEIGHTS_0": w0, "WEIGHTS_1": w1}, mode=0)
    prim = load(m.write(tmp_path)).meshes[0].primitives[0]
    assert prim.joints.shape == (2, 8) and prim.joints[1].tolist() == [4, 5, 6, 7, 12, 13, 14, 15]
    assert prim.weights.shape == (2, 8)


def _matrix_sampler_doc(m: GltfMaker, raw: bytes, ctype: int, type_: str, count: int, normalized: bool) -> None:
    """An animation whose only sampler is used by no channel: its output is decoded as stored."""
    m.triangle()
    times = m.accessor(np.arange(count, dtype=np.float32))
    out = m.accessor(ctype=ctype, type_=type_, count=count, view=m.view(raw), normalized=normalized)
    m.doc["animations"] = [{"samplers": [{"input": times, "output": out}], "channels": []}]


def test_mat2_of_bytes_skips_column_padding(tmp_path):
    m = GltfMaker()
    # MAT2, 1-byte components: each 2-byte column is padded to 4 bytes -> 8 bytes an element
    data = bytes([1, 2, 0xEE, 0xEE, 3, 4, 0xEE, 0xEE, 5, 6, 0xEE, 0xEE, 7, 8, 0xEE, 0xEE])
    _matrix_sampler_doc(m, data, 5121, "MAT2", 2, False)
    out = load(m.write(tmp_path)).animations[0].samplers[0].output
    np.testing.assert_array_equal(out, [[1, 2, 3, 4], [5, 6, 7, 8]])


def test_mat3_of_shorts_and_bytes_skip_column_padding(tmp_path):
    m = GltfMaker()
    # MAT3, 2-byte components: 6-byte columns padded to 8 -> 24 bytes an element
    el = np.full((2, 3, 4), -7777, np.int16)
    el[:, :, :3] = np.arange(18).reshape(2, 3, 3) - 9
    _matrix_sampler_doc(m, el.tobytes(), 5122, "MAT3", 2, True)
    out = load(m.write(tmp_path)).animations[0].samplers[0].output
    np.testing.assert_allclose(out, (np.arange(18).reshape(2, 9) - 9) / 32767.0, rtol=1e-6)
    m2 = GltfMaker()
    # MAT3, 1-byte components: 3-byte columns padded to 4 -> 12 bytes an element
    el8 = np.full((3, 3, 4), 99, np.uint8)
    el8[:, :, :3] = np.arange(27).reshape(3, 3, 3)
    _matrix_sampler_doc(m2, el8.tobytes(), 5121, "MAT3", 3, False)
    (tmp_path / "b").mkdir()
    out = load(m2.write(tmp_path / "b")).animations[0].samplers[0].output
    np.testing.assert_array_equal(out, np.arange(27).reshape(3, 9))


def test_accessor_without_buffer_view_is_zeros_plus_sparse(tmp_path):
    m = GltfMaker()
    m.triangle()
    idx = m.view(np.array([1, 2], np.uint8).tobytes())
    vals = m.view(np.array([[1, 2, 3], [4, 5, 6]], np.float32).tobytes())
    t = m.accessor(ctype=5126, type_="VEC3", count=3, sparse={
        "count": 2, "indices": {"bufferView": idx, "componentType": 5121}, "values": {"bufferView": vals}})
    m.doc["meshes"][0]["primitives"][0]["targets"] = [{"POSITION": t}]
    m.doc["meshes"][0]["weights"] = [0.5]
    doc = load(m.write(tmp_path))
    np.testing.assert_array_equal(doc.meshes[0].primitives[0].targets[0]["POSITION"], [[0, 0, 0], [1, 2, 3],
                                                                                       [4, 5, 6]])
    assert doc.meshes[0].weights == (0.5,)


def test_data_uris_for_buffers_and_images(tmp_path):
    m = GltfMaker()
    m.triangle()
    png = b"\x89PNG\r\n\x1a\n" + b"fake"
    m.doc["images"] = [{"uri": "data:image/png;base64," + base64.b64encode(png).decode()},
                       {"bufferView": m.view(b"\xff\xd8\xff\xe0jpeg"), "mimeType": "image/jpeg"}]
    m.doc["textures"] = [{"source": 0}, {"source": 1, "sampler": 0}, {}]
    m.doc["samplers"] = [{"magFilter": 9728, "minFilter": 9987, "wrapS": 33071}]
    doc = m.finish()
    doc["buffers"][0]["uri"] = "data:application/gltf-buffer;base64," + base64.b64encode(bytes(m.bin)).decode()
    p = tmp_path / "d.gltf"
    p.write_text(json.dumps(doc))
    d = load(p)
    assert d.images[0].data == png and d.images[0].mime_type == "image/png" and d.images[0].path is None
    assert d.images[1].data == b"\xff\xd8\xff\xe0jpeg" and d.images[1].mime_type == "image/jpeg"
    assert [t.image for t in d.textures] == [0, 1, None]
    assert d.textures[1].sampler.mag_filter == 9728 and d.textures[1].sampler.wrap_s == 33071
    assert d.textures[0].sampler.wrap_t == 10497
    np.testing.assert_array_equal(d.meshes[0].primitives[0].indices, [0, 1, 2])
    assert d.dependencies == () and gltf_dependencies(p) == []


def test_materials_lights_nodes(tmp_path):
    m = GltfMaker()
    m.triangle()
    m.doc["images"] = [{"uri": "t.png"}]
    (tmp_path / "t.png").write_bytes(b"x")
    m.doc["textures"] = [{"source": 0}]
    m.doc["materials"] = [{
        "name": "mat",
        "pbrMetallicRoughness": {"baseColorFactor": [0.1, 0.2, 0.3, 0.4], "metallicFactor": 0.25,
                                 "roughnessFactor": 0.75, "baseColorTexture": {"index": 0, "texCoord": 1},
                                 "metallicRoughnessTexture": {"index": 0}},
        "normalTexture": {"index": 0, "scale": 2.0},
        "occlusionTexture": {"index": 0, "strength": 0.5},
        "emissiveTexture": {"index": 0, "extensions": {"KHR_texture_transform": {"texCoord": 1, "rotation": 1}}},
        "emissiveFactor": [1, 1, 0], "alphaMode": "MASK", "alphaCutoff": 0.3, "doubleSided": True,
        "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 5}, "KHR_materials_unlit": {}}}]
    m.doc["meshes"][0]["primitives"][0]["material"] = 0
    m.doc["extensions"] = {"KHR_lights_punctual": {"lights": [
        {"type": "spot", "color": [1, 0, 0], "intensity": 3, "range": 10,
         "spot": {"innerConeAngle": 0.1, "outerConeAngle": 0.5}},
        {"type": "directional", "name": "sun"}]}}
    m.doc["nodes"] += [
        {"name": "lamp", "extensions": {"KHR_lights_punctual": {"light": 0}}, "translation": [1, 2, 3],
         "matrix": [2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 5, 6, 7, 1]},
        {"name": "lamp", "extensions": {"KHR_lights_punctual": {"light": 1}}, "children": [0, 1],
         "rotation": [0, 0, 0.7071068, 0.7071068], "scale": [1, 2, 3]}]
    m.doc["scenes"] = [{"nodes": [2]}]
    m.doc["scene"] = 0
    doc = load(m.write(tmp_path, "gltf"))
    mat = doc.materials[0]
    assert mat.base_color == (0.1, 0.2, 0.3, 0.4) and (mat.metallic, mat.roughness) == (0.25, 0.75)
    assert mat.base_color_texture.texcoord == 1 and mat.base_color_texture.transform is None
    assert mat.normal_texture.scale == 2.0 and mat.occlusion_texture.scale == 0.5
    assert mat.emissive_texture.texcoord == 1 and mat.emissive_texture.transform.rotation == 1
    assert mat.emissive_texture.transform.offset == (0, 0) and mat.emissive_texture.transform.scale == (1, 1)
    assert (mat.alpha_mode, mat.alpha_cutoff, mat.double_sided, mat.unlit, mat.emissive_strength) == (
        "MASK", 0.3, True, True, 5)
    spot, sun = doc.lights
    assert (spot.type, spot.color, spot.intensity, spot.range, spot.inner_cone, spot.outer_cone) == (
        "spot", (1, 0, 0), 3, 10, 0.1, 0.5)
    assert (sun.name, sun.type, sun.range, sun.outer_cone) == ("sun", "directional", None, math.pi / 4)
    lamp, parent = doc.nodes[1], doc.nodes[2]
    assert lamp.light == 0 and parent.light == 1 and lamp.name == parent.name == "lamp"    # duplicates kept
    np.testing.assert_array_equal(lamp.matrix, [[2, 0, 0, 5], [0, 2, 0, 6], [0, 0, 2, 7], [0, 0, 0, 1]])
    assert parent.matrix is None and parent.scale == (1, 2, 3) and parent.children == (0, 1)
    assert doc.parents == (2, 2, -1) and doc.scenes == ((2,),)
    assert doc.images[0].path == str(tmp_path / "t.png")
    assert doc.dependencies == (str(tmp_path / "m.bin"), str(tmp_path / "t.png"))
    assert gltf_dependencies(tmp_path / "m.gltf") == [tmp_path / "m.bin", tmp_path / "t.png"]


def test_unsupported_used_extensions_warn_once(tmp_path):
    m = GltfMaker()
    m.triangle()
    m.doc["extensionsUsed"] = ["KHR_materials_sheen", "KHR_texture_transform"]
    m.doc["materials"] = [{"extensions": {"KHR_materials_sheen": {}, "KHR_materials_clearcoat": {}}},
                          {"extensions": {"KHR_materials_sheen": {}}}]
    w = Warnings()
    load_gltf(m.write(tmp_path), w)
    assert [d.message for d in w.items] == ["extension KHR_materials_sheen is not supported; ignored",
                                            "extension KHR_materials_clearcoat is not supported; ignored"]
    with pytest.raises(AssetError, match="KHR_materials_sheen is not supported"):
        load_gltf(tmp_path / "m.glb", Warnings(strict=True))


def test_animation_outputs_normalized_and_weights(tmp_path):
    m = GltfMaker()
    m.triangle()
    t0 = m.accessor(np.zeros((3, 3), np.float32))
    m.doc["meshes"][0]["primitives"][0]["targets"] = [{"POSITION": t0}, {"POSITION": t0}]
    times = m.accessor(np.array([0, 1, 1, 2], np.float32))             # equal keys are tolerated
    rot = m.accessor(np.array([[0, 0, 0, 32767], [0, 0, 32767, 0], [0, 0, 32767, 0], [-32768, 0, 0, 0]],
                              np.int16), normalized=True)
    wts = m.accessor(np.array([0, 255, 255, 0, 128, 128, 0, 0], np.uint8), normalized=True)
    m.doc["animations"] = [{"name": "go", "samplers": [{"input": times, "output": rot, "interpolation": "STEP"},
                                                       {"input": times, "output": wts}],
                            "channels": [{"sampler": 0, "target": {"node": 0, "path": "rotation"}},
                                         {"sampler": 1, "target": {"node": 0, "path": "weights"}},
                                         {"sampler": 1, "target": {"path": "pointer",
                                                                   "extensions": {"KHR_animation_pointer": {}}}}]},
                           {"samplers": [{"input": times, "output": wts}], "channels": []}]
    doc = load(m.write(tmp_path))
    a = doc.animations[0]
    assert a.name == "go" and doc.animations[1].name == "1"
    assert [(c.sampler, c.node, c.path) for c in a.channels] == [(0, 0, "rotation"), (1, 0, "weights")]
    np.testing.assert_allclose(a.samplers[0].output[3], [-1, 0, 0, 0])
    np.testing.assert_allclose(a.samplers[0].output[1], [0, 0, 1, 0])
    assert a.samplers[1].output.shape == (4, 2)
    np.testing.assert_allclose(a.samplers[1].output[1], [1, 0])
    assert a.duration == 2.0 and a.samplers[0].interpolation == "STEP"


def test_glb_bom_and_padding_tolerated(tmp_path):
    m = GltfMaker()
    m.triangle()
    doc = m.finish()
    j = b"\xef\xbb\xbf" + json.dumps(doc).encode()
    j += b"\0" * (-len(j) % 4)
    binary = bytes(m.bin) + b"\0" * (-len(m.bin) % 4)
    chunks = struct.pack("<II", len(j), 0x4E4F534A) + j + struct.pack("<II", len(binary), 0x004E4942) + binary
    p = tmp_path / "bom.model"                      # told apart by the magic, not the extension
    p.write_bytes(struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks)
    assert len(load(p).meshes) == 1
    q = tmp_path / "json.glb"                       # JSON despite its name
    q.write_bytes(json.dumps({"asset": {"version": "2.1"}}).encode())
    d = load(q)
    assert d.nodes == () and d.scene == -1 and d.scenes == ()


# ============================================================================ compression

def _draco_gltf(tmp_path: Path, fallback: bool) -> tuple[Path, np.ndarray, np.ndarray, np.ndarray]:
    DracoPy = pytest.importorskip("DracoPy")
    rng = np.random.default_rng(3)
    pos = rng.random((30, 3)).astype(np.float32)
    uv = rng.random((30, 2))
    faces = rng.integers(0, 30, (20, 3)).astype(np.uint32)
    blob = DracoPy.encode(pos, faces, preserve_order=True, quantization_bits=16, tex_coord=uv,
                          tex_coord_quantization_bits=16)          # (30 bits would take seconds to encode)
    ids = {a["attribute_type"]: a["unique_id"] for a in DracoPy.decode(blob).attributes}
    m = GltfMaker()
    bv = m.view(blob)
    if fallback:
        a_pos = m.accessor(pos)
        a_uv = m.accessor(uv.astype(np.float32))
        a_idx = m.accessor(faces.reshape(-1))
    else:
        a_pos = m.accessor(ctype=5126, type_="VEC3", count=30)
        a_uv = m.accessor(ctype=5126, type_="VEC2", count=30)
        a_idx = m.accessor(ctype=5125, type_="SCALAR", count=60)
    m.mesh({"POSITION": a_pos, "TEXCOORD_0": a_uv}, a_idx, extensions={"KHR_draco_mesh_compression": {
        "bufferView": bv, "attributes": {"POSITION": ids[0], "TEXCOORD_0": ids[3]}}})
    m.doc["extensionsUsed"] = ["KHR_draco_mesh_compression"]
    if not fallback:
        m.doc["extensionsRequired"] = ["KHR_draco_mesh_compression"]
    return m.write(tmp_path), pos, uv, faces


def test_draco_primitive_decodes(tmp_path):
    p, pos, uv, faces = _draco_gltf(tmp_path, fallback=False)
    prim = load(p).meshes[0].primitives[0]
    np.testing.assert_allclose(prim.positions, pos, atol=2e-5)          # 16-bit quantization: 1.5e-5 steps
    np.testing.assert_allclose(prim.uv0, uv, atol=2e-5)
    assert np.abs(prim.positions - pos).max() > 0                          # (it was quantized: Draco's data)
    np.testing.assert_array_equal(prim.indices, faces.reshape(-1))
    assert prim.positions.dtype == np.float32 and prim.indices.dtype == np.uint32


def test_draco_missing_package(tmp_path, monkeypatch):
    p, _, _, _ = _draco_gltf(tmp_path, fallback=False)
    (tmp_path / "f").mkdir()
    q, pos, _, _ = _draco_gltf(tmp_path / "f", fallback=True)
    monkeypatch.setitem(sys.modules, "DracoPy", None)
    with pytest.raises(AssetError) as e:
        load(p)
    msg = e.value.format()
    assert "meshes[0].primitives[0].extensions.KHR_draco_mesh_compression" in msg
    assert "DracoPy" in msg and "pip install 'ggl[compression]'" in msg
    # with uncompressed fallback data (and the extension not required): the fallback, with a warning
    w = Warnings()
    prim = load_gltf(q, w).meshes[0].primitives[0]
    np.testing.assert_array_equal(prim.positions, pos)
    assert any("uncompressed fallback" in d.message for d in w.items)


def _meshopt_gltf(tmp_path: Path, with_fallback: bool, index_mode: str = "TRIANGLES"
                  ) -> tuple[Path, np.ndarray, np.ndarray]:
    meshopt = pytest.importorskip("meshopt")
    rng = np.random.default_rng(5)
    pos = rng.random((40, 3)).astype(np.float32)
    tris = rng.integers(0, 40, 60).astype(np.uint32)
    m = GltfMaker()
    enc_pos = m.view(meshopt.encode_gltf_buffer(pos, "ATTRIBUTES"))
    enc_idx = m.view(meshopt.encode_gltf_buffer(tris, index_mode))
    m.doc["buffers"] = [None, {"byteLength": pos.nbytes + tris.nbytes,
                               "extensions": {"EXT_meshopt_compression": {"fallback": True}}}]
    views = m.doc["bufferViews"]
    comp = [views[enc_pos], views[enc_idx]]
    for k, (arr, mode) in enumerate(((pos, "ATTRIBUTES"), (tris, index_mode))):
        c = comp[k]
        views.append({"buffer": 1, "byteOffset": 0 if k == 0 else pos.nbytes, "byteLength": arr.nbytes,
                      "extensions": {"EXT_meshopt_compression": {
                          "buffer": 0, "byteOffset": c["byteOffset"], "byteLength": c["byteLength"],
                          "byteStride": arr.itemsize * (3 if arr.ndim == 2 else 1), "count": len(arr),
                          "mode": mode}}})
    a_pos = m.accessor(ctype=5126, type_="VEC3", count=40, view=len(views) - 2)
    a_idx = m.accessor(ctype=5125, type_="SCALAR", count=60, view=len(views) - 1)
    m.mesh({"POSITION": a_pos}, a_idx)
    m.doc["extensionsUsed"] = ["EXT_meshopt_compression"]
    if not with_fallback:
        m.doc["extensionsRequired"] = ["EXT_meshopt_compression"]
    return m.write(tmp_path), pos, tris


def _rotated_first(tris: np.ndarray) -> np.ndarray:
    """Each triangle rotated to start at its smallest index (the TRIANGLES codec may rotate them)."""
    t = tris.reshape(-1, 3)
    k = np.argmin(t, axis=1)
    return np.stack([t[np.arange(len(t)), (k + r) % 3] for r in range(3)], axis=1)


@pytest.mark.parametrize("index_mode", ["TRIANGLES", "INDICES"])
def test_meshopt_buffer_views_decode(tmp_path, index_mode):
    p, pos, tris = _meshopt_gltf(tmp_path, with_fallback=False, index_mode=index_mode)
    prim = load(p).meshes[0].primitives[0]
    np.testing.assert_array_equal(prim.positions, pos)
    if index_mode == "INDICES":
        np.testing.assert_array_equal(prim.indices, tris)
    np.testing.assert_array_equal(_rotated_first(prim.indices), _rotated_first(tris))


def test_meshopt_missing_package(tmp_path, monkeypatch):
    p, _, _ = _meshopt_gltf(tmp_path, with_fallback=False)
    monkeypatch.setitem(sys.modules, "meshopt", None)
    with pytest.raises(AssetError) as e:
        load(p)
    msg = e.value.format()
    assert "bufferViews[2].extensions.EXT_meshopt_compression" in msg
    assert "meshopt" in msg and "pip install 'ggl[compression]'" in msg


# ============================================================================ speed

def test_million_triangle_glb_decodes_fast(tmp_path):
    nv = nt = 1_000_000
    rng = np.random.default_rng(0)
    m = GltfMaker()
    pos = m.accessor(rng.random((nv, 3), dtype=np.float32))
    nrm = m.accessor(rng.random((nv, 3), dtype=np.float32))
    uv = m.accessor(rng.random((nv, 2), dtype=np.float32))
    idx = m.accessor(rng.integers(0, nv, 3 * nt).astype(np.uint32))
    m.mesh({"POSITION": pos, "NORMAL": nrm, "TEXCOORD_0": uv}, idx)
    p = m.write(tmp_path)
    best = math.inf
    for _ in range(3):
        t = time.perf_counter()
        doc = load(p)
        best = min(best, time.perf_counter() - t)
    assert doc.meshes[0].primitives[0].indices.shape == (3 * nt,)
    assert best < 0.3, f"{best:.3f} s"
