"""Sequence benchmark: the showcase animated (its sparks move, so every frame differs) at
1280x720, every number against a baseline measured in the same run.

1. PNG frames: 120 frames through ggl's sequence pipeline (``run_sequence``: the next frame
   renders while a small thread pool encodes and writes the previous ones atomically) against
   a plain loop that renders (``Renderer.render``), reads and saves each frame in turn with
   Pillow (``Image.save``, its default PNG level, no temp file). Both use one warm renderer in
   this process, on the same frames, alternated in chunks (ggl, plain, ggl, plain, ...) so
   drift hits both; target at least 1.5x faster. Also printed: the loop without saving
   (``Renderer.render`` alone, the floor any pipeline on one renderer can reach: with two cores
   busy rasterising, encoding has only idle time to fill) and the pixels of both compared.
2. MP4: a whole ``ggl render ... -o clip.mp4`` process of 300 frames at 1280x720 (H.264 via
   imageio-ffmpeg), seconds end to end and frames per second (target at most 15 s); the video
   is decoded back and its frames counted.
3. ``--jobs 2`` against ``--jobs 1``: whole ``ggl render ... -o DIR/`` processes of 48 frames,
   alternated; outputs compared byte for byte.

The scene is a copy of ``scenes/showcase.yaml`` with ``animation: {fps: 24, frames: N}`` and
the size set, written to a temp folder that links ``assets/`` (so its relative paths resolve).

Run: .venv/bin/python benchmarks/bench_sequence.py [--quick] [--frames 120] [--mp4-frames 300] [--jobs-frames 48]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ggl_cli.pipeline import Renderer, load_scene  # noqa: E402
from ggl_cli.sequence.plan import plan_output  # noqa: E402
from ggl_cli.sequence.run import Options, run_sequence  # noqa: E402

sys.path.insert(0, str(ROOT / "benchmarks"))
from _proc import ggl, write_scene  # noqa: E402


def scene_file(tmp: Path, frames: int, width: int, height: int) -> Path:
    data = yaml.safe_load((ROOT / "scenes" / "showcase.yaml").read_text(encoding="utf-8"))
    data["output"].update(width=width, height=height)
    data["animation"] = {"fps": 24, "frames": frames}
    return write_scene(tmp, f"showcase_{frames}.yaml", data)


def png_frames(tmp: Path, frames: int, chunk: int, size: tuple[int, int]) -> dict:
    from PIL import Image
    path = scene_file(tmp, frames, *size)
    parsed = load_scene(path)
    out_ggl, out_plain = tmp / "png_ggl", tmp / "png_plain"
    out_plain.mkdir()
    t_ggl = t_plain = t_render = 0.0
    with Renderer() as r:
        r.render(parsed, frame=0)                            # warm: programs, meshes, textures, sky
        for a in range(0, frames, chunk):
            b = min(frames, a + chunk)
            plan = plan_output(parsed.scene, parsed.path, f"{out_ggl}/", frames=f"{a}:{b}")
            t = time.perf_counter()
            run_sequence(parsed, plan, Options(progress="quiet"), renderer=r)
            t_ggl += time.perf_counter() - t
            t = time.perf_counter()
            for i in range(a, b):
                px = r.render(parsed, frame=i).pixels
                Image.fromarray(px).save(out_plain / f"frame_{i:04d}.png")
            t_plain += time.perf_counter() - t
        floor_frames = list(range(0, frames, max(1, frames // max(1, min(frames, 24)))))
        t = time.perf_counter()
        for i in floor_frames:
            r.render(parsed, frame=i)
        t_render = (time.perf_counter() - t) / len(floor_frames) * frames
    worst = 0
    for i in (0, frames // 2, frames - 1):
        got = np.asarray(Image.open(out_ggl / f"frame_{i:04d}.png"), dtype=np.int16)
        ref = np.asarray(Image.open(out_plain / f"frame_{i:04d}.png"), dtype=np.int16)
        worst = max(worst, int(np.abs(got - ref).max()))
    return {"ggl": t_ggl, "plain": t_plain, "render": t_render, "worst": worst,
            "bytes_ggl": sum(p.stat().st_size for p in out_ggl.glob("*.png")),
            "bytes_plain": sum(p.stat().st_size for p in out_plain.glob("*.png"))}


def mp4(tmp: Path, frames: int, size: tuple[int, int]) -> dict:
    import imageio_ffmpeg
    path = scene_file(tmp, frames, *size)
    out = tmp / "clip.mp4"
    seconds = ggl("render", path, "-o", out, "-q", cwd=tmp)
    gen = imageio_ffmpeg.read_frames(str(out))
    meta = next(gen)
    count = sum(1 for _ in gen)
    return {"seconds": seconds, "frames": count, "fps": meta["fps"], "bytes": out.stat().st_size}


def jobs(tmp: Path, frames: int, size: tuple[int, int], repeat: int) -> dict:
    path = scene_file(tmp, frames, *size)
    t1, t2 = [], []
    for k in range(repeat):
        t1.append(ggl("render", path, "-o", f"j1_{k}/", "-q", "-j", "1", cwd=tmp))
        t2.append(ggl("render", path, "-o", f"j2_{k}/", "-q", "-j", "2", cwd=tmp))
    same = all((tmp / f"j1_0/{p.name}").read_bytes() == p.read_bytes() for p in (tmp / "j2_0").glob("*.png"))
    return {"j1": float(np.median(t1)), "j2": float(np.median(t2)), "same": same}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="24 PNG frames, a 48-frame MP4, 12 frames for --jobs")
    ap.add_argument("--frames", type=int, default=120)
    ap.add_argument("--mp4-frames", type=int, default=300)
    ap.add_argument("--jobs-frames", type=int, default=48)
    ap.add_argument("--repeat", type=int, default=1, help="--jobs runs of each")
    ap.add_argument("--size", default="1280x720")
    args = ap.parse_args()
    if args.quick:
        args.frames, args.mp4_frames, args.jobs_frames = 24, 48, 12
    size = tuple(int(v) for v in args.size.lower().split("x"))
    print(f"showcase animated at {size[0]}x{size[1]}, {os.cpu_count()} cores", flush=True)
    with tempfile.TemporaryDirectory(prefix="ggl-bench-seq-") as tmp_name:
        tmp = Path(tmp_name)
        p = png_frames(tmp, args.frames, max(1, min(24, args.frames // 2)), size)  # type: ignore[arg-type]
        n = args.frames
        print(f"PNG frames, {n}: ggl {p['ggl']:.2f} s ({n / p['ggl']:.2f} fps), plain loop {p['plain']:.2f} s "
              f"({n / p['plain']:.2f} fps): ggl {p['plain'] / p['ggl']:.2f}x faster (target >= 1.5x); "
              f"Renderer.render alone {p['render']:.2f} s, so at most {p['plain'] / p['render']:.2f}x; "
              f"largest pixel difference {p['worst']}; files {p['bytes_ggl'] / 2**20:.1f} MB vs "
              f"{p['bytes_plain'] / 2**20:.1f} MB", flush=True)
        v = mp4(tmp, args.mp4_frames, size)  # type: ignore[arg-type]
        print(f"MP4, {args.mp4_frames} frames: {v['seconds']:.1f} s end to end "
              f"({args.mp4_frames / v['seconds']:.2f} fps; target <= 15 s), decoded {v['frames']} frames "
              f"at {v['fps']} fps, {v['bytes'] / 2**20:.1f} MB; Renderer.render alone would take "
              f"{p['render'] / n * args.mp4_frames:.1f} s for these frames", flush=True)
        j = jobs(tmp, args.jobs_frames, size, args.repeat)  # type: ignore[arg-type]
        print(f"--jobs 2 vs --jobs 1, {args.jobs_frames} PNG frames: {j['j2']:.1f} s vs {j['j1']:.1f} s "
              f"({j['j1'] / j['j2']:.2f}x), bytes {'identical' if j['same'] else 'DIFFERENT'}", flush=True)


if __name__ == "__main__":
    main()
