"""Property test: small valid PLY (ASCII, both binary endians) and STL (ASCII, binary) files
with bytes changed, inserted, deleted, copied or cut off either load as a sane MeshData or
fail with an AssetError naming the file; never another exception. Seeded (derandomized)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from test_ply import ply_bytes
from test_stl import CUBE, stl_ascii, stl_binary

from ggl_cli.assets.meshdata import MeshData
from ggl_cli.assets.ply import parse_ply
from ggl_cli.assets.stl import parse_stl
from ggl_cli.errors import AssetError, Warnings

_VERTS = [(0, 0, 0, 0, 0, 1, 0.0, 0.0, 255, 0, 0), (1, 0, 0, 0, 0, 1, 1.0, 0.0, 0, 255, 0),
          (1, 1, 0, 0, 0, 1, 1.0, 1.0, 0, 0, 255), (0, 1, 0, 0, 0, 1, 0.0, 1.0, 9, 9, 9),
          (2, 0, 1, 1, 0, 0, 0.5, 0.5, 10, 20, 30)]
_VPROPS = [("float", "x"), ("float", "y"), ("float", "z"), ("float", "nx"), ("float", "ny"),
           ("float", "nz"), ("float", "s"), ("float", "t"), ("uchar", "red"), ("uchar", "green"),
           ("uchar", "blue")]


def _ply(fmt: str) -> bytes:
    return ply_bytes(fmt, [
        ("vertex", _VPROPS, _VERTS),
        ("face", [("list", "uchar", "int", "vertex_indices"), ("uchar", "flags")],
         [([0, 1, 2], 0), ([0, 2, 3, 4], 1), ([1, 4, 2], 0), ([0, 1, 2, 3, 4], 2)]),
        ("edge", [("int", "vertex1"), ("list", "ushort", "short", "more")], [(0, [1, 2]), (1, [])]),
        ("tristrips", [("list", "int", "int", "vertex_indices")], [([0, 1, 2, 3, -1, 2, 3, 4],)]),
    ], comments=("fuzz",))


BASES = {
    "ply-ascii": _ply("ascii"),
    "ply-le": _ply("binary_little_endian"),
    "ply-be": _ply("binary_big_endian"),
    "stl-ascii": stl_ascii([("a", CUBE[:3]), ("B", CUBE[3:5] + 2)]),
    "stl-binary": stl_binary(CUBE[:4], header=b"solid but binary"),
}
SPECIAL = b" \n\r\t0123456789-+.eEnai"

mutation = st.tuples(st.sampled_from(["set", "text", "insert", "delete", "cut", "copy"]),
                     st.integers(0, 1 << 20), st.integers(0, 1 << 20), st.binary(min_size=1, max_size=6))


def mutate(data: bytes, ops) -> bytes:
    b = bytearray(data)
    for op, i, j, blob in ops:
        if not b:
            break
        i %= len(b)
        if op == "set":
            b[i] = blob[0]
        elif op == "text":               # characters a text parser looks at
            b[i] = SPECIAL[blob[0] % len(SPECIAL)]
        elif op == "insert":
            b[i:i] = blob
        elif op == "delete":
            del b[i:i + 1 + j % 8]
        elif op == "cut":
            del b[i:]
        else:                            # copy a piece of the file elsewhere
            k = j % len(b)
            b[i:i] = b[k:k + 1 + blob[0] % 40]
    return bytes(b)


def check(parse, name: str, data: bytes) -> None:
    path = Path(f"fuzz-{name}")
    try:
        mesh, links = parse(path, data, Warnings())
    except AssetError as exc:
        event("rejected")
        assert exc.diagnostics and exc.diagnostics[0].file == str(path) and exc.diagnostics[0].message
        return
    event("loaded")
    assert isinstance(mesh, MeshData) and links == []
    n = mesh.vertex_count
    assert n > 0 and mesh.positions.shape == (n, 3) and mesh.normals.shape == (n, 3)
    assert mesh.uvs.shape == (n, 2) and (mesh.colors is None or mesh.colors.shape == (n, 3))
    assert np.isfinite(mesh.positions).all() and np.isfinite(mesh.normals).all()
    assert np.isfinite(mesh.uvs).all()
    assert mesh.indices.dtype == np.uint32 and mesh.indices.shape[1] == {"triangles": 3, "points": 1}[mesh.mode]
    assert int(mesh.indices.max()) < n
    assert sum(g.count for g in mesh.groups) == mesh.indices.shape[0]


def _settings(f):
    return settings(max_examples=200, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow])(f)


@_settings
@given(st.sampled_from(["ply-ascii", "ply-le", "ply-be"]), st.lists(mutation, min_size=1, max_size=5))
def test_mutated_ply_loads_or_fails_cleanly(name, ops):
    check(parse_ply, name, mutate(BASES[name], ops))


@_settings
@given(st.sampled_from(["ply-le", "ply-be"]), st.integers(0, 400), st.binary(min_size=1, max_size=4))
def test_binary_ply_body_bytes_overwritten(name, at, blob):
    """Counts, indices and floats of the body replaced: lists too long, negative, NaN..."""
    data = BASES[name]
    body = data.index(b"end_header\n") + 11
    i = body + at % (len(data) - body)
    check(parse_ply, name, data[:i] + blob + data[i + len(blob):])


@_settings
@given(st.sampled_from(["stl-ascii", "stl-binary"]), st.lists(mutation, min_size=1, max_size=5))
def test_mutated_stl_loads_or_fails_cleanly(name, ops):
    check(parse_stl, name, mutate(BASES[name], ops))


@_settings
@given(st.integers(0, 400), st.binary(min_size=1, max_size=4))
def test_binary_stl_bytes_overwritten(at, blob):
    data = BASES["stl-binary"]
    i = at % len(data)
    check(parse_stl, "stl-binary", data[:i] + blob + data[i + len(blob):])


def test_bases_are_valid():
    for name, data in BASES.items():
        mesh, _ = (parse_stl if name.startswith("stl") else parse_ply)(Path(name), data, Warnings())
        assert mesh.triangle_count > 0, name
