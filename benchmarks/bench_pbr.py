"""PBR benchmark: what ``shading: pbr`` under a 2k HDR environment costs, in one run.

1. **Per-pixel cost.** The effects benchmark's 50k-triangle scene (12 spheres, a torus, a
   ground) at 1280x720 with 4x MSAA in one warm process (``Renderer``), every frame timed from
   the parsed scene to the pixels read back, two variants alternated so drift hits both:
   ``blinn`` (the thesis's shading, the HDR drawn as the sky) and ``pbr`` (metallic-roughness
   materials lit by that HDR as ``environment``, drawn as the background, PBR Neutral tone
   mapping). Medians as frames per second and the ratio pbr / blinn (the issue's target: at most
   1.25). The environment is prefiltered before timing (its textures stay resident).
2. **Prefiltering** a 2048x1024 HDR (the asset script's procedural studio at 2k): the first use
   (decode, GPU prefilter, BRDF LUT, disk-cache write) in a fresh renderer with an empty disk
   cache, and a warm disk-cache hit in another fresh renderer (a new GL context: what a second
   ``ggl render`` process pays); the issue's targets: within 2 s and within 50 ms.

Run: .venv/bin/python benchmarks/bench_pbr.py [--repeat 15] [--size 1280x720]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "assets"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_effects import frame_seconds  # noqa: E402
from bench_effects import scene as effects_scene  # noqa: E402
from make_assets import studio_hdr  # type: ignore[import-not-found]  # noqa: E402

from ggl_cli.assets.hdr import write_hdr  # noqa: E402
from ggl_cli.pipeline import Renderer  # noqa: E402
from ggl_cli.schema.validate import parse_scene_file  # noqa: E402


def scene(width: int, height: int, hdr: str, pbr: bool) -> dict:
    """bench_effects' scene without fog or shadows: with the HDR as the sky (blinn), or in pbr
    (the same materials with metallic / roughness) lit by the HDR as ``environment``."""
    data = effects_scene(width, height, fog=False, shadow=False, skybox=None)
    if not pbr:
        data["skybox"] = {"equirect": hdr}
        return data
    for obj in data["objects"]:
        obj["shading"] = "pbr"
    data["ground"]["shading"] = "pbr"
    mats = data["materials"]
    mats["red"].update(metallic=1.0, roughness=0.35)
    mats["blue"]["roughness"] = 0.6
    mats["ground"]["roughness"] = 0.8
    data["environment"] = {"source": hdr, "background": True}
    data["output"]["tone_mapping"] = "pbr_neutral"
    return data


def prefilter_times(scene_path: Path, cache: Path) -> tuple[float, float, float, float]:
    """(first use: the environment's share, its frame; disk hit: share, frame) in seconds."""
    os.environ["XDG_CACHE_HOME"] = str(cache)
    out = []
    for _ in range(2):
        with Renderer() as r:
            r.gpu_info()                             # the GL context, before timing
            parsed = parse_scene_file(scene_path)
            t = time.perf_counter()
            r.render(parsed)
            frame = time.perf_counter() - t
            stats = r.executor.environment_stats
            out += [stats["seconds"] + stats["lut_seconds"], frame]
    return out[0], out[1], out[2], out[3]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--size", default="1280x720")
    args = ap.parse_args()
    width, height = (int(v) for v in args.size.split("x"))
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        hdr = d / "studio_2k.hdr"
        write_hdr(hdr, studio_hdr(2048, supersample=1))
        paths = {}
        for name, pbr in (("blinn", False), ("pbr", True)):
            paths[name] = d / f"{name}.yaml"
            paths[name].write_text(yaml.safe_dump(scene(width, height, str(hdr), pbr)), encoding="utf-8")

        first, first_frame, hit, hit_frame = prefilter_times(paths["pbr"], d / "cache")
        with Renderer() as r:
            parsed = {k: parse_scene_file(p) for k, p in paths.items()}
            for p in parsed.values():                 # warm: programs, meshes, textures, environment
                r.render(p)
                r.render(p)
            times: dict[str, list[float]] = {k: [] for k in parsed}
            for _ in range(args.repeat):
                for k, p in parsed.items():
                    times[k].append(frame_seconds(r, p))
            info = r.gpu_info()
        med = {k: statistics.median(v) for k, v in times.items()}
        print(f"renderer: {info.renderer}; {width}x{height}, 4x MSAA, 50k triangles, 2048x1024 HDR, "
              f"median of {args.repeat}")
        for k in ("blinn", "pbr"):
            print(f"  {k:6s} {1 / med[k]:7.2f} fps  ({med[k] * 1000:7.1f} ms)")
        print(f"  pbr / blinn: {med['pbr'] / med['blinn']:.2f}x  (target <= 1.25x)")
        print(f"first use of the 2048x1024 HDR in a fresh renderer, empty disk cache: {first * 1000:.0f} ms in "
              f"the prefilter and LUT (GPU, readback, disk write); the first frame costs "
              f"{(first_frame - hit_frame) * 1000:.0f} ms more than with a warm disk cache (target <= 2000 ms)")
        print(f"warm disk-cache hit in a fresh renderer: {hit * 1000:.1f} ms (target <= 50 ms); first frames "
              f"{first_frame * 1000:.0f} ms cold, {hit_frame * 1000:.0f} ms warm")


if __name__ == "__main__":
    main()
