"""Benchmark: loading a ~1M-face model file with ggl against trimesh, one row per format.

Each format has a function that writes its benchmark file into a temporary folder and
returns what the loaders should produce (:data:`FORMATS`); the rows are:

- ``ggl parse``: ``load_mesh_file(path, Warnings(), use_cache=False)``, no disk cache;
- ``trimesh``: ``trimesh.load(path)`` (its defaults: ``process=True``), the baseline;
- ``ggl cache hit``: ``load_mesh_file`` with a ``MeshDiskCache`` in the temporary folder,
  the second of two calls (the first one fills the cache).

Every timing runs in a fresh Python process with its imports done before the clock starts
(cold: nothing parsed in that process yet; the file is in the page cache), ``--repeat``
processes per row, alternating ggl / trimesh / hit so machine drift hits all of them; the
medians and trimesh / ggl are printed with the machine they ran on.

PLY: a binary little-endian height-field grid of 708 x 708 vertices (501,264, ``float x y z``)
and 999,698 triangles as ``list uchar int vertex_indices``: what exporters write. GLB: the
same grid with normals and uint32 indices in one primitive; ggl's row is the primitive as the
renderer takes it (``AssetLibrary.mesh``: decoded, triangulated, uvs flipped; like the PLY row,
not yet interleaved).
Targets: ggl parse >= 3x faster than trimesh, cache hit < 0.1 s.

Usage:  python benchmarks/bench_model_loading.py [--formats ply,glb] [--grid 708] [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
RATIO_TARGET = 3.0
HIT_TARGET_S = 0.1


# ----------------------------------------------------------------------------- formats

@dataclass(frozen=True)
class BenchFile:
    path: Path
    triangles: int
    vertices: int
    description: str


def grid(n: int):
    """(positions (n*n, 3) float32, triangles (2(n-1)^2, 3) int32) of a wavy height field."""
    import numpy as np
    xs, ys = np.meshgrid(np.linspace(0.0, 1.0, n), np.linspace(0.0, 1.0, n))
    z = 0.1 * np.sin(xs * 10.0) * np.cos(ys * 10.0)
    pos = np.column_stack([xs.ravel(), ys.ravel(), z.ravel()]).astype(np.float32)
    i = np.arange(n * n, dtype=np.int32).reshape(n, n)
    a, b, c, d = i[:-1, :-1].ravel(), i[:-1, 1:].ravel(), i[1:, 1:].ravel(), i[1:, :-1].ravel()
    tris = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    return pos, tris


def write_ply(tmp: Path, n: int) -> BenchFile:
    """The PLY row's file: binary little-endian, one structured write."""
    import numpy as np
    pos, tris = grid(n)
    path = tmp / "grid.ply"
    header = ("ply\nformat binary_little_endian 1.0\ncomment ggl benchmark grid\n"
              f"element vertex {len(pos)}\nproperty float x\nproperty float y\nproperty float z\n"
              f"element face {len(tris)}\nproperty list uchar int vertex_indices\nend_header\n")
    faces = np.empty(len(tris), np.dtype([("n", "u1"), ("v", "<i4", (3,))]))
    faces["n"] = 3
    faces["v"] = tris
    with open(path, "wb") as f:
        f.write(header.encode("ascii"))
        f.write(pos.astype("<f4").tobytes())
        f.write(faces.tobytes())
    return BenchFile(path, len(tris), len(pos),
                     f"binary little-endian PLY, {len(pos):,} vertices, {len(tris):,} triangles")


def write_glb(tmp: Path, n: int) -> BenchFile:
    """The GLB row's file: the same grid with normals (as exporters write them) and uint32
    indices, one primitive."""
    import struct

    import numpy as np
    pos, tris = grid(n)
    e1 = pos[tris[:, 1]] - pos[tris[:, 0]]
    e2 = pos[tris[:, 2]] - pos[tris[:, 0]]
    fn = np.cross(e1, e2)
    nrm = np.zeros_like(pos)
    for k in range(3):
        np.add.at(nrm, tris[:, k], fn)
    nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
    ind = tris.astype(np.uint32).ravel()
    blobs = [pos.tobytes(), nrm.astype(np.float32).tobytes(), ind.tobytes()]
    views, offset = [], 0
    for b in blobs:
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(b)})
        offset += len(b)
    doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
           "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2}]}],
           "accessors": [{"bufferView": 0, "componentType": 5126, "count": len(pos), "type": "VEC3",
                          "min": pos.min(0).tolist(), "max": pos.max(0).tolist()},
                         {"bufferView": 1, "componentType": 5126, "count": len(pos), "type": "VEC3"},
                         {"bufferView": 2, "componentType": 5125, "count": len(ind), "type": "SCALAR"}],
           "bufferViews": views, "buffers": [{"byteLength": offset}]}
    js = json.dumps(doc).encode()
    js += b" " * (-len(js) % 4)
    body = b"".join(blobs)
    path = tmp / "grid.glb"
    with open(path, "wb") as f:
        f.write(struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(js) + 8 + len(body)))
        f.write(struct.pack("<II", len(js), 0x4E4F534A) + js)
        f.write(struct.pack("<II", len(body), 0x004E4942) + body)
    return BenchFile(path, len(tris), len(pos),
                     f"GLB, one primitive, {len(pos):,} vertices with normals, {len(tris):,} triangles")


#: format name -> the function writing its benchmark file.
FORMATS: dict[str, Callable[[Path, int], BenchFile]] = {"ply": write_ply, "glb": write_glb}


def _glb_mesh(path: str, cache_root: str | None):
    """A GLB's primitive as the renderer takes it (triangles, normals, interleaved vertices):
    ``AssetLibrary`` with or without the disk cache."""
    from ggl_cli.assets.diskcache import MeshDiskCache
    from ggl_cli.assets.library import AssetLibrary
    from ggl_cli.assets.models import primitive_key
    lib = AssetLibrary(use_disk_cache=cache_root is not None)
    if cache_root is not None:
        lib.disk_cache = MeshDiskCache(cache_root)
    key = lib.mesh_key(path, Path(path).parent)
    return lib.mesh(primitive_key(key, 0, 0)), lib


# ----------------------------------------------------------------------------- workers

def worker(kind: str, path: str, cache_root: str) -> dict:
    """One timing in this (fresh) process: ``ggl``, ``trimesh`` or ``hit``."""
    sys.path.insert(0, str(REPO))
    import numpy  # noqa: F401  (imports before the clock)
    if kind == "trimesh":
        import trimesh
        t = time.perf_counter()
        m = trimesh.load(path)
        dt = time.perf_counter() - t
        geoms: list = list(m.geometry.values()) if hasattr(m, "geometry") else [m]   # a GLB: a Scene
        return {"s": dt, "triangles": int(sum(len(g.faces) for g in geoms))}
    if path.lower().endswith(".glb"):
        # imports before the clock: a render has made them, the scene's schema included
        import ggl_cli.assets.gltf.primitives
        import ggl_cli.assets.library
        import ggl_cli.io.paths
        import ggl_cli.schema.models  # noqa: F401
        if kind == "ggl":
            t = time.perf_counter()
            mesh, _ = _glb_mesh(path, None)
            return {"s": time.perf_counter() - t, "triangles": mesh.triangle_count}
        _glb_mesh(path, cache_root)                                   # fills the cache (or hits)
        t = time.perf_counter()
        mesh, lib = _glb_mesh(path, cache_root)
        dt = time.perf_counter() - t
        if lib.disk_cache is None or lib.disk_cache.stats.hits < 1:
            raise SystemExit("expected a cache hit")
        return {"s": dt, "triangles": mesh.triangle_count}
    from ggl_cli.assets.diskcache import CacheStats, MeshDiskCache
    from ggl_cli.assets.registry import load_mesh_file
    from ggl_cli.errors import Warnings
    if kind == "ggl":
        t = time.perf_counter()
        mesh = load_mesh_file(path, Warnings(), use_cache=False)
        dt = time.perf_counter() - t
        return {"s": dt, "triangles": mesh.triangle_count}
    stats = CacheStats()
    cache = MeshDiskCache(cache_root, stats)
    load_mesh_file(path, Warnings(), disk_cache=cache)            # fills it (or hits)
    t = time.perf_counter()
    mesh = load_mesh_file(path, Warnings(), disk_cache=cache)
    dt = time.perf_counter() - t
    if stats.hits < 1:
        raise SystemExit(f"expected a cache hit, got {stats}")
    return {"s": dt, "triangles": mesh.triangle_count}


def run_worker(kind: str, path: Path, cache_root: Path) -> dict:
    out = subprocess.run([sys.executable, __file__, "--worker", kind, str(path), str(cache_root)],
                         check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def bench_format(name: str, tmp: Path, n: int, repeat: int) -> list[tuple[str, bool]]:
    """Time one format's rows; print them; return its checks."""
    t = time.perf_counter()
    bf = FORMATS[name](tmp, n)
    print(f"\n{name.upper()}: {bf.description}; {bf.path.stat().st_size / 1e6:.1f} MB, "
          f"written in {time.perf_counter() - t:.1f} s")
    cache_root = tmp / f"cache-{name}"
    runs: dict[str, list[float]] = {"ggl": [], "trimesh": [], "hit": []}
    for _ in range(repeat):
        for kind in runs:
            r = run_worker(kind, bf.path, cache_root)
            if r["triangles"] != bf.triangles:
                print(f"  warning: {kind} produced {r['triangles']:,} triangles, "
                      f"expected {bf.triangles:,}")
            runs[kind].append(r["s"])
    med = {k: statistics.median(v) for k, v in runs.items()}
    label = {"ggl": "ggl parse (no cache)", "trimesh": "trimesh.load (baseline)",
             "hit": "ggl disk-cache hit"}
    print(f"  {'loader':<26}{'median s':>10}   runs")
    for k in runs:
        print(f"  {label[k]:<26}{med[k]:>10.3f}   " + " ".join(f"{s:.3f}" for s in runs[k]))
    ratio = med["trimesh"] / med["ggl"]
    print(f"  trimesh / ggl parse: {ratio:.2f}x (target >= {RATIO_TARGET:g}x); "
          f"parse / cache hit: {med['ggl'] / med['hit']:.0f}x")
    return [(f"{name}: ggl parse >= {RATIO_TARGET:g}x faster than trimesh", ratio >= RATIO_TARGET),
            (f"{name}: cache hit < {HIT_TARGET_S:g} s", med["hit"] < HIT_TARGET_S)]


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numpy
    try:
        import trimesh
        tv = trimesh.__version__
    except ImportError:
        tv = "missing"
    return (f"{cpu}, {os.cpu_count()} CPUs, {platform.system()} {platform.release()}; "
            f"Python {platform.python_version()}, numpy {numpy.__version__}, trimesh {tv}")


# ----------------------------------------------------------------------------- main

def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--formats", default=",".join(FORMATS),
                    help="comma-separated: " + ", ".join(FORMATS))
    ap.add_argument("--grid", type=int, default=708, help="vertices per grid side")
    ap.add_argument("--repeat", type=int, default=3, help="fresh processes per row")
    ap.add_argument("--worker", nargs=3, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        print(json.dumps(worker(*a.worker)))
        return 0
    print(f"bench_model_loading: {machine()}")
    print(f"each row: the median of {a.repeat} fresh processes (imports done, the file in the "
          "page cache)")
    checks: list[tuple[str, bool]] = []
    with tempfile.TemporaryDirectory(prefix="ggl-bench-models-") as tmp:
        for name in a.formats.split(","):
            if name not in FORMATS:
                raise SystemExit(f"unknown format {name!r}; known: {', '.join(FORMATS)}")
            checks += bench_format(name, Path(tmp), a.grid, a.repeat)
    print()
    for what, ok in checks:
        print(f"  [{'ok' if ok else 'MISSED'}] {what}")
    return 0 if all(ok for _, ok in checks) else 1


if __name__ == "__main__":
    raise SystemExit(main())
