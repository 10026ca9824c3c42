"""Every OBJ under the shared real-world asset folder loads (or is rejected) as expected.

The expectation table was written from an independent count (``_count_obj`` below: ``v``
records, the sum of ``corners - 2`` over ``f`` records, the distinct ``usemtl`` names in force
at faces), not from the loader; ``test_table_matches_independent_count`` re-derives it so an
asset change can't silently make the table stale. Deliberately invalid files must be
rejected with an AssetError whose message reads ``file:line: ...`` at the line given here.
Any other exception fails the test: a real file must never produce a traceback.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from conftest import require

from ggl_cli.assets.obj import load_obj
from ggl_cli.errors import AssetError, Warnings

ASSETS = Path(__file__).resolve().parents[2] / "shared" / "assets"

# relative path -> (v records, triangles, material groups) or ("error", line)
EXPECTED: dict[str, tuple] = {
    "assimp-spider/spider.obj": (762, 1368, 4),
    "cornell-box-mcguire/CornellBox-Original.obj": (72, 36, 8),
    "fuze/fuze.obj": (502, 1000, 1),
    "kenney-hexagon-kit/Models/OBJ format/bridge.obj": (245, 816, 1),
    "kenney-hexagon-kit/Models/OBJ format/building-archery.obj": (376, 1256, 1),
    "kenney-hexagon-kit/Models/OBJ format/building-cabin.obj": (315, 900, 1),
    "kenney-hexagon-kit/Models/OBJ format/building-castle.obj": (534, 1932, 1),
    "kenney-hexagon-kit/Models/OBJ format/building-dock.obj": (188, 564, 1),
    "kenney-hexagon-kit/Models/OBJ format/building-farm.obj": (112, 372, 1),
    "kenney-hexagon-kit/Models/OBJ format/building-house.obj": (234, 704, 1),
    "kenney-hexagon-kit/Models/OBJ format/building-market.obj": (331, 1188, 1),
    "kenney-hexagon-kit/Models/OBJ format/building-mill.obj": (300, 828, 1),
    "kenney-hexagon-kit/Models/OBJ format/building-mine.obj": (211, 688, 1),
    "kenney-hexagon-kit/Models/OBJ format/building-port.obj": (250, 732, 1),
    "kenney-hexagon-kit/Models/OBJ format/building-sheep.obj": (520, 1544, 1),
    "kenney-hexagon-kit/Models/OBJ format/building-smelter.obj": (292, 872, 1),
    "kenney-hexagon-kit/Models/OBJ format/building-tower.obj": (326, 1056, 1),
    "kenney-hexagon-kit/Models/OBJ format/building-village.obj": (264, 812, 1),
    "kenney-hexagon-kit/Models/OBJ format/building-wall.obj": (412, 1356, 1),
    "kenney-hexagon-kit/Models/OBJ format/building-walls.obj": (652, 2416, 1),
    "kenney-hexagon-kit/Models/OBJ format/building-watermill.obj": (377, 1036, 1),
    "kenney-hexagon-kit/Models/OBJ format/building-wizard-tower.obj": (591, 1936, 1),
    "kenney-hexagon-kit/Models/OBJ format/dirt-lumber.obj": (228, 688, 1),
    "kenney-hexagon-kit/Models/OBJ format/dirt.obj": (12, 40, 1),
    "kenney-hexagon-kit/Models/OBJ format/grass-forest.obj": (308, 896, 1),
    "kenney-hexagon-kit/Models/OBJ format/grass-hill.obj": (249, 696, 1),
    "kenney-hexagon-kit/Models/OBJ format/grass.obj": (20, 64, 1),
    "kenney-hexagon-kit/Models/OBJ format/path-corner-sharp.obj": (30, 86, 1),
    "kenney-hexagon-kit/Models/OBJ format/path-corner.obj": (28, 80, 1),
    "kenney-hexagon-kit/Models/OBJ format/path-crossing.obj": (63, 188, 1),
    "kenney-hexagon-kit/Models/OBJ format/path-end.obj": (16, 44, 1),
    "kenney-hexagon-kit/Models/OBJ format/path-intersectionA.obj": (36, 104, 1),
    "kenney-hexagon-kit/Models/OBJ format/path-intersectionB.obj": (35, 102, 1),
    "kenney-hexagon-kit/Models/OBJ format/path-intersectionC.obj": (35, 102, 1),
    "kenney-hexagon-kit/Models/OBJ format/path-intersectionD.obj": (45, 132, 1),
    "kenney-hexagon-kit/Models/OBJ format/path-intersectionE.obj": (45, 132, 1),
    "kenney-hexagon-kit/Models/OBJ format/path-intersectionF.obj": (40, 118, 1),
    "kenney-hexagon-kit/Models/OBJ format/path-intersectionG.obj": (56, 164, 1),
    "kenney-hexagon-kit/Models/OBJ format/path-intersectionH.obj": (44, 128, 1),
    "kenney-hexagon-kit/Models/OBJ format/path-square-end.obj": (26, 74, 1),
    "kenney-hexagon-kit/Models/OBJ format/path-square.obj": (36, 104, 1),
    "kenney-hexagon-kit/Models/OBJ format/path-start.obj": (24, 68, 1),
    "kenney-hexagon-kit/Models/OBJ format/path-straight.obj": (24, 68, 1),
    "kenney-hexagon-kit/Models/OBJ format/river-corner-sharp.obj": (107, 268, 1),
    "kenney-hexagon-kit/Models/OBJ format/river-corner.obj": (105, 272, 1),
    "kenney-hexagon-kit/Models/OBJ format/river-crossing.obj": (199, 480, 1),
    "kenney-hexagon-kit/Models/OBJ format/river-end.obj": (62, 184, 1),
    "kenney-hexagon-kit/Models/OBJ format/river-intersectionA.obj": (124, 316, 1),
    "kenney-hexagon-kit/Models/OBJ format/river-intersectionB.obj": (139, 436, 1),
    "kenney-hexagon-kit/Models/OBJ format/river-intersectionC.obj": (136, 318, 1),
    "kenney-hexagon-kit/Models/OBJ format/river-intersectionD.obj": (172, 392, 1),
    "kenney-hexagon-kit/Models/OBJ format/river-intersectionE.obj": (169, 384, 1),
    "kenney-hexagon-kit/Models/OBJ format/river-intersectionF.obj": (140, 368, 1),
    "kenney-hexagon-kit/Models/OBJ format/river-intersectionG.obj": (187, 444, 1),
    "kenney-hexagon-kit/Models/OBJ format/river-intersectionH.obj": (147, 364, 1),
    "kenney-hexagon-kit/Models/OBJ format/river-start.obj": (77, 224, 1),
    "kenney-hexagon-kit/Models/OBJ format/river-straight.obj": (81, 240, 1),
    "kenney-hexagon-kit/Models/OBJ format/sand-desert.obj": (172, 492, 1),
    "kenney-hexagon-kit/Models/OBJ format/sand-rocks.obj": (60, 164, 1),
    "kenney-hexagon-kit/Models/OBJ format/sand.obj": (20, 64, 1),
    "kenney-hexagon-kit/Models/OBJ format/stone-hill.obj": (106, 268, 1),
    "kenney-hexagon-kit/Models/OBJ format/stone-mountain.obj": (146, 420, 1),
    "kenney-hexagon-kit/Models/OBJ format/stone-rocks.obj": (160, 536, 1),
    "kenney-hexagon-kit/Models/OBJ format/stone.obj": (20, 64, 1),
    "kenney-hexagon-kit/Models/OBJ format/unit-house.obj": (46, 160, 1),
    "kenney-hexagon-kit/Models/OBJ format/unit-mansion.obj": (80, 260, 1),
    "kenney-hexagon-kit/Models/OBJ format/unit-mill.obj": (150, 316, 1),
    "kenney-hexagon-kit/Models/OBJ format/unit-ship-large.obj": (102, 324, 1),
    "kenney-hexagon-kit/Models/OBJ format/unit-ship.obj": (76, 248, 1),
    "kenney-hexagon-kit/Models/OBJ format/unit-tower.obj": (113, 452, 1),
    "kenney-hexagon-kit/Models/OBJ format/unit-tree.obj": (36, 104, 1),
    "kenney-hexagon-kit/Models/OBJ format/unit-wall-tower.obj": (84, 328, 1),
    "kenney-hexagon-kit/Models/OBJ format/water-island.obj": (54, 168, 1),
    "kenney-hexagon-kit/Models/OBJ format/water-rocks.obj": (116, 328, 1),
    "kenney-hexagon-kit/Models/OBJ format/water.obj": (12, 40, 1),
    "mglw-box/box-C3F_V3F.obj": (8, 12, 1),
    "mglw-box/box-N3F_V3F.obj": (8, 12, 1),
    "mglw-box/box-T2F_C3F_V3F.obj": (8, 12, 1),
    "mglw-box/box-T2F_N3F_V3F.obj": (8, 12, 1),
    "mglw-box/box-T2F_V3F.obj": (8, 12, 1),
    "mglw-box/box-V3F.obj": (8, 12, 1),
    "mglw-crate/crate.obj": (8, 12, 1),
    "spot/spot_control_mesh.obj": (188, 372, 1),
    "spot/spot_quadrangulated.obj": (2930, 5856, 1),
    "spot/spot_triangulated.obj": (2930, 5856, 1),
    "tinyobjloader-models/catmark_torus_creases0.obj": (32, 64, 1),
    "tinyobjloader-models/colorspace-issue-184.obj": (3, 1, 1),
    "tinyobjloader-models/cornell_box.obj": (76, 36, 4),
    "tinyobjloader-models/cornell_box_multimaterial.obj": (76, 36, 4),
    "tinyobjloader-models/cube-vertex-w-component.obj": (8, 12, 3),
    "tinyobjloader-models/cube-vertexcol.obj": (8, 12, 3),
    "tinyobjloader-models/cube.obj": (8, 12, 3),
    "tinyobjloader-models/invalid-face-definition.obj": ("error", 15),
    "tinyobjloader-models/invalid-relative-texture-index.obj": ("error", 2),
    "tinyobjloader-models/invalid-relative-vertex-index.obj": ("error", 1),
    "tinyobjloader-models/issue-138.obj": (8, 12, 2),
    "tinyobjloader-models/issue-140-zero-face-idx.obj": ("error", 16),
    "tinyobjloader-models/issue-161-inconsistent-f.obj": (8, 12, 1),
    "tinyobjloader-models/issue-162-smoothing-group.obj": (8, 12, 2),
    "tinyobjloader-models/issue-235-usemtl-then-o.obj": (8, 2, 2),
    "tinyobjloader-models/issue-244-mtl-searchpaths.obj": (8, 2, 2),
    "tinyobjloader-models/issue-246-usemtl-whitespace.obj": (8, 1, 1),
    "tinyobjloader-models/issue-248-texres-texopt.obj": (8, 12, 3),
    "tinyobjloader-models/issue-295-trianguation-failure.obj": (16, 28, 1),
    "tinyobjloader-models/issue-319-002.obj": (20, 14, 1),
    "tinyobjloader-models/issue-319-003.obj": (10, 8, 1),
    "tinyobjloader-models/issue-330.obj": (7, 3, 1),
    "tinyobjloader-models/issue-356-leading-spaces-newmtl.obj": ("error", 2),
    "tinyobjloader-models/issue-92.obj": (3, 1, 1),
    "tinyobjloader-models/issue-95-2.obj": (3, 1, 1),
    "tinyobjloader-models/issue-95.obj": (3, 1, 1),
    "tinyobjloader-models/leading-decimal-dot-issue-201.obj": (3, 1, 1),
    "tinyobjloader-models/leading-zero-in-exponent-notation-issue-210.obj": (3, 1, 1),
    "tinyobjloader-models/line-prim.obj": ("error", 16),
    "tinyobjloader-models/map-bump.obj": (218, 400, 2),
    "tinyobjloader-models/missing_material_file.obj": (76, 36, 4),
    "tinyobjloader-models/mtl filename with whitespace issue46.obj": (8, 12, 1),
    "tinyobjloader-models/mtllib-multiple-files-issue-112.obj": (3, 1, 1),
    "tinyobjloader-models/no_material.obj": (76, 36, 1),
    "tinyobjloader-models/norm-texopt.obj": (3, 1, 1),
    "tinyobjloader-models/pbr-mat-ext.obj": (4, 2, 1),
    "tinyobjloader-models/points-prim.obj": ("error", 15),
    "tinyobjloader-models/refl.obj": (8, 12, 3),
    "tinyobjloader-models/skin-weight.obj": (8, 12, 3),
    "tinyobjloader-models/smoothing-group-two-squares.obj": (6, 3, 1),
    "tinyobjloader-models/smoothing-normal.obj": (8, 6, 1),
    "tinyobjloader-models/test-nan.obj": ("error", 12),
    "tinyobjloader-models/texture-filename-with-whitespace.obj": (8, 12, 3),
    "tinyobjloader-models/texture-options-issue-85.obj": (3, 1, 1),
    "tinyobjloader-models/tr-and-d-issue-43.obj": (218, 400, 2),
    "tinyobjloader-models/usemtl-issue-104.obj": (12, 6, 1),
    "tinyobjloader-models/usemtl-issue-68.obj": (218, 400, 2),
}


def _need_assets() -> None:
    require(ASSETS.is_dir(), f"shared assets folder missing: {ASSETS}")


def _all_objs() -> list[str]:
    if not ASSETS.is_dir():
        return sorted(EXPECTED)
    return sorted(p.relative_to(ASSETS).as_posix() for p in ASSETS.rglob("*.obj"))


def _lines(path: Path) -> list[list[str]]:
    text = path.read_bytes().decode("utf-8", "replace").replace("\r", "\n")
    text = text.replace("\\\n", " ")
    return [ln.split() for ln in text.split("\n") if ln.split()]


def _count_obj(path: Path) -> tuple[int, int, int]:
    """Independent count: v records, sum(corners - 2) over faces, materials used by faces."""
    nv = tris = 0
    cur = None
    mats = set()
    for parts in _lines(path):
        if parts[0] == "v":
            nv += 1
        elif parts[0] == "f":
            tris += len(parts) - 3
            mats.add(cur)
        elif parts[0] == "usemtl":
            cur = " ".join(parts[1:])
    return nv, tris, len(mats)


def _polygon_area(path: Path) -> float:
    """Independent total polygon area (Newell vector area), before any triangulation."""
    vs: list[list[float]] = []
    total = 0.0
    for parts in _lines(path):
        if parts[0] == "v":
            vs.append([float(x) for x in parts[1:4]])
        elif parts[0] == "f":
            idx = []
            for c in parts[1:]:
                i = int(c.split("/")[0])
                idx.append(i - 1 if i > 0 else len(vs) + i)
            P = np.array([vs[i] for i in idx])
            Q = P - P.mean(axis=0)
            total += float(np.linalg.norm(np.cross(Q, np.roll(Q, -1, axis=0)).sum(axis=0))) / 2
    return total


def test_table_covers_every_obj():
    _need_assets()
    found = set(_all_objs())
    assert found == set(EXPECTED), (
        f"not in the table: {sorted(found - set(EXPECTED))}; "
        f"table entries without a file: {sorted(set(EXPECTED) - found)}")


@pytest.mark.parametrize("rel", sorted(k for k, v in EXPECTED.items() if v[0] != "error"))
def test_table_matches_independent_count(rel):
    _need_assets()
    assert _count_obj(ASSETS / rel) == EXPECTED[rel]


@pytest.mark.parametrize("rel", _all_objs())
def test_real_obj(rel):
    _need_assets()
    path = ASSETS / rel
    expected = EXPECTED.get(rel)
    assert expected is not None, f"{rel}: add it to EXPECTED"
    warnings = Warnings()
    try:
        mesh = load_obj(path, warnings)
    except AssetError as e:
        if expected[0] != "error":
            pytest.fail(f"{rel} was rejected: {e.format()}")
        text = e.format()
        assert re.match(rf"^{re.escape(str(path))}:{expected[1]}: \S", text), text
        return
    except Exception as e:      # never a traceback
        pytest.fail(f"{rel}: {type(e).__name__} instead of a result or AssetError: {e}")
    assert expected[0] != "error", f"{rel} should have been rejected"
    nv, ntri, nmat = expected
    assert mesh.source_positions == nv
    assert mesh.triangle_count == ntri
    assert len(mesh.groups) == nmat

    # structural invariants
    n = mesh.vertex_count
    assert mesh.positions.dtype == np.float32 and mesh.positions.shape == (n, 3)
    assert mesh.normals.dtype == np.float32 and mesh.normals.shape == (n, 3)
    assert mesh.uvs.dtype == np.float32 and mesh.uvs.shape == (n, 2)
    assert mesh.indices.dtype == np.uint32 and mesh.indices.shape == (ntri, 3)
    assert np.isfinite(mesh.positions).all() and np.isfinite(mesh.uvs).all()
    assert int(mesh.indices.max()) < n
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-4)
    start = 0
    for g in mesh.groups:
        assert g.start == start
        assert g.material is None or g.material in mesh.materials
        start += g.count
    assert start == ntri

    # triangulation keeps the polygons' area (equal for planar polygons; a little more for
    # bent quads, never less)
    P = mesh.positions.astype(np.float64)[mesh.indices]
    area = float(np.linalg.norm(np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]), axis=1).sum()) / 2
    ref = _polygon_area(path)
    assert area >= ref * (1 - 1e-5) - 1e-9
    assert area <= ref * 1.05 + 1e-9
