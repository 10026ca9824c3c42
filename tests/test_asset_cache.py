"""The on-disk mesh cache: hits, misses, invalidation, damage recovery, where it lives."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from ggl_cli.assets import obj as objmod
from ggl_cli.assets.diskcache import CacheStats, MeshDiskCache, default_cache_root
from ggl_cli.assets.registry import load_mesh_file
from ggl_cli.errors import AssetError, Warnings

SCENE_OBJ = ("mtllib scene.mtl\nmtllib gone.mtl\n"
             "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\n"
             "usemtl red\nf 1/1 2/2 3/3\nusemtl blue\nf 1/1 3/3 4/2\nl 1 2\n")
SCENE_MTL = "newmtl red\nKd 1 0 0\nnewmtl blue\nKd 0 0 1\n"


@pytest.fixture
def scene(tmp_path):
    (tmp_path / "scene.mtl").write_text(SCENE_MTL)
    p = tmp_path / "scene.obj"
    p.write_text(SCENE_OBJ)
    return p


@pytest.fixture
def cache(tmp_path):
    return MeshDiskCache(tmp_path / "cache", CacheStats())


def same(a, b):
    for attr in ("positions", "normals", "uvs", "indices"):
        x, y = getattr(a, attr), getattr(b, attr)
        assert x.dtype == y.dtype
        np.testing.assert_array_equal(x, y)
    assert a.groups == b.groups and a.materials == b.materials
    assert a.source_positions == b.source_positions


def messages(w: Warnings):
    return [(d.file, d.line, d.message) for d in w.items]


def test_second_load_hits_and_returns_the_same_mesh(scene, cache):
    w1 = Warnings()
    first = load_mesh_file(scene, w1, disk_cache=cache)
    assert (cache.stats.hits, cache.stats.misses, cache.stats.writes) == (0, 1, 1)
    w2 = Warnings()
    second = load_mesh_file(scene, w2, disk_cache=cache)
    assert (cache.stats.hits, cache.stats.misses, cache.stats.writes) == (1, 1, 1)
    same(first, second)
    uncached = load_mesh_file(scene, Warnings(), use_cache=False)
    same(first, uncached)
    assert second.source == str(scene)
    # the l-record warning (parse time) and the missing MTL warning both come back
    assert messages(w2) == messages(w1)
    assert {d.line for d in w2.items} == {2, 14}
    assert not list((cache.root).rglob("*.tmp"))


def test_warnings_on_a_hit_raise_under_strict(scene, cache):
    load_mesh_file(scene, Warnings(), disk_cache=cache)
    with pytest.raises(AssetError):
        load_mesh_file(scene, Warnings(strict=True), disk_cache=cache)
    assert cache.stats.hits == 1


def test_edits_miss(scene, cache):
    load_mesh_file(scene, Warnings(), disk_cache=cache)
    scene.write_text(SCENE_OBJ.replace("v 1 1 0", "v 2 2 0"))
    m = load_mesh_file(scene, Warnings(), disk_cache=cache)
    assert cache.stats.misses == 2 and 2.0 in m.positions
    (scene.parent / "scene.mtl").write_text(SCENE_MTL.replace("Kd 1 0 0", "Kd 0 1 0"))
    m = load_mesh_file(scene, Warnings(), disk_cache=cache)
    assert cache.stats.misses == 3 and m.materials["red"].diffuse == (0, 1, 0)
    (scene.parent / "gone.mtl").write_text("newmtl extra\n")      # a missing MTL appears
    w = Warnings()
    m = load_mesh_file(scene, w, disk_cache=cache)
    assert cache.stats.misses == 4 and "extra" in m.materials
    assert [d.line for d in w.items] == [14]


def test_touch_without_change_still_hits(scene, cache):
    load_mesh_file(scene, Warnings(), disk_cache=cache)
    st = scene.stat()
    os.utime(scene, ns=(st.st_atime_ns, st.st_mtime_ns + 10 ** 9))
    load_mesh_file(scene, Warnings(), disk_cache=cache)
    assert (cache.stats.hits, cache.stats.misses) == (1, 1)


def test_parser_version_change_misses(scene, cache, monkeypatch):
    load_mesh_file(scene, Warnings(), disk_cache=cache)
    monkeypatch.setattr(objmod, "PARSER_VERSION", objmod.PARSER_VERSION + 1)
    load_mesh_file(scene, Warnings(), disk_cache=cache)
    assert (cache.stats.hits, cache.stats.misses, cache.stats.writes) == (0, 2, 2)
    load_mesh_file(scene, Warnings(), disk_cache=cache)
    assert cache.stats.hits == 1


def _entries(cache):
    return [p for p in cache.root.rglob("*.gglmesh")]


def _lie_about_indices(entry: Path) -> None:
    """Rewrite a well-formed entry whose index array points past the vertices."""
    import json
    data = bytearray(entry.read_bytes())
    n = int.from_bytes(data[8:16], "little")
    header = json.loads(bytes(data[16:16 + n]))
    d = header["arrays"]["indices"]
    count = d["shape"][0] * d["shape"][1]
    idx = np.frombuffer(data, np.uint32, count=count, offset=d["offset"]).copy()
    data[d["offset"]:d["offset"] + idx.nbytes] = (idx + np.uint32(1000)).tobytes()
    entry.write_bytes(bytes(data))


@pytest.mark.parametrize("damage", ["garbage", "truncate", "empty", "bad-index"])
def test_corrupt_entry_is_ignored_and_rewritten(scene, cache, damage):
    first = load_mesh_file(scene, Warnings(), disk_cache=cache)
    [entry] = _entries(cache)
    data = entry.read_bytes()
    if damage == "garbage":
        entry.write_bytes(b"not a zip file" * 10)
    elif damage == "truncate":
        entry.write_bytes(data[: len(data) // 2])
    elif damage == "empty":
        entry.write_bytes(b"")
    else:   # a well-formed entry whose contents lie
        _lie_about_indices(entry)
    again = load_mesh_file(scene, Warnings(), disk_cache=cache)
    same(first, again)
    assert cache.stats.corrupt == 1 and cache.stats.misses == 2 and cache.stats.writes == 2
    load_mesh_file(scene, Warnings(), disk_cache=cache)
    assert cache.stats.hits == 1


def test_xdg_cache_home_is_respected(scene, tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert default_cache_root() == tmp_path / "xdg" / "ggl" / "meshes"
    load_mesh_file(scene, Warnings())                  # default cache object
    assert list((tmp_path / "xdg" / "ggl" / "meshes").rglob("*.gglmesh"))
    stats = CacheStats()
    load_mesh_file(scene, Warnings(), disk_cache=MeshDiskCache(stats=stats))
    assert stats.hits == 1


def test_home_cache_without_xdg(tmp_path, monkeypatch):
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert default_cache_root() == tmp_path / "home" / ".cache" / "ggl" / "meshes"
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/path")      # ignored, per the XDG spec
    assert default_cache_root() == tmp_path / "home" / ".cache" / "ggl" / "meshes"


def test_unwritable_cache_does_not_fail_loads(scene, tmp_path):
    blocker = tmp_path / "blocker"
    blocker.write_text("a file where the cache folder should be")
    c = MeshDiskCache(blocker / "meshes", CacheStats())
    m = load_mesh_file(scene, Warnings(), disk_cache=c)
    assert m.triangle_count == 2 and c.stats.write_errors >= 1 and c.stats.writes == 0


def test_use_cache_false_leaves_no_trace(scene, tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    load_mesh_file(scene, Warnings(), use_cache=False)
    assert not (tmp_path / "xdg").exists()


def test_errors_are_not_cached_and_stay_errors(tmp_path, cache):
    p = tmp_path / "bad.obj"
    p.write_text("v 0 0 0\nf 1 1 0\n")
    for _ in range(2):
        with pytest.raises(AssetError, match=r"bad\.obj:2: "):
            load_mesh_file(p, Warnings(), disk_cache=cache)
    assert cache.stats.writes == 0
    with pytest.raises(AssetError, match="not found"):
        load_mesh_file(tmp_path / "missing.obj", Warnings(), disk_cache=cache)


def test_unknown_mesh_extension_lists_supported(tmp_path, cache):
    p = tmp_path / "model.fbx"
    p.write_bytes(b"Kaydara FBX Binary")
    with pytest.raises(AssetError, match=r"unsupported mesh format.*\.obj"):
        load_mesh_file(p, Warnings(), disk_cache=cache)


def _grid_obj(path: Path, n: int) -> None:
    xs, ys = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, n))
    P = np.column_stack([xs.ravel(), ys.ravel(), np.sin(xs.ravel() * 7) * 0.1])
    i = np.arange(n * n).reshape(n, n) + 1
    a, b, c, d = i[:-1, :-1].ravel(), i[:-1, 1:].ravel(), i[1:, 1:].ravel(), i[1:, :-1].ravel()
    with open(path, "w") as f:
        f.write("".join(f"v {x:.6f} {y:.6f} {z:.6f}\nvt {x:.6f} {y:.6f}\n" for x, y, z in P))
        f.write("".join(f"f {p}/{p} {q}/{q} {r}/{r} {s}/{s}\n" for p, q, r, s in zip(a, b, c, d)))


def test_hit_does_not_parse_again(tmp_path, cache):
    """A hit is served from the cache without running the parser (speed is measured in
    benchmarks/bench_obj.py, not asserted here)."""
    import dataclasses

    from ggl_cli.assets import registry
    p = tmp_path / "grid.obj"
    _grid_obj(p, 40)
    first = load_mesh_file(p, Warnings(), disk_cache=cache)

    def boom(*args, **kwargs):
        raise AssertionError("parser called on a cache hit")
    no_parse = dataclasses.replace(registry.mesh_format_for(p), parse=boom)
    again = cache.load(p, no_parse, Warnings())
    same(first, again)
    assert (cache.stats.hits, cache.stats.misses) == (1, 1)
    p.write_text(p.read_text() + "# edited\n")           # content changed: it must parse
    with pytest.raises(AssertionError, match="parser called"):
        cache.load(p, no_parse, Warnings())
