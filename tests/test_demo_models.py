"""The procedural demo models in assets/models (made by assets/make_models.py), checked
independently of ggl_cli: GLBs parsed with json / struct / numpy against the glTF 2.0 rules,
PLYs against their headers, and the generator re-run to the same bytes."""

from __future__ import annotations

import functools
import importlib.util
import json
import struct
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "assets" / "models"
NAMES = ("arm.glb", "bottle.glb", "scan.ply", "scan_small.ply")

COMPONENTS = {5120: "i1", 5121: "u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
SIZES = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}


@functools.cache
def read_glb(name: str) -> tuple[dict, bytes]:
    data = (MODELS / name).read_bytes()
    magic, version, length = struct.unpack_from("<4sII", data)
    assert (magic, version, length) == (b"glTF", 2, len(data))
    json_len, json_type = struct.unpack_from("<I4s", data, 12)
    assert json_type == b"JSON" and json_len % 4 == 0
    text = data[20:20 + json_len]
    stripped = text.rstrip(b" ")
    assert stripped.endswith(b"}") and len(text) - len(stripped) < 4, "JSON chunk padded with spaces"
    doc = json.loads(text)
    bin_len, bin_type = struct.unpack_from("<I4s", data, 20 + json_len)
    assert bin_type == b"BIN\x00" and bin_len % 4 == 0
    assert 28 + json_len + bin_len == len(data)
    return doc, data[28 + json_len:]


def accessor(doc: dict, blob: bytes, index: int) -> np.ndarray:
    """The accessor's elements (count, components), after checking where it lies."""
    acc = doc["accessors"][index]
    view = doc["bufferViews"][acc["bufferView"]]
    dtype = np.dtype(COMPONENTS[acc["componentType"]])
    n = SIZES[acc["type"]]
    offset = acc.get("byteOffset", 0)
    assert offset % dtype.itemsize == 0 and view.get("byteOffset", 0) % dtype.itemsize == 0
    stride = view.get("byteStride", dtype.itemsize * n)
    assert stride >= dtype.itemsize * n and acc["count"] > 0
    assert offset + stride * (acc["count"] - 1) + dtype.itemsize * n <= view["byteLength"]
    start = view.get("byteOffset", 0) + offset
    assert stride == dtype.itemsize * n, "the demo models use tightly packed views"
    return np.frombuffer(blob, dtype, acc["count"] * n, start).reshape(acc["count"], n)


def check_document(doc: dict, blob: bytes) -> None:
    """The structural rules of glTF 2.0 that the demo models can break."""
    assert doc["asset"]["version"] == "2.0"
    assert len(doc["buffers"]) == 1 and "uri" not in doc["buffers"][0]
    assert doc["buffers"][0]["byteLength"] <= len(blob)
    assert not blob[max(v["byteOffset"] + v["byteLength"] for v in doc["bufferViews"]):].strip(b"\x00")
    for view in doc["bufferViews"]:
        assert view["buffer"] == 0 and view["byteOffset"] + view["byteLength"] <= doc["buffers"][0]["byteLength"]
    for k, acc in enumerate(doc["accessors"]):
        data = accessor(doc, blob, k)
        if "min" in acc:
            assert np.array_equal(np.asarray(acc["min"], data.dtype), data.min(axis=0))
            assert np.array_equal(np.asarray(acc["max"], data.dtype), data.max(axis=0))
        if data.dtype.kind == "f":
            assert np.isfinite(data).all()
    names = [n["name"] for n in doc["nodes"]]
    assert all(names) and len(set(names)) == len(names)
    children = [c for n in doc["nodes"] for c in n.get("children", [])]
    assert len(children) == len(set(children)) and not set(children) & set(doc["scenes"][doc["scene"]]["nodes"])
    for mesh in doc["meshes"]:
        for prim in mesh["primitives"]:
            attrs = {k: accessor(doc, blob, v) for k, v in prim["attributes"].items()}
            count = len(attrs["POSITION"])
            assert {len(a) for a in attrs.values()} == {count}
            assert "min" in doc["accessors"][prim["attributes"]["POSITION"]]
            assert np.allclose(np.linalg.norm(attrs["NORMAL"], axis=1), 1.0, atol=1e-4)
            assert doc["bufferViews"][doc["accessors"][prim["attributes"]["POSITION"]]["bufferView"]]["target"] == 34962
            indices = accessor(doc, blob, prim["indices"])[:, 0]
            assert prim.get("mode", 4) == 4 and len(indices) % 3 == 0 and indices.max() < count
            tris = indices.reshape(-1, 3)
            assert (np.diff(np.sort(tris, axis=1), axis=1) > 0).all(), "a repeated index in a triangle"
            p = attrs["POSITION"].astype(np.float64)
            area = np.linalg.norm(np.cross(p[tris[:, 1]] - p[tris[:, 0]], p[tris[:, 2]] - p[tris[:, 0]]), axis=1)
            assert area.min() > 0, "degenerate triangles"
            for target in prim.get("targets", []):
                for k, v in target.items():
                    assert len(accessor(doc, blob, v)) == count
                    if k == "POSITION":
                        assert "min" in doc["accessors"][v] and "max" in doc["accessors"][v]
            if "targets" in prim:
                assert len(mesh.get("weights", [])) == len(prim["targets"])
            assert 0 <= prim["material"] < len(doc["materials"])
    for anim in doc.get("animations", []):
        for ch in anim["channels"]:
            sampler = anim["samplers"][ch["sampler"]]
            t = accessor(doc, blob, sampler["input"])[:, 0]
            assert (np.diff(t) > 0).all() and t[0] >= 0
            out = accessor(doc, blob, sampler["output"])
            node = doc["nodes"][ch["target"]["node"]]
            per_key = len(doc["meshes"][node["mesh"]]["weights"]) if ch["target"]["path"] == "weights" else 1
            factor = 3 if sampler["interpolation"] == "CUBICSPLINE" else 1
            assert len(out) == factor * len(t) * per_key
            if ch["target"]["path"] == "rotation":
                values = out[1::3] if factor == 3 else out
                assert np.allclose(np.linalg.norm(values, axis=1), 1.0, atol=1e-5)


def node_index(doc: dict, name: str) -> int:
    return [n["name"] for n in doc["nodes"]].index(name)


def test_the_files_are_there_and_small():
    sizes = {name: (MODELS / name).stat().st_size for name in NAMES}
    assert all(0 < s < 6_000_000 for s in sizes.values()), sizes
    assert sum(sizes.values()) < 10_000_000


def test_arm_glb_structure():
    doc, blob = read_glb("arm.glb")
    check_document(doc, blob)
    assert {n["name"] for n in doc["nodes"]} == {"Arm", "Root", "Shoulder", "Elbow", "Wrist"}
    arm = doc["nodes"][node_index(doc, "Arm")]
    skin = doc["skins"][arm["skin"]]
    assert [doc["nodes"][j]["name"] for j in skin["joints"]] == ["Root", "Shoulder", "Elbow", "Wrist"]
    assert doc["nodes"][skin["skeleton"]]["name"] == "Root"
    assert "translation" not in arm and "rotation" not in arm and "matrix" not in arm   # ignored when skinned
    prim = doc["meshes"][arm["mesh"]]["primitives"][0]
    joints = accessor(doc, blob, prim["attributes"]["JOINTS_0"])
    weights = accessor(doc, blob, prim["attributes"]["WEIGHTS_0"])
    assert joints.dtype in (np.uint8, np.dtype("<u2")) and weights.dtype == np.dtype("<f4")
    assert joints.max() < len(skin["joints"])
    assert (weights >= 0).all() and np.allclose(weights.sum(axis=1), 1.0, atol=1e-6)
    for j, w in zip(joints, weights):
        used = j[w > 0]
        assert len(used) == len(set(used.tolist()))
    # smooth blending: every joint boundary has vertices shared between two joints
    positions = accessor(doc, blob, prim["attributes"]["POSITION"])
    blended = (weights > 0).sum(axis=1) > 1
    assert blended.sum() > len(positions) // 10
    # the bind pose: joint world positions = -(inverse bind translations), straight up +Y
    ibm = accessor(doc, blob, skin["inverseBindMatrices"]).reshape(-1, 4, 4)     # column-major rows
    heights = np.cumsum([doc["nodes"][j].get("translation", [0, 0, 0])[1] for j in skin["joints"]])
    assert np.allclose(-ibm[:, 3, 1], heights, atol=1e-6)
    lo, hi = positions.min(axis=0), positions.max(axis=0)
    assert lo[1] == 0.0 and 0.9 <= hi[1] <= 1.1
    mesh = doc["meshes"][arm["mesh"]]
    assert mesh["extras"]["targetNames"] == ["Squeeze"] and len(prim["targets"]) == 1
    squeeze = accessor(doc, blob, prim["targets"][0]["POSITION"])
    moved = np.linalg.norm(squeeze, axis=1) > 1e-4
    assert moved.any() and positions[moved, 1].min() > 0.75        # the hand only
    pbr = doc["materials"][prim["material"]]["pbrMetallicRoughness"]
    assert pbr["metallicFactor"] == 0.0 and abs(pbr["roughnessFactor"] - 0.5) < 0.05 and "baseColorFactor" in pbr


def test_arm_animations():
    doc, blob = read_glb("arm.glb")
    anims = {a["name"]: a for a in doc["animations"]}
    assert set(anims) == {"Wave", "Bend"}

    def samplers(anim):
        return [(ch, anim["samplers"][ch["sampler"]]) for ch in anim["channels"]]

    def duration(anim):
        return max(float(accessor(doc, blob, s["input"])[-1, 0]) for _, s in samplers(anim))

    assert duration(anims["Wave"]) == pytest.approx(2.0) and duration(anims["Bend"]) == pytest.approx(1.5)
    wave = samplers(anims["Wave"])
    rotations = [(ch, s) for ch, s in wave if ch["target"]["path"] == "rotation"]
    assert len(rotations) >= 3 and all(s["interpolation"] == "LINEAR" for _, s in rotations)
    for _, s in rotations:
        out = accessor(doc, blob, s["output"])
        assert np.array_equal(out[0], out[-1]), "Wave loops: its last key equals its first"
    weights = [(ch, s) for ch, s in wave if ch["target"]["path"] == "weights"]
    assert len(weights) == 1 and weights[0][1]["interpolation"] in ("STEP", "LINEAR")
    assert doc["nodes"][weights[0][0]["target"]["node"]]["name"] == "Arm"
    bend = samplers(anims["Bend"])
    assert bend and all(ch["target"]["path"] == "rotation" and s["interpolation"] == "CUBICSPLINE" for ch, s in bend)
    out = accessor(doc, blob, bend[0][1]["output"])
    assert not np.array_equal(out[0::3], out[2::3]), "in and out tangents differ somewhere"
    everything = {s["interpolation"] for a in doc["animations"] for s in a["samplers"]}
    assert everything == {"STEP", "LINEAR", "CUBICSPLINE"}
    targets = {doc["nodes"][ch["target"]["node"]]["name"] for a in doc["animations"] for ch in a["channels"]}
    assert {"Shoulder", "Elbow", "Wrist"} <= targets


def png_size(data: bytes) -> tuple[int, int]:
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def test_bottle_glb():
    doc, blob = read_glb("bottle.glb")
    check_document(doc, blob)
    materials = {m["name"]: m for m in doc["materials"]}
    assert set(materials) == {"GreenGlass", "LabelPaper", "CapMetal"}
    glass = materials["GreenGlass"]["pbrMetallicRoughness"]
    assert glass["metallicFactor"] == 0.0 and abs(glass["roughnessFactor"] - 0.2) < 0.05
    cap = materials["CapMetal"]
    assert cap["pbrMetallicRoughness"]["metallicFactor"] == 1.0
    assert abs(cap["pbrMetallicRoughness"]["roughnessFactor"] - 0.3) < 0.05
    label_tex = materials["LabelPaper"]["pbrMetallicRoughness"]["baseColorTexture"]["index"]
    for tex in (label_tex, cap["normalTexture"]["index"]):
        image = doc["images"][doc["textures"][tex]["source"]]
        assert image["mimeType"] == "image/png" and "uri" not in image
        view = doc["bufferViews"][image["bufferView"]]
        assert "target" not in view and "byteStride" not in view
        w, h = png_size(blob[view["byteOffset"]:view["byteOffset"] + view["byteLength"]])
        assert 16 <= w <= 1024 and 16 <= h <= 1024
    by_material = {}
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for mesh in doc["meshes"]:
        for prim in mesh["primitives"]:
            by_material[doc["materials"][prim["material"]]["name"]] = prim
            p = accessor(doc, blob, prim["attributes"]["POSITION"])
            lo, hi = np.minimum(lo, p.min(axis=0)), np.maximum(hi, p.max(axis=0))
    assert lo[1] == 0.0 and 0.27 <= hi[1] <= 0.33
    assert {m["name"] for m in doc["meshes"]} == {"Body", "Label", "Cap"}
    uv = accessor(doc, blob, by_material["LabelPaper"]["attributes"]["TEXCOORD_0"])
    assert uv[:, 0].min() == 0.0 and uv[:, 0].max() == 1.0, "the label wraps around once"
    capprim = by_material["CapMetal"]
    assert "TEXCOORD_0" in capprim["attributes"] and "TANGENT" not in capprim["attributes"]


def read_ply(name: str) -> tuple[dict, np.ndarray]:
    data = (MODELS / name).read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    lines = data[:end].decode("ascii").splitlines()
    assert lines[0] == "ply"
    header = {"format": next(line.split()[1] for line in lines if line.startswith("format "))}
    elements = [line.split() for line in lines if line.startswith("element ")]
    assert [e[1] for e in elements] == ["vertex"], "points only, no faces"
    header["count"] = int(elements[0][2])
    props = [line.split()[1:] for line in lines if line.startswith("property ")]
    header["props"] = [p[1] for p in props]
    assert header["props"] == ["x", "y", "z", "nx", "ny", "nz", "red", "green", "blue"]
    assert [p[0] for p in props] == ["float"] * 6 + ["uchar"] * 3
    if header["format"] == "binary_little_endian":
        dtype = np.dtype([(p, "<f4") for p in header["props"][:6]] + [(p, "u1") for p in header["props"][6:]])
        assert len(data) - end == header["count"] * dtype.itemsize
        rec = np.frombuffer(data, dtype, header["count"], end)
        table = np.stack([rec[p].astype(np.float64) for p in header["props"]], -1)
    else:
        assert header["format"] == "ascii"
        table = np.array([row.split() for row in data[end:].decode("ascii").splitlines()], np.float64)
        assert table.shape == (header["count"], 9)
    return header, table


@pytest.mark.parametrize(("name", "fmt", "low", "high"), [("scan.ply", "binary_little_endian", 150_000, 250_000),
                                                        ("scan_small.ply", "ascii", 1_500, 2_500)])
def test_scan_ply(name, fmt, low, high):
    header, table = read_ply(name)
    assert header["format"] == fmt and low <= header["count"] <= high
    xyz, nrm, rgb = table[:, :3], table[:, 3:6], table[:, 6:]
    assert np.allclose(np.linalg.norm(nrm, axis=1), 1.0, atol=1e-4) and (nrm[:, 1] > 0).all()
    assert (rgb >= 0).all() and (rgb <= 255).all() and (rgb == np.round(rgb)).all()
    assert xyz[:, [0, 2]].min() > -0.51 and xyz[:, [0, 2]].max() < 0.51 and xyz[:, 1].min() >= 0
    assert len(np.unique(rgb, axis=0)) > 50, "height-based colours vary"


def test_the_small_scan_is_the_same_shape():
    _, big = read_ply("scan.ply")
    _, small = read_ply("scan_small.ply")
    assert np.allclose(big[:, :3].min(axis=0), small[:, :3].min(axis=0), atol=0.02)
    assert np.allclose(big[:, :3].max(axis=0), small[:, :3].max(axis=0), atol=0.02)


def test_the_generator_makes_the_same_bytes(tmp_path):
    spec = importlib.util.spec_from_file_location("make_models", ROOT / "assets" / "make_models.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    written = module.write_models(tmp_path)
    assert sorted(p.name for p in written) == sorted(NAMES)
    for name in NAMES:
        assert (tmp_path / name).read_bytes() == (MODELS / name).read_bytes(), name
