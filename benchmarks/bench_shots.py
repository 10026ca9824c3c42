"""Shots benchmark: a 60-frame sequence of two shots (``scenes/shots.yaml`` with 30 frames a shot:
the studio, then the garden of ``scenes/shots_garden.yaml``; they share the torus knot) against
rendering the two shots as separate runs, every number against a baseline measured in the same
run.

1. Processes: one ``ggl render shots.yaml -o DIR/`` against two separate runs, ``--shot 1`` and
   ``--shot 2`` into their own folders (each starts Python, creates a GL context, compiles its
   programs, loads and uploads the knot and the textures again). Runs alternate (one, separate,
   one, separate, ...) so drift hits both; the medians are compared, target at most 0.9x. The
   frames are compared byte for byte (the sequence's equal the separate runs').
2. In one process: one warm renderer through the whole sequence (``run_sequence``) against a
   fresh renderer for each shot (the cost of loading and uploading again, without Python's
   start-up), and the uploads each way.

The scenes are copies with the shots' lengths set, written to a temp folder that links
``assets/`` (so their relative paths resolve). A first untimed run warms the disk mesh cache.

Run: .venv/bin/python benchmarks/bench_shots.py [--quick] [--frames 30] [--size 320x180] [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ggl_cli.pipeline import Renderer, load_scene  # noqa: E402
from ggl_cli.sequence.plan import plan_output  # noqa: E402
from ggl_cli.sequence.run import Options, run_sequence  # noqa: E402

sys.path.insert(0, str(ROOT / "benchmarks"))
from _proc import ggl  # noqa: E402


def scene_files(tmp: Path, frames: int, width: int, height: int) -> Path:
    folder = tmp / "scenes"
    folder.mkdir(exist_ok=True)
    if not (tmp / "assets").exists():
        (tmp / "assets").symlink_to(ROOT / "assets")
    master = yaml.safe_load((ROOT / "scenes" / "shots.yaml").read_text(encoding="utf-8"))
    garden = yaml.safe_load((ROOT / "scenes" / "shots_garden.yaml").read_text(encoding="utf-8"))
    master["output"].update(width=width, height=height)
    master.pop("test", None)
    master["shots"] = [{"name": "studio", "camera": "orbit", "frames": frames},
                       {"name": "garden", "scene": "shots_garden.yaml", "frames": frames}]
    garden["animation"]["frames"] = max(frames, 24)      # its tracks run to 1 s
    (folder / "shots_garden.yaml").write_text(yaml.safe_dump(garden, sort_keys=False), encoding="utf-8")
    path = folder / "shots.yaml"
    path.write_text(yaml.safe_dump(master, sort_keys=False), encoding="utf-8")
    return path


def processes(tmp: Path, path: Path, repeat: int) -> dict:
    ggl("render", path, "-o", "warm/", "-q", cwd=tmp)           # the disk mesh cache, the page cache
    one, separate = [], []
    for k in range(repeat):
        one.append(ggl("render", path, "-o", f"one_{k}/", "-q", cwd=tmp))
        separate.append(ggl("render", path, "--shot", "1", "-o", f"sep_{k}/", "-q", cwd=tmp)
                        + ggl("render", path, "--shot", "2", "-o", f"sep_{k}/", "-q", cwd=tmp))
    a = {p.name: p.read_bytes() for p in (tmp / "one_0").glob("*.png")}
    b = {p.name: p.read_bytes() for p in (tmp / "sep_0").glob("*.png")}
    return {"one": float(np.median(one)), "separate": float(np.median(separate)), "same": a == b,
            "frames": len(a)}


def in_process(tmp: Path, path: Path, repeat: int) -> dict:
    one, separate = [], []
    up_one = up_sep = None
    for k in range(repeat):
        parsed = load_scene(path)
        t = time.perf_counter()
        with Renderer() as r:
            plan = plan_output(parsed.scene, parsed.path, f"{tmp}/ip_one_{k}/")
            out = run_sequence(parsed, plan, Options(progress="quiet"), renderer=r)
            st: Any = out.shot_stats
        one.append(time.perf_counter() - t)
        up_one = sum(sum(s.uploads.values()) for s in st.shots.values()) if st is not None else None
        parsed = load_scene(path)
        t = time.perf_counter()
        ups = 0
        for shot in ("1", "2"):
            from ggl_cli.composition.shots import shot_option
            _, frames = shot_option(parsed.scene, shot, None, None, still=False)
            with Renderer() as r:
                plan = plan_output(parsed.scene, parsed.path, f"{tmp}/ip_sep_{k}/", frames=frames)
                out = run_sequence(parsed, plan, Options(progress="quiet"), renderer=r)
                st = out.shot_stats
                ups += sum(sum(s.uploads.values()) for s in st.shots.values())
        separate.append(time.perf_counter() - t)
        up_sep = ups
    return {"one": float(np.median(one)), "separate": float(np.median(separate)), "uploads_one": up_one,
            "uploads_separate": up_sep}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="12 frames a shot, one repeat")
    ap.add_argument("--frames", type=int, default=30, help="frames of each of the two shots")
    ap.add_argument("--size", default="320x180")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    if args.quick:
        args.frames, args.repeat = 12, 1
    w, h = (int(v) for v in args.size.lower().split("x"))
    total = 2 * args.frames
    print(f"shots: {total} frames (2 shots of {args.frames}) at {w}x{h}, {os.cpu_count()} cores", flush=True)
    with tempfile.TemporaryDirectory(prefix="ggl-bench-shots-") as tmp_name:
        tmp = Path(tmp_name)
        path = scene_files(tmp, args.frames, w, h)
        p = processes(tmp, path, args.repeat)
        print(f"processes: one run {p['one']:.2f} s, the two shots as separate runs {p['separate']:.2f} s: "
              f"{p['one'] / p['separate']:.2f}x (target <= 0.9x); {p['frames']} frames, "
              f"{'byte-identical' if p['same'] else 'DIFFERENT'}", flush=True)
        q = in_process(tmp, path, args.repeat)
        print(f"in one process: one warm renderer {q['one']:.2f} s ({q['uploads_one']} GPU uploads), a fresh "
              f"renderer per shot {q['separate']:.2f} s ({q['uploads_separate']} uploads): "
              f"{q['one'] / q['separate']:.2f}x", flush=True)


if __name__ == "__main__":
    main()
