"""Benchmark: ggl's OBJ parser, its disk-cache hit, and trimesh, on a ~1M-face OBJ.

The mesh is a height-field grid of 708 x 708 vertices with ``v``, ``vt`` and ``vn`` records
(501,264 of each) and 999,698 *triangle* faces written as ``f a/a/a b/b/b c/c/c`` (each grid
quad split in two; pass ``--quads`` for 499,849 quad faces instead, which triangulate to the
same 999,698 triangles). About 100 MB of text.

Every measurement runs in its own fresh Python process, so peak memory (``VmHWM``) is
that loader's alone; the idle interpreter with numpy/trimesh imported is measured too and
reported as the baseline. Times are wall-clock seconds: the first call in the process
(cold: what a render sees) and the best of ``--repeat`` calls.

Then the whole render: ``Renderer.render`` of a 640x480 scene (4x MSAA) holding that OBJ,
each in a fresh process (GL context, shader compiles and all), cold (an empty disk cache:
the OBJ is parsed and the entry written) and warm (the next process: a cache hit), in
``--render-repeat`` alternating cold/warm pairs; the medians and their ratio are printed.

Usage:  python benchmarks/bench_obj.py [--grid 708] [--quads] [--repeat 3] [--keep DIR]
                                       [--render-repeat 3] [--render-only] [--no-render]
Targets: parse <= 1.6 s per million faces, >= 2.5x faster than trimesh, cache hit <= 0.1 s
per million faces; the whole render on a warm cache <= 0.3x the cold one.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
WARM_RATIO_TARGET = 0.3

SCENE = """ggl: 1
output: {{width: 640, height: 480, samples: 4}}
camera: {{position: [0.5, -1.2, 1.5], target: [0.5, 0.5, 0], far: 100}}
lights:
  - {{type: ambient, color: [0.1, 0.1, 0.1]}}
  - {{type: directional, direction: [-0.3, -1, -0.5]}}
objects:
  - {{name: grid, mesh: {obj}}}
"""


def write_grid(path: Path, n: int, quads: bool) -> int:
    """Write the benchmark OBJ; returns the number of triangles it holds."""
    import numpy as np
    xs, ys = np.meshgrid(np.linspace(0.0, 1.0, n), np.linspace(0.0, 1.0, n))
    z = 0.1 * np.sin(xs * 10.0) * np.cos(ys * 10.0)
    P = np.column_stack([xs.ravel(), ys.ravel(), z.ravel()])
    # analytic normals of the height field
    dzdx = np.cos(xs * 10.0) * np.cos(ys * 10.0)
    dzdy = -np.sin(xs * 10.0) * np.sin(ys * 10.0)
    N = np.column_stack([-dzdx.ravel(), -dzdy.ravel(), np.ones(n * n)])
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    i = np.arange(n * n).reshape(n, n) + 1
    a, b, c, d = (i[:-1, :-1].ravel(), i[:-1, 1:].ravel(), i[1:, 1:].ravel(),
                  i[1:, :-1].ravel())
    with open(path, "w") as f:
        f.write(f"# ggl benchmark grid {n}x{n}\n")
        f.write("".join("v {:.6f} {:.6f} {:.6f}\n".format(*tuple(p)) for p in P.tolist()))
        f.write("".join(f"vt {p[0]:.6f} {p[1]:.6f}\n" for p in P.tolist()))
        f.write("".join("vn {:.4f} {:.4f} {:.4f}\n".format(*tuple(q)) for q in N.tolist()))
        if quads:
            f.write("".join(f"f {p}/{p}/{p} {q}/{q}/{q} {r}/{r}/{r} {s}/{s}/{s}\n"
                            for p, q, r, s in zip(a.tolist(), b.tolist(), c.tolist(),
                                                  d.tolist())))
        else:
            f.write("".join(f"f {p}/{p}/{p} {q}/{q}/{q} {r}/{r}/{r}\n"
                            f"f {p}/{p}/{p} {r}/{r}/{r} {s}/{s}/{s}\n"
                            for p, q, r, s in zip(a.tolist(), b.tolist(), c.tolist(),
                                                  d.tolist())))
    return 2 * (n - 1) ** 2


# ----------------------------------------------------------------------------- workers

def worker(kind: str, path: str, cache_root: str, repeat: int) -> dict:
    sys.path.insert(0, str(REPO))
    times: list[float] = []
    tris = None
    # import what the worker uses before reading the baseline memory
    mods = {"idle": ["numpy", "trimesh", "ggl_cli.assets.registry"], "trimesh": ["trimesh"]}
    for name in mods.get(kind, ["numpy", "ggl_cli.assets.registry"]):
        importlib.import_module(name)
    before = _status_mb("VmRSS")
    if kind == "idle":
        pass
    elif kind == "ours":
        from ggl_cli.assets.obj import load_obj
        from ggl_cli.errors import Warnings
        for _ in range(repeat):
            t = time.perf_counter()
            m = load_obj(path, Warnings())
            times.append(time.perf_counter() - t)
            tris = m.triangle_count
            del m
    elif kind in ("fill", "hit", "hit-rehash"):
        from ggl_cli.assets.diskcache import CacheStats, MeshDiskCache
        from ggl_cli.assets.registry import load_mesh_file
        from ggl_cli.errors import Warnings
        stats = CacheStats()
        cache = MeshDiskCache(cache_root, stats)
        for _ in range(1 if kind == "fill" else repeat):
            if kind == "hit-rehash":          # forget the stat index: hash the file again
                shutil.rmtree(Path(cache_root) / "index", ignore_errors=True)
            t = time.perf_counter()
            m = load_mesh_file(path, Warnings(), disk_cache=cache)
            times.append(time.perf_counter() - t)
            tris = m.triangle_count
            del m
        if kind != "fill" and stats.hits != repeat:
            raise SystemExit(f"expected cache hits, got {stats}")
    elif kind == "render":                    # path is the scene; the env sets the cache
        from ggl_cli.pipeline import Renderer
        r = Renderer()
        t, cpu = time.perf_counter(), time.process_time()
        res = r.render(path)
        times.append(time.perf_counter() - t)
        cpu = time.process_time() - cpu        # all threads (llvmpipe's too): steadier on busy machines
        meshes = [r.library.loaded_mesh(k) for k in res.renderlist.meshes]
        tris = sum(m.triangle_count for m in meshes if m is not None)
        st = r.library.disk_cache.stats if r.library.disk_cache is not None else None
        r.release()
        return {"kind": kind, "times": times, "triangles": tris, "peak_mb": _status_mb("VmHWM"),
                "before_mb": before, "hits": st.hits if st else 0, "misses": st.misses if st else 0,
                "cpu": cpu}
    elif kind == "trimesh":
        import trimesh
        for _ in range(repeat):
            t = time.perf_counter()
            tm = trimesh.load(path, process=False)
            times.append(time.perf_counter() - t)
            assert isinstance(tm, trimesh.Trimesh), type(tm)   # one OBJ mesh (a Scene has no faces)
            tris = len(tm.faces)
            del tm
    return {"kind": kind, "times": times, "triangles": tris, "peak_mb": _status_mb("VmHWM"),
            "before_mb": before}


def _status_mb(field: str) -> float:
    """VmHWM (peak) or VmRSS (now) of this process in MB. Unlike ru_maxrss, VmHWM starts
    afresh at exec, so the parent's memory at fork time is not counted."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith(field + ":"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def run_worker(kind: str, path: Path, cache_root: Path, repeat: int) -> dict:
    env = None
    if kind == "render":           # Renderer uses the default cache: $XDG_CACHE_HOME/ggl/meshes
        env = {**os.environ, "XDG_CACHE_HOME": str(cache_root)}
    out = subprocess.run([sys.executable, __file__, "--worker", kind, str(path),
                          str(cache_root), str(repeat)],
                         check=True, capture_output=True, text=True, env=env)
    return json.loads(out.stdout.strip().splitlines()[-1])


def bench_render(obj: Path, tmp: Path, pairs: int, tris: int) -> tuple[float, float]:
    """Median whole-render seconds (cold, warm) over ``pairs`` alternating fresh processes."""
    scene = tmp / "grid_scene.yaml"
    scene.write_text(SCENE.format(obj=json.dumps(str(obj.resolve()))))
    xdg = tmp / "render-xdg"
    runs: dict[str, list[dict]] = {"cold": [], "warm": []}
    for _ in range(pairs):
        shutil.rmtree(xdg, ignore_errors=True)
        c = run_worker("render", scene, xdg, 1)
        w = run_worker("render", scene, xdg, 1)
        if (c["misses"], w["hits"]) != (1, 1):
            raise SystemExit(f"expected a miss then a hit, got {c} and {w}")
        for r in (c, w):
            if r["triangles"] != tris:
                print(f"warning: the render drew {r['triangles']} triangles, expected {tris}")
        runs["cold"].append(c)
        runs["warm"].append(w)
    shutil.rmtree(xdg, ignore_errors=True)
    med = {k: (statistics.median(r["times"][0] for r in v), statistics.median(r["cpu"] for r in v))
           for k, v in runs.items()}
    print(f"\nwhole render (Renderer.render, 640x480, 4x MSAA, fresh process each; "
          f"{pairs} cold/warm pairs; wall s, and CPU s of all the process's threads)")
    for k, label in (("cold", "cold (empty cache)"), ("warm", "warm (cache hit)")):
        print(f"  {label:<19} median {med[k][0]:.3f} s  CPU {med[k][1]:.3f} s   runs "
              + " ".join(f"{r['times'][0]:.3f}" for r in runs[k]))
    print(f"  warm / cold: {med['warm'][0] / med['cold'][0]:.2f}x wall, "
          f"{med['warm'][1] / med['cold'][1]:.2f}x CPU (target <= {WARM_RATIO_TARGET}x)")
    return med["cold"][0], med["warm"][0]


def bench_loaders(obj: Path, tmp: Path, repeat: int, faces: int,
                  tris: int) -> list[tuple[str, bool]]:
    """The loaders in fresh processes: parse, cache hit, hit with re-hash, trimesh."""
    cache_root = tmp / "cache"
    res = {}
    res["idle"] = run_worker("idle", obj, cache_root, 1)
    res["ours"] = run_worker("ours", obj, cache_root, repeat)
    run_worker("fill", obj, cache_root, 1)
    res["hit"] = run_worker("hit", obj, cache_root, repeat)
    res["hit-rehash"] = run_worker("hit-rehash", obj, cache_root, repeat)
    res["trimesh"] = run_worker("trimesh", obj, cache_root, repeat)
    for k in ("ours", "hit", "hit-rehash", "trimesh"):
        if res[k]["triangles"] != tris:
            print(f"warning: {k} produced {res[k]['triangles']} triangles, expected {tris}")

    mf = faces / 1e6
    print(f"\nidle interpreter with numpy, trimesh and ggl imported: "
          f"{res['idle']['peak_mb']:.0f} MB peak RSS")
    print("peak MB = peak RSS of the worker minus its RSS once its imports were done\n")
    print(f"{'loader':<34}{'first s':>9}{'best s':>9}{'s/M faces':>11}{'peak MB':>10}")
    label = {"ours": "ggl parse (no cache)", "hit": "ggl cache hit",
             "hit-rehash": "ggl cache hit, re-hashing the file",
             "trimesh": "trimesh.load(process=False)"}
    for k in ("ours", "hit", "hit-rehash", "trimesh"):
        ts = res[k]["times"]
        print(f"{label[k]:<34}{ts[0]:>9.3f}{min(ts):>9.3f}{min(ts) / mf:>11.3f}"
              f"{res[k]['peak_mb'] - res[k]['before_mb']:>10.0f}")
    ours, trim, hit = (min(res[k]["times"]) for k in ("ours", "trimesh", "hit"))
    ours_first, trim_first = res["ours"]["times"][0], res["trimesh"]["times"][0]
    print(f"\ntrimesh / ggl parse: {trim / ours:.2f}x best, {trim_first / ours_first:.2f}x "
          f"first call; parse / cache hit: {ours / hit:.0f}x")
    checks = [
        ("parse <= 1.6 s per million faces", ours / mf <= 1.6),
        (">= 2.5x faster than trimesh", trim / ours >= 2.5),
        ("cache hit <= 0.1 s per million faces", hit / mf <= 0.1),
        ("cache hit >= 10x faster than parsing", ours / hit >= 10),
    ]
    return checks


# ----------------------------------------------------------------------------- main

def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--grid", type=int, default=708, help="vertices per grid side")
    ap.add_argument("--quads", action="store_true", help="write quad faces, not triangles")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--keep", type=Path, help="write the OBJ here and keep it")
    ap.add_argument("--render-repeat", type=int, default=3,
                    help="cold/warm pairs of whole renders")
    ap.add_argument("--render-only", action="store_true", help="only the whole-render timing")
    ap.add_argument("--no-render", action="store_true", help="skip the whole-render timing")
    ap.add_argument("--worker", nargs=4, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        kind, path, root, rep = a.worker
        print(json.dumps(worker(kind, path, root, int(rep))))
        return 0

    tmp = Path(tempfile.mkdtemp(prefix="ggl-bench-"))
    try:
        obj = (a.keep or tmp) / "grid.obj"
        obj.parent.mkdir(parents=True, exist_ok=True)
        t = time.perf_counter()
        if not obj.exists():
            tris = write_grid(obj, a.grid, a.quads)
        else:
            tris = 2 * (a.grid - 1) ** 2
        faces = (a.grid - 1) ** 2 if a.quads else tris
        print(f"OBJ: {obj} ({obj.stat().st_size / 1e6:.1f} MB, {faces:,} "
              f"{'quad' if a.quads else 'triangle'} faces -> {tris:,} triangles; "
              f"written in {time.perf_counter() - t:.1f} s)")
        checks: list[tuple[str, bool]] = []
        if not a.render_only:
            checks += bench_loaders(obj, tmp, a.repeat, faces, tris)
        if not a.no_render:
            cold, warm = bench_render(obj, tmp, a.render_repeat, tris)
            checks.append((f"warm whole render <= {WARM_RATIO_TARGET}x the cold one",
                           warm / cold <= WARM_RATIO_TARGET))
        print()
        for name, ok in checks:
            print(f"  [{'ok' if ok else 'MISSED'}] {name}")
        return 0 if all(ok for _, ok in checks) else 1
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    raise SystemExit(main())
