"""The mesh cache's size cap (LRU pruning, safe with several processes), its memory-mapped
entries, and the ``ggl cache info`` / ``ggl cache clear`` commands."""

from __future__ import annotations

import json
import multiprocessing
import os
import time
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from ggl_cli.assets import diskcache as dc
from ggl_cli.assets.diskcache import CacheStats, MeshDiskCache, cache_limit, prune_cache, scan_cache
from ggl_cli.assets.registry import load_mesh_file
from ggl_cli.cli.main import app
from ggl_cli.errors import Warnings

MB = 1024 * 1024


def write_obj(path: Path, n: int, colors: bool = False, seed: int = 0) -> Path:
    """An n x n grid OBJ (each one different with ``seed``)."""
    rng = np.random.default_rng(seed)
    xs, ys = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, n))
    z = rng.random(n * n) * 0.1
    lines = []
    for x, y, zz in zip(xs.ravel(), ys.ravel(), z):
        c = f" {x:.3f} {y:.3f} 0.5" if colors else ""
        lines.append(f"v {x:.5f} {y:.5f} {zz:.5f}{c}\nvt {x:.4f} {y:.4f}")
    i = np.arange(n * n).reshape(n, n) + 1
    for a, b, c, d in zip(i[:-1, :-1].ravel(), i[:-1, 1:].ravel(), i[1:, 1:].ravel(),
                          i[1:, :-1].ravel()):
        lines.append(f"f {a}/{a} {b}/{b} {c}/{c} {d}/{d}")
    path.write_text("\n".join(lines) + "\n")
    return path


def entries(root: Path) -> list[Path]:
    return sorted(root.rglob("*.gglmesh"))


def age(path: Path, seconds_ago: float) -> None:
    t = time.time() - seconds_ago
    os.utime(path, (t, t))


def total(root: Path) -> int:
    return sum(f.size for f in scan_cache(root))


# ----------------------------------------------------------------------------- entries

@pytest.fixture(params=["mapped", "read"])
def mapped(request, monkeypatch):
    """Both ways an entry is read: memory-mapped (big ones) and read into memory (small)."""
    monkeypatch.setattr(dc, "MMAP_MIN_BYTES", 0 if request.param == "mapped" else 1 << 40)
    return request.param


def test_hit_is_read_only_and_carries_its_bounds(tmp_path, mapped):
    p = write_obj(tmp_path / "g.obj", 20)
    cache = MeshDiskCache(tmp_path / "c", CacheStats())
    first = load_mesh_file(p, Warnings(), disk_cache=cache)
    hit = load_mesh_file(p, Warnings(), disk_cache=cache)
    assert cache.stats.hits == 1
    for attr in ("positions", "normals", "uvs", "indices"):
        np.testing.assert_array_equal(getattr(first, attr), getattr(hit, attr))
        assert not getattr(hit, attr).flags.writeable
    # the stored bounding sphere is the one computed from the positions
    c0, r0 = first.bounding_sphere()
    c1, r1 = hit.bounding_sphere()
    assert c1.dtype == np.float32 and np.array_equal(c0, c1) and r0 == r1
    fresh = type(hit)(positions=np.array(hit.positions), normals=hit.normals, uvs=hit.uvs,
                      indices=hit.indices)
    c2, r2 = fresh.bounding_sphere()
    assert np.array_equal(c1, c2) and r1 == r2
    # the GPU layout is stored: positions, normals, uvs are views of it, nothing copied
    v = hit.vertex_array()
    owner = v
    while isinstance(owner, np.ndarray):
        owner = owner.base
    owner = owner.obj if isinstance(owner, memoryview) else owner
    assert type(owner).__name__ == ("mmap" if mapped == "mapped" else "bytes")
    assert v.shape == (hit.vertex_count, 8) and v.flags.c_contiguous
    assert np.shares_memory(v, hit.positions) and np.shares_memory(v, hit.uvs)
    np.testing.assert_array_equal(v, first.vertex_array())


def test_a_miss_returns_the_same_layout_as_a_hit(tmp_path):
    p = write_obj(tmp_path / "g.obj", 9, colors=True)
    cache = MeshDiskCache(tmp_path / "c", CacheStats())
    miss = load_mesh_file(p, Warnings(), disk_cache=cache)
    plain = load_mesh_file(p, Warnings(), use_cache=False)
    assert cache.stats.misses == 1
    v = miss.vertex_array()
    for attr in ("positions", "normals", "uvs", "colors"):
        np.testing.assert_array_equal(getattr(miss, attr), getattr(plain, attr))
        assert np.shares_memory(getattr(miss, attr), v)
    c0, r0 = plain.bounding_sphere()
    c1, r1 = miss.bounding_sphere()
    assert np.array_equal(c0, c1) and r0 == r1
    np.testing.assert_array_equal(v, plain.vertex_array())


def test_vertex_colours_round_trip(tmp_path, mapped):
    p = write_obj(tmp_path / "c.obj", 6, colors=True)
    cache = MeshDiskCache(tmp_path / "c", CacheStats())
    first = load_mesh_file(p, Warnings(), disk_cache=cache)
    hit = load_mesh_file(p, Warnings(), disk_cache=cache)
    assert cache.stats.hits == 1 and first.colors is not None and hit.colors is not None
    np.testing.assert_array_equal(first.colors, hit.colors)
    assert hit.vertex_array().shape == (hit.vertex_count, 11)


def test_a_mapped_mesh_survives_its_entry_being_deleted(tmp_path, mapped):
    p = write_obj(tmp_path / "g.obj", 12)
    cache = MeshDiskCache(tmp_path / "c", CacheStats())
    load_mesh_file(p, Warnings(), disk_cache=cache)
    hit = load_mesh_file(p, Warnings(), disk_cache=cache)
    expected = np.array(hit.positions)
    dc.clear_cache(cache.root)              # what another process's prune or clear does
    assert not entries(cache.root)
    np.testing.assert_array_equal(hit.positions, expected)
    again = load_mesh_file(p, Warnings(), disk_cache=cache)    # index still there: a miss
    assert (cache.stats.misses, cache.stats.corrupt) == (2, 0)
    np.testing.assert_array_equal(again.positions, expected)


def test_an_entry_gone_before_it_is_opened_is_a_plain_miss(tmp_path):
    p = write_obj(tmp_path / "g.obj", 8)
    cache = MeshDiskCache(tmp_path / "c", CacheStats())
    load_mesh_file(p, Warnings(), disk_cache=cache)
    [e] = entries(cache.root)
    e.unlink()
    load_mesh_file(p, Warnings(), disk_cache=cache)
    assert (cache.stats.misses, cache.stats.corrupt, cache.stats.writes) == (2, 0, 2)


def test_old_format_index_records_are_not_trusted(tmp_path):
    p = write_obj(tmp_path / "g.obj", 8)
    cache = MeshDiskCache(tmp_path / "c", CacheStats())
    load_mesh_file(p, Warnings(), disk_cache=cache)
    [idx] = (cache.root / "index").iterdir()
    rec = json.loads(idx.read_text())
    rec["format"] = 1
    rec["key"] = "0" * 64
    idx.write_text(json.dumps(rec))
    load_mesh_file(p, Warnings(), disk_cache=cache)          # re-hashes: the real key hits
    assert cache.stats.hits == 1


# ----------------------------------------------------------------------------- the cap

@pytest.mark.parametrize("value,expected,noted", [
    (None, dc.DEFAULT_MAX_MB * MB, False), ("", dc.DEFAULT_MAX_MB * MB, False),
    ("100", 100 * MB, False), ("0.5", MB // 2, False), ("0", 0, False),
    ("abc", dc.DEFAULT_MAX_MB * MB, True), ("-1", dc.DEFAULT_MAX_MB * MB, True),
    ("inf", dc.DEFAULT_MAX_MB * MB, True),
])
def test_cap_from_the_environment(monkeypatch, value, expected, noted):
    if value is None:
        monkeypatch.delenv("GGL_CACHE_MAX_MB", raising=False)
    else:
        monkeypatch.setenv("GGL_CACHE_MAX_MB", value)
    cap, note = cache_limit()
    assert cap == expected and (note is not None) is noted
    assert MeshDiskCache("x").max_bytes == expected
    if noted:
        assert "GGL_CACHE_MAX_MB" in note


def test_a_hit_marks_entry_and_index_as_just_used(tmp_path):
    p = write_obj(tmp_path / "g.obj", 8)
    cache = MeshDiskCache(tmp_path / "c", CacheStats())
    load_mesh_file(p, Warnings(), disk_cache=cache)
    [e] = entries(cache.root)
    [i] = (cache.root / "index").iterdir()
    age(e, 3600)
    age(i, 3600)
    load_mesh_file(p, Warnings(), disk_cache=cache)
    assert cache.stats.hits == 1
    assert time.time() - e.stat().st_mtime < 60 and time.time() - i.stat().st_mtime < 60


def entry_for(cache: MeshDiskCache, obj: Path) -> Path:
    """The entry file of ``obj``, by way of its index record."""
    for f in (cache.root / "index").iterdir():
        rec = json.loads(f.read_text())
        if rec["path"] == os.path.abspath(obj):
            return cache.entry_path(rec["key"])
    raise AssertionError(f"no index record for {obj}")


def test_least_recently_used_entries_go_first(tmp_path):
    objs = [write_obj(tmp_path / f"m{k}.obj", 14, seed=k) for k in range(5)]
    root = tmp_path / "c"
    roomy = MeshDiskCache(root, CacheStats(), max_bytes=1 << 40)
    for k in range(4):
        load_mesh_file(objs[k], Warnings(), disk_cache=roomy)
    entry = {k: entry_for(roomy, objs[k]) for k in range(4)}
    for k in range(4):                      # m(k) last used 4 - k hours ago: m0 the oldest
        age(entry[k], (4 - k) * 3600)
    load_mesh_file(objs[0], Warnings(), disk_cache=roomy)      # a hit: m0 is now the newest
    one = max(e.stat().st_size for e in entry.values())
    cap = int(4.5 * one)                    # room for four entries, not five
    cache = MeshDiskCache(root, CacheStats(), max_bytes=cap)
    load_mesh_file(objs[4], Warnings(), disk_cache=cache)      # the write that prunes
    entry[4] = entry_for(cache, objs[4])
    left = set(entries(root))
    assert cache.stats.writes == 1 and cache.stats.pruned >= 1 and cache.stats.pruned_bytes > 0
    assert entry[4] in left and entry[0] in left               # just written, just used
    assert entry[1] not in left                                # the least recently used
    assert total(root) <= 0.9 * cap                            # down to 90% of the cap
    assert entry[3] in left                                    # and no further than that


def test_an_entry_bigger_than_the_cap_is_not_stored(tmp_path):
    p = write_obj(tmp_path / "g.obj", 10)
    cache = MeshDiskCache(tmp_path / "c", CacheStats(), max_bytes=1000)
    for _ in range(2):
        m = load_mesh_file(p, Warnings(), disk_cache=cache)
        assert m.triangle_count == 2 * 81
    assert (cache.stats.misses, cache.stats.writes, cache.stats.too_large) == (2, 0, 2)
    assert not entries(cache.root)


def test_cap_zero_stores_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv("GGL_CACHE_MAX_MB", "0")
    cache = MeshDiskCache(tmp_path / "c", CacheStats())
    load_mesh_file(write_obj(tmp_path / "g.obj", 4), Warnings(), disk_cache=cache)
    assert cache.stats.writes == 0 and not entries(cache.root)


def test_files_being_written_are_never_pruned(tmp_path):
    p = write_obj(tmp_path / "g.obj", 8)
    cache = MeshDiskCache(tmp_path / "c", CacheStats())
    load_mesh_file(p, Warnings(), disk_cache=cache)
    [e] = entries(cache.root)
    key = e.stem
    young = e.parent / f".{key}.gglmesh.abc123.tmp"        # another process writing it now
    stale = e.parent / f".{'1' * 64}.gglmesh.zzz.tmp"      # a writer killed long ago
    young.write_bytes(b"x" * 5000)
    stale.write_bytes(b"x" * 5000)
    age(stale, 2 * dc.STALE_TEMP_S)
    unrelated = cache.root / "README"                       # not the cache's: never touched
    unrelated.write_text("mine")
    report = prune_cache(cache.root, 0)
    assert report.files == 3 and young.exists() and unrelated.exists()
    assert not stale.exists() and not e.exists()


def test_old_format_entries_are_listed_pruned_and_cleared(tmp_path):
    root = tmp_path / "c"
    old = root / "ab" / ("ab" + "0" * 62 + ".npz")
    old.parent.mkdir(parents=True)
    old.write_bytes(b"\0" * 4096)
    age(old, 86400)
    [f] = scan_cache(root)
    assert f.kind == "old"
    cache = MeshDiskCache(root, CacheStats(), max_bytes=8000)
    load_mesh_file(write_obj(tmp_path / "g.obj", 8), Warnings(), disk_cache=cache)
    assert not old.exists() and len(entries(root)) == 1


def test_a_prune_in_progress_elsewhere_is_left_alone(tmp_path):
    fcntl = pytest.importorskip("fcntl")
    p = write_obj(tmp_path / "g.obj", 8)
    cache = MeshDiskCache(tmp_path / "c", CacheStats())
    load_mesh_file(p, Warnings(), disk_cache=cache)
    fd = os.open(cache.root, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        t = time.monotonic()
        report = prune_cache(cache.root, 0, wait_s=0.2)
        assert time.monotonic() - t >= 0.2                      # it waited for the other one
        assert report.skipped and report.files == 0 and entries(cache.root)
    finally:
        os.close(fd)
    assert prune_cache(cache.root, 0).files == 2


def _worker(args) -> tuple[int, int]:
    root, objs, cap = args
    stats = CacheStats()
    cache = MeshDiskCache(root, stats, max_bytes=cap)
    n = 0
    for _ in range(2):
        for p in objs:
            m = load_mesh_file(p, Warnings(), disk_cache=cache)
            n += m.triangle_count
    return n, stats.corrupt


def test_several_processes_share_a_small_cache(tmp_path):
    objs = [write_obj(tmp_path / f"m{k}.obj", 12, seed=k) for k in range(8)]
    probe = MeshDiskCache(tmp_path / "probe", CacheStats())
    load_mesh_file(objs[0], Warnings(), disk_cache=probe)
    one = entries(probe.root)[0].stat().st_size
    root = tmp_path / "shared"
    cap = int(3.5 * one)                     # room for 3 of the 8 meshes: constant pruning
    jobs = [(root, objs[k:] + objs[:k], cap) for k in range(4)]
    with multiprocessing.get_context("spawn").Pool(4) as pool:
        results = pool.map(_worker, jobs)
    assert all(n == 2 * 8 * 2 * 121 for n, _ in results)
    assert all(corrupt == 0 for _, corrupt in results)      # never a half-written entry
    assert total(root) <= cap
    assert not list(root.rglob("*.tmp"))
    check = MeshDiskCache(root, CacheStats(), max_bytes=cap)
    for p in objs:                                          # whatever is left is whole
        load_mesh_file(p, Warnings(), disk_cache=check)
    assert check.stats.corrupt == 0


# ----------------------------------------------------------------------------- the commands

def ggl(tmp_path: Path, *args: str, **env: str):
    res = CliRunner().invoke(app, list(args),
                             env={"XDG_CACHE_HOME": str(tmp_path / "xdg"), **env})
    return res


def test_info_and_clear_on_a_cache_that_does_not_exist(tmp_path):
    res = ggl(tmp_path, "cache", "info")
    assert res.exit_code == 0, res.output
    assert "does not exist yet" in res.output and "entries        0" in res.output
    assert "2.0 GB (default" in res.output
    res = ggl(tmp_path, "cache", "clear")
    assert res.exit_code == 0 and "nothing to clear" in res.output
    assert not (tmp_path / "xdg").exists()


def test_info_clear_round_trip(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    for k in range(2):
        load_mesh_file(write_obj(tmp_path / f"m{k}.obj", 10, seed=k), Warnings())
    root = tmp_path / "xdg" / "ggl" / "meshes"
    size = sum(f.stat().st_size for f in root.rglob("*") if f.is_file())
    res = ggl(tmp_path, "cache", "info")
    assert res.exit_code == 0, res.output
    assert str(root) in res.output and "entries        2" in res.output
    assert "index records  2" in res.output and "oldest use" in res.output
    res = ggl(tmp_path, "cache", "info", "--json")
    d = json.loads(res.output)
    assert d["entries"] == 2 and d["total_bytes"] == size and d["location"] == str(root)
    assert d["max_bytes"] == dc.DEFAULT_MAX_MB * MB and d["max_from"] == "default"
    assert d["oldest_use"] <= d["newest_use"] <= time.time() + 1
    res = ggl(tmp_path, "cache", "info", "--json", GGL_CACHE_MAX_MB="64")
    d = json.loads(res.output)
    assert d["max_bytes"] == 64 * MB and d["max_from"] == "GGL_CACHE_MAX_MB"
    res = ggl(tmp_path, "cache", "clear")
    assert res.exit_code == 0, res.output
    assert "removed 2 entries and 2 other files" in res.output
    assert f"{size / 1024:.1f} kB" in res.output
    assert not [f for f in root.rglob("*") if f.is_file()]
    d = json.loads(ggl(tmp_path, "cache", "info", "--json").output)
    assert d["entries"] == 0 and d["total_bytes"] == 0 and d["oldest_use"] is None
    load_mesh_file(tmp_path / "m0.obj", Warnings())            # the cache works afterwards
    assert len(entries(root)) == 1


def test_info_warns_about_a_bad_cap(tmp_path):
    res = ggl(tmp_path, "cache", "info", GGL_CACHE_MAX_MB="lots")
    assert res.exit_code == 0
    assert "'lots' is not a size in MB" in res.output
