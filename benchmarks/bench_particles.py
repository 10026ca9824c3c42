"""Particle benchmark: 100,000 additive fireflies at 1280x720 with 4x MSAA, one frame's update
+ render + read through a warm ``Renderer``, against a plain moderngl instanced-quad draw of
the same 100,000 quads in the same run; then 1,000,000 particles, and the update's share.

1. ggl: ``Renderer.render(parsed, frame=i)`` with a new frame each time, so every frame runs
   the particle update (``particles.simulate.instance_data``: one vectorised numpy step),
   compiles the render list, uploads the rows as an instance buffer, draws, encodes and reads
   back. The scene is parsed once, outside the timing. The plain loop draws the same rows
   (taken once from ``instance_data``, so static) with the same shaders
   (``shaders/particles.vert|frag`` through ``shader_source.source``), the same ``PassData``
   block (``passdata.pack`` of the compiled main pass), the same RGBA32F MSAA target and
   depth buffer, the same blend state, encode pass and read-back, every GL object created
   once: only the clear, the draw, the encode and the read are in its loop. The two are
   alternated (ggl, plain, ggl, plain, ...) so machine drift hits both; medians are reported
   with the ratio ggl / plain (the issue's target is at most 1.5x), and the plain loop's
   pixels are compared with ggl's for the same frame (identical, or the largest difference).
   The ggl frame is also split: the update alone, the compile (update included), and the
   executor (upload, draw, encode, read).
2. 1,000,000 particles: the time of one frame (update + render + read), and the plain loop's
   for the same rows.
3. The update's share: ``instance_data`` alone against the whole frame, for 100k and 1M.

The scene (fireflies preset: a 6 x 1 x 6 box, rising about 1.5 units, additive) is written to
a temporary folder, so the script needs nothing but the checkout.

Run: .venv/bin/python benchmarks/bench_particles.py [--repeat 15] [--repeat-1m 5] [--quick] [--samples 4]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _plain import PlainTargets  # noqa: E402

from ggl_cli.compile import compile_frame  # noqa: E402
from ggl_cli.compile.evaluate import frame_time  # noqa: E402
from ggl_cli.gpu import passdata, shader_source  # noqa: E402
from ggl_cli.particles import simulate  # noqa: E402
from ggl_cli.particles.emitter import Emitter, resolve  # noqa: E402
from ggl_cli.pipeline import Renderer  # noqa: E402
from ggl_cli.schema.validate import ParsedScene, parse_scene_file  # noqa: E402

BACKGROUND = (0.02, 0.02, 0.05)
FIRST_FRAME = 240          # 10 s in: the steady state (the preset prewarms anyway)


def scene(count: int, width: int, height: int, samples: int) -> dict:
    return {"ggl": 1,
            "output": {"width": width, "height": height, "samples": samples, "background": list(BACKGROUND)},
            "camera": {"position": [0, 3, 9], "target": [0, 1, 0]},
            "particles": [{"preset": "fireflies", "count": count, "seed": 7, "position": [0, 0, 0],
                           "blend": "additive"}]}


class PlainParticles(PlainTargets):
    """One instanced draw of static rows (x, y, z, size, r, g, b, a) with ggl's particle
    shaders, targets and state; every GL object made once."""

    def __init__(self, ctx, rows: np.ndarray, pass_block: bytes, defines, width: int, height: int, samples: int):
        import moderngl

        from ggl_cli.gpu.executor import _format
        from ggl_cli.renderlist import PARTICLE_LAYOUT
        super().__init__(ctx, width, height, samples)
        self.prog = ctx.program(vertex_shader=shader_source.source("particles.vert", defines),
                                fragment_shader=shader_source.source("particles.frag", defines))
        self.inst = ctx.buffer(np.ascontiguousarray(rows, np.float32).tobytes())
        self.instances = len(rows)
        ifmt, inames = _format(self.prog, list(PARTICLE_LAYOUT.instance))
        self.vao = ctx.vertex_array(self.prog, [(self.inst, ifmt + " /i", *inames)])
        self.block = ctx.buffer(pass_block)       # the shaders' PassData block: camera, fog
        self.prog["PassData"].binding = passdata.BINDING
        self.blend = (moderngl.SRC_ALPHA, moderngl.ONE) if dict(defines).get("ADDITIVE") else \
            (moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA)

    def frame(self) -> np.ndarray:
        import moderngl
        ctx = self.ctx
        self.fbo.use()
        ctx.viewport = (0, 0, *self.size)
        self.fbo.depth_mask = True
        self.fbo.clear(*BACKGROUND, 1.0, depth=1.0)
        ctx.enable_only(moderngl.DEPTH_TEST | moderngl.BLEND)
        ctx.depth_func = "<"
        ctx.blend_equation = moderngl.FUNC_ADD
        ctx.blend_func = self.blend
        self.fbo.depth_mask = False                # particles test depth, write none
        self.block.bind_to_uniform_block(passdata.BINDING)
        self.vao.render(moderngl.TRIANGLES, vertices=6, instances=self.instances)
        return self.encode_and_read()

    def release(self) -> None:
        for obj in (self.vao, self.inst, self.block, self.prog):
            obj.release()
        self.release_targets()


class Case:
    """One particle count: its parsed scene, emitter, a warm renderer and a plain loop built
    from frame ``FIRST_FRAME``'s rows."""

    def __init__(self, tmp: Path, count: int, width: int, height: int, samples: int, renderer: Renderer):
        path = tmp / f"particles_{count}.yaml"
        path.write_text(yaml.safe_dump(scene(count, width, height, samples), sort_keys=False), encoding="utf-8")
        self.parsed: ParsedScene = parse_scene_file(path)
        particles = self.parsed.scene.particles
        assert particles
        self.emitter: Emitter = resolve(particles[0], 0)
        self.r = renderer
        self.next_frame = FIRST_FRAME
        rl = compile_frame(self.parsed, renderer.library, frame=FIRST_FRAME)
        main = rl.pass_named("main")
        assert main.data is not None and len(main.items) == 1, main
        item = main.items[0]
        rows = simulate.instance_data(self.emitter, self.time(FIRST_FRAME))
        assert item.instance_data is not None and np.array_equal(item.instance_data, rows)
        self.live = len(rows)
        self.plain = PlainParticles(renderer.executor.ctx, rows, passdata.pack(main.data), item.program.defines,
                                    width, height, samples)
        first = renderer.render(self.parsed, frame=FIRST_FRAME).pixels   # also warms programs, targets
        diff = np.abs(first.astype(np.int16) - self.plain.frame().astype(np.int16))
        self.max_diff = int(diff.max())
        self.differing = int(np.count_nonzero(diff.max(axis=2)))
        flat = first.reshape(-1, 3)
        colours, counts = np.unique(flat, axis=0, return_counts=True)
        background = colours[np.argmax(counts)]                 # the most common colour
        self.lit = float(np.mean(np.any(flat != background, axis=1)))
        self.next_frame += 1

    def time(self, frame: int) -> float:
        return frame_time(self.parsed.scene, frame)

    def ggl_frame(self) -> None:
        """Update + compile + render + read of the next frame (a new time every call)."""
        self.r.render(self.parsed, frame=self.next_frame)
        self.next_frame += 1

    def update(self) -> None:
        simulate.instance_data(self.emitter, self.time(self.next_frame))
        self.next_frame += 1

    def compile(self) -> None:
        compile_frame(self.parsed, self.r.library, frame=self.next_frame)
        self.next_frame += 1

    def same_pixels(self) -> str:
        if self.max_diff == 0:
            return "identical pixels"
        return f"pixels differ: {self.differing} of them, by at most {self.max_diff}/255"


def seconds(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def alternated(fns: dict, repeat: int, warmup: int = 1) -> dict[str, float]:
    """Median seconds of each function, run in turn (a, b, a, b, ...) so drift hits all."""
    for _ in range(warmup):
        for fn in fns.values():
            fn()
    times: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(repeat):
        for k, fn in fns.items():
            times[k].append(seconds(fn))
    return {k: statistics.median(v) for k, v in times.items()}


def ms(s: float) -> str:
    return f"{s * 1000:7.1f} ms"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=15, help="frames per loop at 100k (default 15)")
    ap.add_argument("--repeat-1m", type=int, default=5, help="frames per loop at 1M (default 5)")
    ap.add_argument("--quick", action="store_true", help="3 frames at 100k, 1 at 1M")
    ap.add_argument("--size", default="1280x720")
    ap.add_argument("--samples", type=int, default=4)
    ap.add_argument("--skip-1m", action="store_true")
    args = ap.parse_args()
    rep, rep_1m = (3, 1) if args.quick else (args.repeat, args.repeat_1m)
    width, height = (int(v) for v in args.size.lower().split("x"))
    share: dict[int, tuple[float, float]] = {}
    with tempfile.TemporaryDirectory() as tmp_name, Renderer() as r:
        tmp = Path(tmp_name)
        info = r.gpu_info()
        print(f"bench_particles: fireflies, additive, {width}x{height}, {args.samples}x MSAA, "
              f"median of {rep} frames (1M: {rep_1m}), {info.renderer}")

        c = Case(tmp, 100_000, width, height, args.samples, r)
        rl = compile_frame(c.parsed, r.library, frame=FIRST_FRAME + 1)
        med = alternated({"ggl": c.ggl_frame, "plain": c.plain.frame, "update": c.update, "compile": c.compile,
                          "execute": lambda: r.executor.execute(rl)}, rep)
        ratio = med["ggl"] / med["plain"]
        print(f"[1] 100,000 particles ({c.live:,} live, {c.lit:.0%} of the pixels lit), update + render + read:")
        print(f"    plain moderngl instanced quads {ms(med['plain'])} | ggl Renderer.render {ms(med['ggl'])} | "
              f"ratio {ratio:.2f} (target <= 1.5) | {c.same_pixels()}")
        print(f"    ggl split: update {ms(med['update'])}, compile (update included) {ms(med['compile'])}, "
              f"executor on a compiled list (upload, draw, encode, read) {ms(med['execute'])}")
        share[100_000] = (med["update"], med["ggl"])
        c.plain.release()

        if not args.skip_1m:
            c = Case(tmp, 1_000_000, width, height, args.samples, r)
            med = alternated({"ggl": c.ggl_frame, "plain": c.plain.frame, "update": c.update, "compile": c.compile},
                             rep_1m, warmup=0)
            print(f"[2] 1,000,000 particles ({c.live:,} live, {c.lit:.0%} of the pixels lit): one frame, "
                  f"update + render + read {ms(med['ggl'])} ({1 / med['ggl']:.2f} fps)")
            print(f"    plain moderngl {ms(med['plain'])} (ratio {med['ggl'] / med['plain']:.2f}) | "
                  f"{c.same_pixels()} | ggl split: update {ms(med['update'])}, "
                  f"compile (update included) {ms(med['compile'])}")
            share[1_000_000] = (med["update"], med["ggl"])
            c.plain.release()

    print("[3] the update (simulate.instance_data alone) as a share of the whole frame:")
    for n, (upd, frame) in share.items():
        print(f"    {n:>9,} particles: update {ms(upd)} of {ms(frame)} = {upd / frame:.0%}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
