"""A 2M-point cloud at 1280x720: ggl against a plain moderngl draw of the same points.

The cloud is a binary PLY made here (2,000,000 points on a noisy sphere shell, ``x y z``
float and ``red green blue`` uchar colours, no normals, so unlit), drawn as round points of
3 pixels with 4x MSAA:

- ggl: a warm ``Renderer`` rendering the scene again and again (the points uploaded once;
  each frame compiles, draws, resolves, encodes and reads back);
- plain moderngl: the same points in one vertex buffer, a minimal point shader (the same
  round-point discard and colour), drawn with ``GL_POINTS`` into the same targets and
  formats as ggl's (``_plain.PlainTargets``: RGBA32F MSAA, resolve and sRGB encode, read
  back), objects created once, only the draw and read in the loop.

Target: ggl at most 2x the plain draw. Medians of alternated frames.

Run: .venv/bin/python benchmarks/bench_points.py [--points N] [--repeat N]
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _plain import PlainTargets  # noqa: E402

W, H, SAMPLES, SIZE = 1280, 720, 4, 3.0
VERT = """#version 330
in vec3 in_position;
in vec3 in_color;
uniform mat4 u_vp;
out vec3 v_color;
void main() { v_color = in_color; gl_Position = u_vp * vec4(in_position, 1.0); gl_PointSize = SIZE; }
""".replace("SIZE", f"{SIZE:f}")
FRAG = """#version 330
in vec3 v_color;
out vec4 f_color;
void main() { vec2 pc = gl_PointCoord * 2.0 - 1.0; if (dot(pc, pc) > 1.0) discard; f_color = vec4(v_color, 1.0); }
"""


def write_cloud(path: Path, n: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(3)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    r = 1.0 + 0.05 * rng.random(n)
    pos = (d * r[:, None]).astype(np.float32)
    col = (np.clip(d * 0.5 + 0.5, 0, 1) * 255).astype(np.uint8)
    rec = np.empty(n, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("red", "u1"), ("green", "u1"),
                             ("blue", "u1")])
    rec["x"], rec["y"], rec["z"] = pos.T
    rec["red"], rec["green"], rec["blue"] = col.T
    head = (f"ply\nformat binary_little_endian 1.0\nelement vertex {n}\nproperty float x\nproperty float y\n"
            "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n")
    path.write_bytes(head.encode() + rec.tobytes())
    return pos, col.astype(np.float32) / 255.0


def main() -> None:
    n = int(sys.argv[sys.argv.index("--points") + 1]) if "--points" in sys.argv else 2_000_000
    repeat = int(sys.argv[sys.argv.index("--repeat") + 1]) if "--repeat" in sys.argv else 15
    import moderngl

    from ggl_cli.compile import transforms as tf
    from ggl_cli.pipeline import Renderer
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        pos, col = write_cloud(tmp / "cloud.ply", n)
        eye, target, fov = (0.0, 0.8, 3.2), (0.0, 0.0, 0.0), 45.0
        (tmp / "scene.yaml").write_text(
            f"ggl: 1\noutput: {{width: {W}, height: {H}, samples: {SAMPLES}}}\n"
            f"camera: {{position: {list(eye)}, target: {list(target)}, fov: {fov}, near: 0.1, far: 100}}\n"
            f"objects:\n  - {{name: cloud, mesh: cloud.ply, point_size: {SIZE}, material: white}}\n"
            "materials: {white: {diffuse: [1, 1, 1]}}\n")
        with Renderer() as r:
            r.render(tmp / "scene.yaml")                   # load, upload, compile the programs
            ctx = r.executor.ctx
            prog = ctx.program(vertex_shader=VERT, fragment_shader=FRAG)
            vbo = ctx.buffer(np.concatenate([pos, col], axis=1).astype(np.float32).tobytes())
            vao = ctx.vertex_array(prog, [(vbo, "3f 3f", "in_position", "in_color")])
            vp = tf.perspective(fov, W / H, 0.1, 100.0) @ tf.look_at(eye, target, (0, 1, 0))
            prog["u_vp"].write(vp.T.astype(np.float32).tobytes())
            plain = PlainTargets(ctx, W, H, SAMPLES)

            def plain_frame() -> np.ndarray:
                plain.fbo.use()
                plain.fbo.clear(0, 0, 0, 1, depth=1.0)
                ctx.enable_only(moderngl.DEPTH_TEST | moderngl.PROGRAM_POINT_SIZE)
                vao.render(moderngl.POINTS, vertices=n)
                return plain.encode_and_read()

            plain_frame()
            times: dict[str, list[float]] = {"ggl": [], "plain": []}
            for _ in range(repeat):
                t = time.perf_counter()
                r.render(tmp / "scene.yaml")
                times["ggl"].append(time.perf_counter() - t)
                r.executor.make_current()
                t = time.perf_counter()
                plain_frame()
                times["plain"].append(time.perf_counter() - t)
            plain.release_targets()
            vao.release()
            vbo.release()
            prog.release()
    g, p = statistics.median(times["ggl"]), statistics.median(times["plain"])
    print(f"{n:,} points of {SIZE:g} px at {W}x{H}, {SAMPLES}x MSAA, warm, median of {repeat} alternated frames:")
    print(f"  ggl {g * 1000:.1f} ms, plain moderngl {p * 1000:.1f} ms, ggl/plain {g / p:.2f} (target <= 2)")


if __name__ == "__main__":
    main()
