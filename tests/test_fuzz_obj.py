"""Property test: any OBJ-like text (valid and broken records mixed) loads or fails with an
AssetError naming the file (and line); never another exception. Meshes that load are sane."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from ggl_cli.assets.obj import load_obj
from ggl_cli.errors import AssetError, Warnings

good_num = st.floats(-10, 10, allow_nan=False).map(lambda f: f"{f:.3f}")
bad_num = st.sampled_from(["nan", "inf", "1e400", "x", "", "0x10", "-0"])
num = st.one_of(good_num, good_num, good_num, good_num, st.integers(-3, 3).map(str), bad_num)   # mostly valid
good_idx = st.integers(1, 3).map(str)
idx = st.one_of(good_idx, good_idx, good_idx, st.integers(-6, 8).map(str),
                st.sampled_from(["0", "a", "", "99999999999"]))
corner = st.one_of(idx, st.tuples(idx, idx).map("/".join), st.tuples(idx, idx).map(lambda t: f"{t[0]}//{t[1]}"),
                   st.tuples(idx, idx, idx).map("/".join))
line = st.one_of(
    st.lists(num, min_size=2, max_size=7).map(lambda xs: "v " + " ".join(xs)),
    st.lists(num, min_size=1, max_size=3).map(lambda xs: "vt " + " ".join(xs)),
    st.lists(num, min_size=2, max_size=4).map(lambda xs: "vn " + " ".join(xs)),
    st.lists(corner, min_size=1, max_size=7).map(lambda cs: "f " + " ".join(cs)),
    st.lists(good_idx, min_size=3, max_size=6).map(lambda cs: "f " + " ".join(cs)),
    st.lists(good_idx, min_size=3, max_size=6).map(lambda cs: "f " + " ".join(cs)),
    st.sampled_from(["usemtl a", "usemtl b", "s 1", "s off", "o x", "g y", "mtllib none.mtl", "l 1 2", "p 1",
                     "# c", "", "\\", "vp 0 0", "f", "v", "\t f 1 2 3 ", "\x00", "é"]),
)
@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.lists(num, min_size=3, max_size=3).map(lambda xs: "v " + " ".join(xs)), min_size=0, max_size=6),
       st.lists(line, max_size=25), st.sampled_from(["\n", "\r\n"]))
def test_any_obj_text_loads_or_fails_cleanly(tmp_path_factory, vertices, lines, eol):
    path = tmp_path_factory.mktemp("obj") / "m.obj"
    path.write_bytes(eol.join(vertices + lines).encode("utf-8", "surrogatepass") + eol.encode())
    try:
        mesh = load_obj(path, Warnings())
        event("loaded")
    except AssetError as exc:
        event("rejected")
        text = exc.format()
        assert text.startswith(str(path)) and exc.diagnostics[0].message
        return
    assert mesh.triangle_count > 0
    assert mesh.indices.max() < mesh.vertex_count
    assert np.isfinite(mesh.positions).all() and np.isfinite(mesh.normals).all()
    assert sum(g.count for g in mesh.groups) == mesh.triangle_count


@st.composite
def valid_objs(draw):
    nv = draw(st.integers(3, 8))
    lines = ["v " + " ".join(f"{draw(st.floats(-5, 5, allow_nan=False)):.4f}" for _ in range(3)) for _ in range(nv)]
    for _ in range(draw(st.integers(1, 8))):
        corners = draw(st.lists(st.integers(1, nv), min_size=3, max_size=min(nv, 6), unique=True))
        if draw(st.booleans()):
            corners = [c - nv - 1 for c in corners]          # relative indices
        lines.append("f " + " ".join(map(str, corners)))
        lines.append(draw(st.sampled_from(["", "s 1", "s off", "usemtl a", "g g1", "# note"])))
    return "\n".join(lines) + "\n", nv


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(valid_objs())
def test_valid_obj_text_gives_a_sane_mesh(tmp_path_factory, case):
    text, _nv = case
    path = tmp_path_factory.mktemp("obj") / "m.obj"
    path.write_text(text)
    try:
        mesh = load_obj(path, Warnings())
    except AssetError as exc:                 # only when every face is degenerate (collinear)
        assert "no triangles" in exc.format() or "degenerate" in exc.format(), exc.format()
        return
    faces = [ln.split()[1:] for ln in text.splitlines() if ln.startswith("f ")]
    assert mesh.triangle_count <= sum(len(f) - 2 for f in faces)
    assert mesh.indices.max() < mesh.vertex_count
    assert np.isfinite(mesh.normals).all()
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-4)
    assert sum(g.count for g in mesh.groups) == mesh.triangle_count
