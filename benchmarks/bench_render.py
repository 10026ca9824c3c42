"""Core rendering benchmarks; every number is a ratio against a baseline timed in the same run.

1. A 100k-triangle lit sphere at 1280x720 with 4x MSAA, render + read: ggl's executor against
   a plain moderngl loop with the same shaders and targets (benchmarks/_plain.py). Target <= 1.15x.
2. `ggl render scenes/showcase.yaml` as a whole process, against `python -c "import moderngl;
   ctx = create_standalone_context(backend='egl')"` (the floor any GL tool pays). Target <= 0.6 s.
3. 1,000 and 10,000 identical cubes: ggl's executor against one instanced draw (the cubes are
   batched into one instanced draw item). Target <= 1.3x. Also printed: the frame with the
   scene compiled again every time (compile cost grows with the object count).

Run: .venv/bin/python benchmarks/bench_render.py [--quick]
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))


def timeit(fn, repeat: int, warmup: int = 2) -> float:
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def interleaved(a, b, repeat):
    """Median times of a and b, alternating runs so drift hits both equally."""
    ta: list[float] = []
    tb: list[float] = []
    for f in (a, b, a, b):
        f()
    for _ in range(repeat):
        for fn, times in ((a, ta), (b, tb)):
            t = time.perf_counter()
            fn()
            times.append(time.perf_counter() - t)
    return statistics.median(ta), statistics.median(tb)


def scene_file(tmp: Path, objects, width, height, samples=4) -> Path:
    data = {"ggl": 1, "output": {"width": width, "height": height, "samples": samples},
            "camera": {"position": [0, 0.4, 2.2], "target": [0, 0, 0], "far": 500},
            "lights": [{"type": "ambient", "color": [0.05, 0.05, 0.05]},
                       {"type": "directional", "direction": [-1, -1, -1]},
                       {"type": "point", "position": [1, 1, 1.5], "color": [0.8, 0.6, 0.4]}],
            "materials": {"m": {"diffuse": [0.7, 0.5, 0.3], "specular": [0.5, 0.5, 0.5], "shininess": 40}},
            "objects": objects}
    p = tmp / "scene.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def bench_sphere(tmp: Path, repeat: int) -> float:
    from _plain import PlainLoop

    from ggl_cli.assets.primitives import sphere
    from ggl_cli.compile import compile_frame
    from ggl_cli.gpu.passdata import pack
    from ggl_cli.pipeline import Renderer, load_scene

    mesh = sphere(224, 224)
    path = scene_file(tmp, [{"name": "ball", "mesh": "sphere", "material": "m", "scale": 1.8}], 1280, 720)
    r = Renderer()
    r.library.add_mesh("builtin:sphere", mesh)
    parsed = load_scene(path)
    rl = compile_frame(parsed, r.library)
    item = rl.passes[0].items[0]
    pass_data = rl.passes[0].data
    assert pass_data is not None                  # the scene pass carries camera and lights
    plain = PlainLoop(r.executor.ctx, mesh, item.transforms, pack(pass_data), dict(item.uniforms),
                      item.program.defines, 1280, 720, 4)
    a = r.executor.execute(rl).pixels
    b = plain.frame()
    same = np.array_equal(a, b)
    t_ggl, t_plain = interleaved(lambda: r.executor.execute(rl), plain.frame, repeat)
    t_full = timeit(lambda: r.render(parsed), max(3, repeat // 2))
    r.release()
    ratio = t_ggl / t_plain
    print(f"[1] {mesh.triangle_count} triangles, 1280x720, 4x MSAA, render+read:")
    print(f"    plain moderngl {t_plain * 1000:7.1f} ms | ggl executor {t_ggl * 1000:7.1f} ms | "
          f"ratio {ratio:.3f} (target <= 1.15) | identical pixels: {same}")
    print(f"    ggl compile+execute {t_full * 1000:7.1f} ms (ratio {t_full / t_plain:.3f})")
    return ratio


def bench_process(repeat: int) -> float:
    showcase = ROOT / "scenes" / "showcase.yaml"
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "s.png"
        # the `ggl` executable, as users run it (its fast path for a plain render skips typer)
        ggl = [str(Path(sys.executable).parent / "ggl"), "render", str(showcase), "-o", str(out)]
        floor = [sys.executable, "-c", "import moderngl; moderngl.create_standalone_context(backend='egl')"]
        # as users run it: byte-code cached (pip writes .pyc at install; a checkout writes them
        # on first run unless PYTHONDONTWRITEBYTECODE is set, as it is in some sandboxes)
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        run = lambda cmd: subprocess.run(cmd, check=True, capture_output=True, env=env)  # noqa: E731
        t_ggl, t_floor = interleaved(lambda: run(ggl), lambda: run(floor), repeat)
        full = [sys.executable, "-m", "ggl_cli.cli.main", "render", str(showcase), "-o", str(out)]
        t_fast, t_full = interleaved(lambda: run(ggl), lambda: run(full), repeat)
    print(f"[2] `ggl render scenes/showcase.yaml` whole process: {t_ggl:.3f} s (target <= 0.6 s) | "
          f"python+EGL context floor {t_floor:.3f} s | ratio {t_ggl / t_floor:.2f}")
    print(f"    the executable's fast path {t_fast:.3f} s vs the full typer command line {t_full:.3f} s "
          f"(ratio {t_fast / t_full:.2f})")
    return t_ggl


def bench_cubes(tmp: Path, n: int, repeat: int) -> float:
    from _plain import PlainLoop

    from ggl_cli.assets.primitives import cube
    from ggl_cli.compile import compile_frame
    from ggl_cli.gpu.passdata import pack
    from ggl_cli.pipeline import Renderer, load_scene

    side = int(np.ceil(np.sqrt(n)))
    objs = [{"mesh": "cube", "material": "m", "scale": 0.6 / side,
             "position": [float((i % side) / side - 0.5), float((i // side) / side - 0.5), 0.0]} for i in range(n)]
    path = scene_file(tmp, objs, 640, 480)
    r = Renderer()
    parsed = load_scene(path)
    rl = compile_frame(parsed, r.library)
    assert rl.draw_count == 1, rl.draw_count
    item = rl.passes[0].items[0]
    pass_data = rl.passes[0].data
    assert pass_data is not None                  # the scene pass carries camera and lights
    plain = PlainLoop(r.executor.ctx, cube(), item.transforms, pack(pass_data), dict(item.uniforms),
                      item.program.defines, 640, 480, 4)
    same = np.array_equal(r.executor.execute(rl).pixels, plain.frame())

    def ggl_frame():
        r.executor.execute(compile_frame(parsed, r.library))
    t_exec, t_plain = interleaved(lambda: r.executor.execute(rl), plain.frame, repeat)
    t_full, t_plain2 = interleaved(ggl_frame, plain.frame, repeat)
    t_compile = timeit(lambda: compile_frame(parsed, r.library), repeat)
    r.release()
    print(f"[3] {n} cubes, 640x480 ({rl.draw_count} draw): one instanced draw {t_plain * 1000:6.1f} ms | "
          f"ggl executor {t_exec * 1000:6.1f} ms, ratio {t_exec / t_plain:.3f} (target <= 1.3) | "
          f"identical pixels: {same}")
    print(f"    with compiling the scene every frame: {t_full * 1000:6.1f} ms, ratio {t_full / t_plain2:.3f} "
          f"(compile alone {t_compile * 1000:.1f} ms)")
    return t_exec / t_plain


def main() -> None:
    quick = "--quick" in sys.argv
    rep = 5 if quick else 15
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        bench_sphere(tmp, rep)
        bench_process(3 if quick else 9)
        for n in (1000, 10000):
            bench_cubes(tmp, n, rep)


if __name__ == "__main__":
    main()
