"""Python API benchmark: a warm ``ggl.Renderer`` against one ``ggl render`` process per frame,
and the cost of ``import ggl_cli``; every number against a baseline measured in the same run.

1. Frames: N frames (default 100) of a small animated scene (a lit, turning cube and a ground,
   320x240, 4x MSAA) through ``Renderer.frames`` in this process, each saved as the PNG
   ``ggl render`` writes (``Result.save``), against N ``ggl render SCENE --frame K -o K.png``
   processes, run in alternating chunks (API, processes, API, ...) so machine drift hits both.
   Prints seconds per frame of each and the ratio (target: the API at least 5x faster per
   frame), and checks that every API frame has the bytes of the process's file.
2. Import: ``python -c "import ggl_cli"`` against ``python -c "pass"`` (median of 7 each,
   alternated): what ``import ggl_cli`` adds to a process; and ``import ggl_cli;
   ggl_cli.Renderer`` (the API itself: the scene models, numpy), for comparison.

Run: .venv/bin/python benchmarks/bench_api.py [--frames 100] [--chunk 10]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _proc import ggl as ggl_process  # noqa: E402
from _proc import write_scene  # noqa: E402

import ggl_cli as ggl  # noqa: E402


def scene_data(frames: int) -> dict:
    return {
        "ggl": 1,
        "output": {"width": 320, "height": 240, "samples": 4, "background": [0.05, 0.06, 0.08]},
        "camera": {"position": [0, 2, 5], "target": [0, 0.5, 0], "fov": 45},
        "lights": [{"type": "ambient", "color": [0.1, 0.1, 0.1]},
                   {"type": "point", "position": [2, 4, 3], "color": [1, 1, 1]}],
        "materials": {"red": {"diffuse": [0.8, 0.2, 0.1], "specular": [0.5, 0.5, 0.5], "shininess": 32},
                      "floor": {"diffuse": [0.5, 0.5, 0.5]}},
        "ground": {"material": "floor", "size": 10},
        "objects": [{"name": "cube", "mesh": "cube", "material": "red", "position": [0, 0.5, 0]}],
        "animation": {"fps": 24, "frames": frames,
                      "tracks": [{"target": "objects.cube.rotation",
                                  "keys": [[0, [0, 0, 0]], [frames / 24, [0, 360, 0]]]}]},
    }


def run_frames(args) -> None:
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        scene = write_scene(tmp, "spin.yaml", scene_data(args.frames))
        (tmp / "api").mkdir()
        (tmp / "cli").mkdir()
        ggl_process("render", scene, "--frame", 0, "-o", tmp / "warmup.png", cwd=tmp)   # caches, page cache
        api_s = cli_s = 0.0
        with ggl.Renderer() as r:
            next(iter(r.frames(scene, [0])))                       # the context and programs, as the warm-up
            print(f"OpenGL: {r.gl_info()['renderer']}")
            for start in range(0, args.frames, args.chunk):
                todo = range(start, min(args.frames, start + args.chunk))
                t = time.perf_counter()
                for res in r.frames(scene, todo):
                    res.save(tmp / "api" / f"{res.frame}.png")
                api_s += time.perf_counter() - t
                for k in todo:
                    cli_s += ggl_process("render", scene, "--frame", k, "-o", tmp / "cli" / f"{k}.png", "-q", cwd=tmp)
        same = sum((tmp / "api" / f"{k}.png").read_bytes() == (tmp / "cli" / f"{k}.png").read_bytes()
                   for k in range(args.frames))
        n = args.frames
        print(f"{n} frames of a 320x240 animated scene (4x MSAA), each written as a PNG")
        print(f"  ggl.Renderer.frames (one process, warm):  {api_s:7.2f} s  {api_s / n * 1000:7.1f} ms/frame")
        print(f"  ggl render --frame K (a process a frame):  {cli_s:7.2f} s  {cli_s / n * 1000:7.1f} ms/frame")
        print(f"  ratio (processes / API): {cli_s / api_s:.1f}x   (target >= 5x)")
        print(f"  identical files: {same}/{n}")
        if same != n:
            raise SystemExit("the API's frames differ from ggl render's")


def python_seconds(code: str) -> float:
    t = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True)
    return time.perf_counter() - t


def run_import(repeats: int = 7) -> None:
    cases = {"python -c pass": "pass", "import ggl_cli": "import ggl_cli",
             "import ggl_cli; ggl_cli.Renderer": "import ggl_cli; ggl_cli.Renderer"}
    times: dict[str, list[float]] = {k: [] for k in cases}
    for code in cases.values():                        # one warm-up each (byte-code caches)
        python_seconds(code)
    for _ in range(repeats):
        for name, code in cases.items():
            times[name].append(python_seconds(code))
    base = statistics.median(times["python -c pass"])
    print(f"process start-up, median of {repeats}:")
    for name, ts in times.items():
        med = statistics.median(ts)
        extra = "" if name == "python -c pass" else f"   (+{(med - base) * 1000:.0f} ms over python)"
        print(f"  {name:<36} {med * 1000:7.1f} ms{extra}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument("--chunk", type=int, default=10)
    args = ap.parse_args()
    import os
    import platform
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    run_import()
    run_frames(args)


if __name__ == "__main__":
    main()
