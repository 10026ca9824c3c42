"""Cluster benchmark: the frames of a sequence on a local Dask cluster of 2 workers
(``ggl render ... --scheduler local:2``) against ``--jobs 2`` (2 spawned frame processes),
both whole ``ggl render -o DIR/`` processes of the same scene in the same run, alternated
(jobs, cluster, jobs, cluster, ...) so drift hits both; medians of ``--repeat`` runs each.

The cluster run pays for what ``--jobs`` does not: importing distributed, starting a
scheduler and two worker processes (nannies), hashing and sending the scene's files, a task
per frame through the scheduler, each frame's PNG bytes sent back and written by the client.
Printed: seconds for each, the ratio (target: cluster at most 1.25x ``--jobs 2``) and the
overhead per frame ((cluster - jobs) / frames); the outputs compared byte for byte.

The scene is ``scenes/turntable.yaml`` (its size unless ``--size``), 40 frames, written to a
temp folder that links ``assets/`` (so its relative paths resolve and its files travel).

Run: .venv/bin/python benchmarks/bench_cluster.py [--frames 40] [--repeat 3] [--size 640x480]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from _proc import ggl, write_scene  # noqa: E402


def scene_file(tmp: Path, frames: int, size: tuple[int, int] | None) -> Path:
    data = yaml.safe_load((ROOT / "scenes" / "turntable.yaml").read_text(encoding="utf-8"))
    data["animation"]["frames"] = frames
    data.pop("test", None)                  # its golden frames may lie beyond a shorter clip
    if size is not None:
        data["output"].update(width=size[0], height=size[1])
    return write_scene(tmp, f"turntable_{frames}.yaml", data)


def same_folders(a: Path, b: Path) -> bool:
    names = sorted(p.name for p in a.iterdir())
    return names == sorted(p.name for p in b.iterdir()) and all(
        (a / n).read_bytes() == (b / n).read_bytes() for n in names)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=40)
    ap.add_argument("--repeat", type=int, default=3, help="runs of each")
    ap.add_argument("--size", default=None, help="WxH (default: the scene's, 640x480)")
    args = ap.parse_args()
    size = tuple(int(v) for v in args.size.lower().split("x")) if args.size else None
    with tempfile.TemporaryDirectory(prefix="ggl-bench-cluster-") as tmp_name:
        tmp = Path(tmp_name)
        path = scene_file(tmp, args.frames, size)  # type: ignore[arg-type]
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
        w, h = data["output"]["width"], data["output"]["height"]
        print(f"turntable, {args.frames} frames at {w}x{h}, {os.cpu_count()} cores; "
              f"--jobs 2 vs --scheduler local:2, {args.repeat} runs each, alternated", flush=True)
        ggl("render", path, "-o", "warm/", "-q", "--frames", "0:2", cwd=tmp)        # disk caches, page cache
        jobs, cluster = [], []
        for k in range(args.repeat):
            jobs.append(ggl("render", path, "-o", f"jobs_{k}/", "-q", "--jobs", "2", cwd=tmp))
            cluster.append(ggl("render", path, "-o", f"cluster_{k}/", "-q", "--scheduler", "local:2", cwd=tmp))
            print(f"  run {k + 1}: --jobs 2 {jobs[-1]:.2f} s, --scheduler local:2 {cluster[-1]:.2f} s", flush=True)
        same = all(same_folders(tmp / "jobs_0", tmp / f"cluster_{k}") for k in range(args.repeat))
    j, c = float(np.median(jobs)), float(np.median(cluster))
    n = args.frames
    print(f"--jobs 2: {j:.2f} s ({n / j:.1f} fps); --scheduler local:2: {c:.2f} s ({n / c:.1f} fps): "
          f"{c / j:.2f}x (target <= 1.25x); overhead {(c - j) / n * 1000:+.0f} ms a frame "
          f"({c - j:+.2f} s over {n} frames); bytes {'identical' if same else 'DIFFERENT'}", flush=True)


if __name__ == "__main__":
    main()
