"""Hostile glTF / GLB files (each built in tmp_path): every one is refused with one
AssetError whose formatted message names the file and the JSON path of the offending field;
nothing hangs (FIFOs, devices), recurses (deep node chains, nested JSON) or allocates from a
lying number (checked with tracemalloc)."""

from __future__ import annotations

import base64
import json
import os
import struct
import time
import tracemalloc
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from test_gltf_loader import GltfMaker, glb_bytes

from ggl_cli.assets.gltf import load_gltf, reader
from ggl_cli.errors import AssetError, Warnings


def tri() -> GltfMaker:
    m = GltfMaker()
    m.triangle()
    return m


def edited(edit: Callable[[dict], object], kind: str = "glb") -> Callable[[Path], Path]:
    """A case: the one-triangle file with ``edit`` applied to its JSON."""
    def make(tmp: Path) -> Path:
        m = tri()
        edit(m.doc)
        return m.write(tmp, kind)
    return make


def raw(data: bytes, name: str = "h.glb") -> Callable[[Path], Path]:
    def make(tmp: Path) -> Path:
        (tmp / name).write_bytes(data)
        return tmp / name
    return make


def good_glb() -> bytes:
    return tri().glb()


def _len_plus(d: bytes, n: int) -> bytes:
    return d[:8] + struct.pack("<I", len(d) + n) + d[12:]


def _chunk_past_end() -> bytes:
    d = bytearray(good_glb())
    struct.pack_into("<I", d, 12, len(d))              # the JSON chunk claims more than the file holds
    return bytes(d)


def _acc(k: int, **kw) -> Callable[[dict], None]:
    def edit(doc: dict) -> None:
        doc["accessors"][k].update(kw)
    return edit


def _prim(**kw) -> Callable[[dict], None]:
    def edit(doc: dict) -> None:
        doc["meshes"][0]["primitives"][0].update(kw)
    return edit


def _nodes(nodes: list[dict], roots: list[int] | None = None) -> Callable[[dict], None]:
    def edit(doc: dict) -> None:
        doc["nodes"] = [{"mesh": 0}] + nodes
        doc["scenes"] = [{"nodes": [0] if roots is None else roots}]
    return edit


def _buffer_uri(uri: str | Callable[[Path], str]) -> Callable[[Path], Path]:
    def make(tmp: Path) -> Path:
        m = tri()
        doc = m.finish()
        doc["buffers"][0]["uri"] = uri(tmp) if callable(uri) else uri
        (tmp / "h.gltf").write_text(json.dumps(doc))
        return tmp / "h.gltf"
    return make


def _fifo(tmp: Path) -> str:
    os.mkfifo(tmp / "pipe.bin")
    return "pipe.bin"


def _dir(tmp: Path) -> str:
    (tmp / "folder.bin").mkdir()
    return "folder.bin"


def _short_file(tmp: Path) -> str:
    (tmp / "short.bin").write_bytes(b"\0" * 8)
    return "short.bin"


def _nan_positions(tmp: Path) -> Path:
    m = GltfMaker()
    pos = m.accessor(np.array([[0, 0, 0], [np.nan, 0, 0], [0, 1, 0]], np.float32))
    m.mesh({"POSITION": pos})
    return m.write(tmp)


def _inf_positions(tmp: Path) -> Path:
    m = GltfMaker()
    m.accessor(np.zeros((3, 3), np.float32))            # accessor 0, unused
    pos = m.accessor(np.array([[0, 0, 0], [1, np.inf, 0], [0, 1, 0]], np.float32))
    m.mesh({"POSITION": pos})
    return m.write(tmp, "gltf")


def _sparse(indices: list[int]) -> Callable[[Path], Path]:
    def make(tmp: Path) -> Path:
        m = tri()
        iv = m.view(np.array(indices, np.uint16).tobytes())
        vv = m.view(np.zeros((len(indices), 3), np.float32).tobytes())
        m.doc["accessors"][0]["sparse"] = {"count": len(indices), "indices": {"bufferView": iv, "componentType": 5123},
                                           "values": {"bufferView": vv}}
        return m.write(tmp)
    return make


def _animation(times: list[float], interpolation: str = "LINEAR", path: str = "translation",
               out_rows: int | None = None) -> Callable[[Path], Path]:
    def make(tmp: Path) -> Path:
        m = tri()
        t = m.accessor(np.array(times, np.float32))
        o = m.accessor(np.zeros((len(times) if out_rows is None else out_rows, 3), np.float32))
        m.doc["animations"] = [{"samplers": [{"input": t, "output": o, "interpolation": interpolation}],
                                "channels": [{"sampler": 0, "target": {"node": 0, "path": path}}]}]
        return m.write(tmp)
    return make


def _skin(joints: list[int], joint_values: int = 0, ibm_count: int | None = None) -> Callable[[Path], Path]:
    def make(tmp: Path) -> Path:
        m = GltfMaker()
        pos = m.accessor(np.zeros((3, 3), np.float32))
        j = m.accessor(np.full((3, 4), joint_values, np.uint8))
        w = m.accessor(np.tile(np.array([1, 0, 0, 0], np.float32), (3, 1)))
        m.mesh({"POSITION": pos, "JOINTS_0": j, "WEIGHTS_0": w})
        m.doc["nodes"][0]["skin"] = 0
        m.doc["nodes"] += [{"name": "bone"}, {"name": "bone2"}]
        m.doc["scenes"][0]["nodes"] += [1, 2]
        skin: dict = {"joints": joints}
        if ibm_count is not None:
            skin["inverseBindMatrices"] = m.accessor(np.tile(np.eye(4, dtype=np.float32).reshape(1, 16),
                                                             (ibm_count, 1)))
        m.doc["skins"] = [skin]
        return m.write(tmp)
    return make


def _material(**kw) -> Callable[[dict], None]:
    def edit(doc: dict) -> None:
        doc["materials"] = [kw]
        doc["meshes"][0]["primitives"][0]["material"] = 0
    return edit


def _textures(textures: list[dict], images: list[dict] | None = None, samplers: list[dict] | None = None):
    def edit(doc: dict) -> None:
        doc["textures"] = textures
        doc["images"] = images or []
        doc["samplers"] = samplers or []
    return edit


def _deep_json(tmp: Path) -> Path:
    p = tmp / "deep.gltf"
    p.write_text('{"asset": {"version": "2.0"}, "extras": ' + "[" * 200_000 + "]" * 200_000 + "}")
    return p


def _camera(cam: dict) -> Callable[[dict], None]:
    def edit(doc: dict) -> None:
        doc["cameras"] = [cam]
        doc["nodes"][0]["camera"] = 0
    return edit


def _light(light: dict) -> Callable[[dict], None]:
    def edit(doc: dict) -> None:
        doc["extensions"] = {"KHR_lights_punctual": {"lights": [light]}}
        doc["nodes"][0]["extensions"] = {"KHR_lights_punctual": {"light": 0}}
    return edit


def _unaligned_chunk() -> bytes:
    j = b'{"asset":{"version":"2.0"}}'
    assert len(j) == 27
    body = struct.pack("<II", len(j), 0x4E4F534A) + j + b" "
    return struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body


def _two_bin_chunks() -> bytes:
    d = good_glb()
    binary = d[12 + 8 + struct.unpack_from("<I", d, 12)[0]:]
    d = d + binary
    return d[:8] + struct.pack("<I", len(d)) + d[12:]


def _indices_oob() -> Callable[[Path], Path]:
    def make(tmp: Path) -> Path:
        m = GltfMaker()
        pos = m.accessor(np.zeros((3, 3), np.float32))
        idx = m.accessor(np.array([0, 1, 7], np.uint32))
        m.mesh({"POSITION": pos}, idx)
        return m.write(tmp)
    return make


def _counts_differ() -> Callable[[Path], Path]:
    def make(tmp: Path) -> Path:
        m = GltfMaker()
        pos = m.accessor(np.zeros((3, 3), np.float32))
        nrm = m.accessor(np.zeros((2, 3), np.float32))
        m.mesh({"POSITION": pos, "NORMAL": nrm})
        return m.write(tmp)
    return make


def _instancing_counts() -> Callable[[Path], Path]:
    def make(tmp: Path) -> Path:
        m = tri()
        t = m.accessor(np.zeros((4, 3), np.float32))
        s = m.accessor(np.ones((5, 3), np.float32))
        m.doc["nodes"][0]["extensions"] = {"EXT_mesh_gpu_instancing": {"attributes": {"TRANSLATION": t, "SCALE": s}}}
        return m.write(tmp)
    return make


CASES: dict[str, tuple[Callable[[Path], Path], str]] = {
    # ---- container
    "bad magic": (raw(b"glTX" + good_glb()[4:]), "not a glTF file"),
    "GLB version 1": (raw(good_glb()[:4] + struct.pack("<I", 1) + good_glb()[8:]), "GLB version 1"),
    "GLB length bigger than the file": (raw(_len_plus(good_glb(), 4)), "GLB header says"),
    "GLB length smaller than the file": (raw(_len_plus(good_glb(), -4)), "GLB header says"),
    "GLB truncated header": (raw(b"glTF\x02\0\0\0"), "GLB header truncated"),
    "chunk length past the end": (raw(_chunk_past_end()), "GLB chunk 0 is"),
    "chunk length not in fours": (raw(_unaligned_chunk()), "GLB chunk 0 length 27 is not a multiple of 4"),
    "BIN chunk first": (raw(struct.pack("<4sII", b"glTF", 2, 20) + struct.pack("<II", 0, 0x004E4942)),
                        "first chunk must be JSON"),
    "two BIN chunks": (raw(_two_bin_chunks()), "a second BIN chunk"),
    "JSON not an object (GLB)": (raw(glb_bytes([1, 2])), "must be an object"),          # type: ignore[arg-type]
    "JSON not an object (gltf)": (raw(b"[1, 2]", "h.gltf"), "must be an object"),
    "JSON not UTF-8": (raw(b'{"asset": "\xff"}', "h.gltf"), "not UTF-8"),
    "JSON NaN": (raw(b'{"asset": {"version": "2.0"}, "x": NaN}', "h.gltf"), "NaN is not valid JSON"),
    "JSON broken": (raw(b'{"asset": {"version": "2.0"', "h.gltf"), "invalid JSON"),
    "JSON nested too deeply": (_deep_json, "nested too deeply"),
    "no asset": (raw(b'{"nodes": []}', "h.gltf"), "asset is required"),
    "asset.version 1.0": (raw(b'{"asset": {"version": "1.0"}}', "h.gltf"), "asset.version: glTF version '1.0'"),
    "asset.version a number": (raw(b'{"asset": {"version": 2.0}}', "h.gltf"), "asset.version: expected a string"),
    "empty file": (raw(b"", "h.gltf"), "not a glTF file"),
    # ---- extensions
    "extensionsRequired unsupported": (edited(lambda d: d.update(extensionsRequired=["KHR_materials_volume"])),
                                       "extensionsRequired: extension 'KHR_materials_volume' is required"),
    # ---- buffers
    "buffer uri /dev/zero": (_buffer_uri("/dev/zero"), "buffers[0].uri: buffer path is a device"),
    "buffer uri a FIFO": (_buffer_uri(_fifo), "buffers[0].uri: buffer path is a FIFO"),
    "buffer uri a directory": (_buffer_uri(_dir), "buffers[0].uri: buffer path is a directory"),
    "buffer uri missing file": (_buffer_uri("nope.bin"), "buffers[0].uri: buffer file not found"),
    "buffer uri http": (_buffer_uri("http://example.com/a.bin"), "buffers[0].uri: URI scheme 'http'"),
    "buffer file too short": (_buffer_uri(_short_file), "buffers[0].byteLength"),
    "buffer data uri bad media type": (_buffer_uri("data:text/html;base64,AAAA"), "buffers[0].uri: data: URI media"),
    "buffer data uri bad base64": (_buffer_uri("data:application/octet-stream;base64,A"), "buffers[0].uri: malformed"),
    "buffer data uri too short": (_buffer_uri("data:application/octet-stream;base64,AAAA"), "buffers[0].byteLength"),
    "buffer without uri in .gltf": (raw(json.dumps({"asset": {"version": "2.0"}, "buffers": [{"byteLength": 4}]})
                                        .encode(), "h.gltf"), "buffers[0]: buffer has no uri"),
    "buffer byteLength negative": (edited(lambda d: d["buffers"].extend([{}, {"byteLength": -1, "uri": "x.bin"}])),
                                   "buffers[1].byteLength: -1 is below the minimum 1"),
    "GLB buffer bigger than BIN": (raw(glb_bytes({"asset": {"version": "2.0"}, "buffers": [{"byteLength": 999}]},
                                                 b"\0" * 8)), "buffers[0].byteLength: byteLength 999 is larger"),
    # ---- bufferViews
    "bufferView past its buffer": (edited(lambda d: d["bufferViews"][0].update(byteLength=10 ** 6)),
                                   "bufferViews[0].byteLength"),
    "bufferView buffer out of range": (edited(lambda d: d["bufferViews"][0].update(buffer=7)),
                                       "bufferViews[0].buffer: index 7 is out of range"),
    "byteStride not in fours": (edited(lambda d: d["bufferViews"][0].update(byteStride=14)),
                                "bufferViews[0].byteStride: byteStride 14 is not a multiple of 4"),
    "byteStride too big": (edited(lambda d: d["bufferViews"][0].update(byteStride=256)),
                           "bufferViews[0].byteStride: 256 is above the maximum 252"),
    "byteStride smaller than the element": (edited(lambda d: d["bufferViews"][0].update(byteStride=8)),
                                            "accessors[0]: byteStride 8 is smaller than the element"),
    # ---- accessors
    "accessor count overflows the view": (edited(_acc(0, count=2 ** 40)), "accessors[0].count: count 1099511627776"),
    "accessor count zero": (edited(_acc(0, count=0)), "accessors[0].count: 0 is below the minimum 1"),
    "accessor count a string": (edited(_acc(0, count="3")), "accessors[0].count: expected an integer"),
    "accessor byteOffset past the view": (edited(_acc(0, byteOffset=400)), "accessors[0].byteOffset: byteOffset 400"),
    "accessor byteOffset misaligned": (edited(_acc(0, byteOffset=2)), "accessors[0].byteOffset"),
    "accessor byteOffset negative": (edited(_acc(0, byteOffset=-4)), "accessors[0].byteOffset: -4 is below"),
    "unknown componentType": (edited(_acc(0, componentType=5124)), "accessors[0].componentType: unknown value 5124"),
    "unknown type": (edited(_acc(0, type="VEC5")), "accessors[0].type: unknown value 'VEC5'"),
    "normalized float": (edited(_acc(0, normalized=True)), "accessors[0].normalized"),
    "bufferView index out of range": (edited(_acc(0, bufferView=99)), "accessors[0].bufferView: index 99"),
    "sparse indices out of range": (_sparse([0, 3]), "accessors[0].sparse.indices: sparse index 3 is out of range"),
    "sparse indices not increasing": (_sparse([2, 1]), "accessors[0].sparse.indices: sparse indices must strictly"),
    "sparse indices repeated": (_sparse([1, 1]), "accessors[0].sparse.indices: sparse indices must strictly"),
    "sparse count above count": (_sparse([0, 1, 2, 2]), "accessors[0].sparse.count: 4 is above the maximum 3"),
    "morph target count differs (huge, no bufferView)": (edited(lambda d: d["accessors"].append(
        {"componentType": 5126, "type": "MAT4", "count": 2 ** 31}) or d["meshes"][0]["primitives"][0].update(
        targets=[{"POSITION": 2}])), "meshes[0].primitives[0].targets[0].POSITION: 2147483648 elements"),
    "NaN positions": (_nan_positions, "accessors[0]: POSITION contains NaN"),
    "inf positions": (_inf_positions, "accessors[1]: POSITION contains NaN or infinite"),
    # ---- meshes
    "indices out of range": (_indices_oob(), "meshes[0].primitives[0].indices: index 7 is out of range"),
    "unknown mode": (edited(_prim(mode=7)), "meshes[0].primitives[0].mode: unknown value 7"),
    "POSITION missing": (edited(_prim(attributes={})), "meshes[0].primitives[0].attributes: POSITION is required"),
    "POSITION accessor out of range": (edited(_prim(attributes={"POSITION": 9})),
                                       "meshes[0].primitives[0].attributes.POSITION: index 9 is out of range"),
    "POSITION wrong type": (edited(_prim(attributes={"POSITION": 1})),
                            "meshes[0].primitives[0].attributes.POSITION: accessors[1] is SCALAR"),
    "indices of floats": (edited(_prim(indices=0)), "meshes[0].primitives[0].indices: accessors[0] is VEC3"),
    "attribute counts differ": (_counts_differ(), "meshes[0].primitives[0].attributes.NORMAL: 2 elements"),
    "material out of range": (edited(_prim(material=3)), "meshes[0].primitives[0].material: index 3"),
    "mesh without primitives": (edited(lambda d: d["meshes"][0].update(primitives=[])), "meshes[0].primitives"),
    "mesh weights vs targets": (edited(lambda d: d["meshes"][0].update(weights=[1.0])), "meshes[0].weights"),
    # ---- materials, textures
    "unknown alphaMode": (edited(_material(alphaMode="CLIP")), "materials[0].alphaMode: unknown value 'CLIP'"),
    "baseColorFactor short": (edited(_material(pbrMetallicRoughness={"baseColorFactor": [1, 1]})),
                              "materials[0].pbrMetallicRoughness.baseColorFactor: expected 4 numbers"),
    "texture index out of range": (edited(_material(normalTexture={"index": 2})),
                                   "materials[0].normalTexture.index: index 2 is out of range"),
    "texture source out of range": (edited(_textures([{"source": 1}], [{"uri": "data:image/png;base64,"}])),
                                    "textures[0].source: index 1 is out of range: the file has 1 images"),
    "texture sampler out of range": (edited(_textures([{"sampler": 0}])), "textures[0].sampler: index 0"),
    "unknown wrap": (edited(_textures([], [], [{"wrapS": 1234}])), "samplers[0].wrapS: unknown value 1234"),
    "unknown minFilter": (edited(_textures([], [], [{"minFilter": 9730}])), "samplers[0].minFilter: unknown value"),
    "image file missing": (edited(_textures([], [{"uri": "gone.png"}]), "gltf"), "images[0].uri: image file not found"),
    "image file /dev/zero": (edited(_textures([], [{"uri": "/dev/zero"}])), "images[0].uri: image path is a device"),
    "image with no source": (edited(_textures([], [{"name": "x"}])), "images[0]: an image needs a uri"),
    # ---- nodes and scenes
    "node cycle": (edited(_nodes([{"children": [2]}, {"children": [1]}])), "is its own ancestor"),
    "long node cycle": (edited(_nodes([{"children": [k + 2]} for k in range(999)] + [{"children": [1]}])),
                        "is its own ancestor"),
    "self child": (edited(_nodes([{"children": [1]}])), "nodes[1].children[0]: node 1 is its own child"),
    "two parents": (edited(_nodes([{"children": [3]}, {"children": [3]}, {}])),
                    "nodes[2].children[0]: node 3 is already a child of node 1"),
    "child out of range": (edited(_nodes([{"children": [5]}])), "nodes[1].children[0]: index 5 is out of range"),
    "scene root not a root": (edited(_nodes([{"children": [2]}, {}], roots=[0, 2])),
                              "scenes[0].nodes[1]: node 2 is not a root"),
    "scene out of range": (edited(lambda d: d.update(scene=3)), "scene: index 3 is out of range"),
    "node matrix short": (edited(lambda d: d["nodes"][0].update(matrix=[1, 0, 0])), "nodes[0].matrix: expected 16"),
    "node mesh out of range": (edited(lambda d: d["nodes"][0].update(mesh=4)), "nodes[0].mesh: index 4"),
    "node camera out of range": (edited(lambda d: d["nodes"][0].update(camera=0)), "nodes[0].camera: index 0"),
    "node light out of range": (edited(lambda d: d["nodes"][0].update(extensions={"KHR_lights_punctual": {
        "light": 0}})), "nodes[0].extensions.KHR_lights_punctual.light: index 0"),
    "node name a number": (edited(lambda d: d["nodes"][0].update(name=3)), "nodes[0].name: expected a string"),
    "instancing counts differ": (_instancing_counts(),
                                 "nodes[0].extensions.EXT_mesh_gpu_instancing.attributes.SCALE: 5 instances"),
    # ---- skins
    "joints out of range": (_skin([1, 7]), "skins[0].joints[1]: index 7 is out of range"),
    "joint listed twice": (_skin([1, 1]), "skins[0].joints[1]: node 1 is listed twice"),
    "JOINTS_0 beyond the skin": (_skin([1], joint_values=3), "nodes[0].skin: meshes[0].primitives[0] uses joint 3"),
    "too few inverse binds": (_skin([1, 2], ibm_count=1), "skins[0].inverseBindMatrices: accessors[3] has 1"),
    # ---- animations
    "animation input decreasing": (_animation([0, 2, 1]), "animations[0].samplers[0].input: key times decrease"),
    "animation input negative": (_animation([-1, 0]), "animations[0].samplers[0].input: key time -1 is negative"),
    "unknown interpolation": (_animation([0, 1], "CUBIC"), "animations[0].samplers[0].interpolation: unknown value"),
    "unknown channel path": (_animation([0, 1], path="color"), "animations[0].channels[0].target.path: unknown"),
    "output count wrong": (_animation([0, 1], out_rows=3), "animations[0].samplers[0].output"),
    "cubic output count wrong": (_animation([0, 1], "CUBICSPLINE"), "animations[0].samplers[0].output"),
    "weights without targets": (_animation([0, 1], path="weights"), "animations[0].channels[0].target.node"),
    # ---- cameras, lights
    "camera yfov zero": (edited(_camera({"type": "perspective", "perspective": {"yfov": 0, "znear": 0.1}})),
                         "cameras[0].perspective.yfov: 0 must be greater than 0"),
    "camera zfar before znear": (edited(_camera({"type": "perspective", "perspective": {
        "yfov": 1, "znear": 1, "zfar": 0.5}})), "cameras[0].perspective.zfar"),
    "camera ortho xmag zero": (edited(_camera({"type": "orthographic", "orthographic": {
        "xmag": 0, "ymag": 1, "znear": 0, "zfar": 1}})), "cameras[0].orthographic.xmag: xmag must not be zero"),
    "camera unknown type": (edited(_camera({"type": "fisheye"})), "cameras[0].type: unknown value 'fisheye'"),
    "light spot cones": (edited(_light({"type": "spot", "spot": {"innerConeAngle": 0.5, "outerConeAngle": 0.4}})),
                         "extensions.KHR_lights_punctual.lights[0].spot.innerConeAngle"),
    "light spot outer beyond pi/2": (edited(_light({"type": "spot", "spot": {"outerConeAngle": 2}})),
                                     "spot.outerConeAngle: 2 is above the maximum"),
    "light unknown type": (edited(_light({"type": "area"})), "lights[0].type: unknown value 'area'"),
    "light negative intensity": (edited(_light({"type": "point", "intensity": -1})), "lights[0].intensity"),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_hostile_file_is_refused_at_its_path(tmp_path, name):
    make, expected = CASES[name]
    if "FIFO" in name and not hasattr(os, "mkfifo"):
        pytest.skip("no FIFOs here")
    if "/dev/zero" in name and not os.path.exists("/dev/zero"):
        pytest.skip("no /dev/zero here")
    path = make(tmp_path)
    t = time.perf_counter()
    with pytest.raises(AssetError) as e:
        load_gltf(path, Warnings())
    assert time.perf_counter() - t < 5
    msg = e.value.format()
    assert msg.startswith(f"{path}: "), msg
    assert expected in msg, msg
    assert len(e.value.diagnostics) == 1


def test_the_cases_are_valid_without_their_defect(tmp_path):
    """The base files of the table load: each case fails for its own defect."""
    load_gltf(tri().write(tmp_path, "glb"), Warnings())
    load_gltf(tri().write(tmp_path, "gltf"), Warnings())
    for name, make in (("sparse", _sparse([0, 2])), ("anim", _animation([0, 1, 1])), ("skin", _skin([1, 2], 1, 2))):
        (tmp_path / name).mkdir()
        load_gltf(make(tmp_path / name), Warnings())


def test_data_uri_over_the_limit(tmp_path, monkeypatch):
    m = tri()
    doc = m.finish()
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(bytes(m.bin)).decode()
    p = tmp_path / "big.gltf"
    p.write_text(json.dumps(doc))
    load_gltf(p, Warnings())
    monkeypatch.setattr(reader, "MAX_DATA_URI_CHARS", 64)
    with pytest.raises(AssetError, match=r"buffers\[0\]\.uri: data: URI is \d+ characters; the limit is 64"):
        load_gltf(p, Warnings())


def test_total_bytes_read_limit_refuses_before_reading(tmp_path, monkeypatch):
    m = tri()
    p = m.write(tmp_path, "gltf")
    monkeypatch.setattr(reader, "MAX_TOTAL_BYTES", p.stat().st_size + 8)
    with pytest.raises(AssetError, match=r"buffers\[0\]\.uri: reading \d+ more bytes would exceed"):
        load_gltf(p, Warnings())


def test_decode_budget_stops_amplification(tmp_path, monkeypatch):
    # 200 accessors over one 48 KiB view: each is fine, together they would decode 200x the file
    m = GltfMaker()
    v = m.view(np.zeros((4096, 3), np.float32).tobytes())
    accs = [m.accessor(ctype=5126, type_="VEC3", count=4096, view=v) for _ in range(200)]
    for a in accs:
        m.mesh({"POSITION": a})
    p = m.write(tmp_path)
    load_gltf(p, Warnings())
    monkeypatch.setattr(reader, "DECODE_BASE_BYTES", 0)
    monkeypatch.setattr(reader, "DECODE_FACTOR", 8)
    with pytest.raises(AssetError, match="decoded bytes for this asset"):
        load_gltf(p, Warnings())


def test_hundred_thousand_deep_chain_loads_quickly(tmp_path):
    n = 100_000
    doc = {"asset": {"version": "2.0"}, "nodes": [{"children": [k + 1]} for k in range(n - 1)] + [{}],
           "scenes": [{"nodes": [0]}]}
    p = tmp_path / "chain.gltf"
    p.write_text(json.dumps(doc))
    t = time.perf_counter()
    d = load_gltf(p, Warnings())
    assert time.perf_counter() - t < 5
    assert d.parents[0] == -1 and d.parents[-1] == n - 2 and len(d.parents) == n
    assert d.nodes[n - 1].name == str(n - 1)
    # the same chain closed into a loop: a cycle, found without recursion
    doc["nodes"][-1] = {"children": [0]}
    p.write_text(json.dumps(doc))
    t = time.perf_counter()
    with pytest.raises(AssetError, match="is its own ancestor"):
        load_gltf(p, Warnings())
    assert time.perf_counter() - t < 5


@pytest.mark.parametrize("count", [2 ** 31, 2 ** 40, 2 ** 62])
@pytest.mark.parametrize("with_view", [True, False])
def test_lying_count_allocates_nothing_big(tmp_path, count, with_view):
    m = tri()
    if with_view:
        m.doc["accessors"][0]["count"] = count
    else:
        m.doc["accessors"].append({"componentType": 5126, "type": "VEC3", "count": count})
        m.doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 2
    p = m.write(tmp_path)
    tracemalloc.start()
    try:
        with pytest.raises(AssetError, match=r"accessors\[\d\]\.count"):
            load_gltf(p, Warnings())
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 4 * 1024 ** 2, peak
