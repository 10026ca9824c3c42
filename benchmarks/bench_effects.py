"""Effects benchmark: a 50k-triangle scene at 1280x720 with fog, one shadowed directional
light and a skybox, against the same scene with none of the three, in the same run.

Both scenes render in one warm process (``Renderer``: the GL context, programs, meshes,
textures and targets stay resident, as in ``ggl watch``, batches and sequences), each frame
timed from the parsed scene to the pixels read back (compile, every pass, read-back). The two
are alternated (plain, effects, plain, effects, ...) so machine drift hits both; the median of
each is reported as frames per second, with the ratio effects / plain (the issue's target is
at most 2.0). ``--only fog|shadow|skybox`` adds one effect at a time too.

The 50k triangles are 12 spheres (3,968 triangles each) and a torus (3,072) over a ground; the
skybox's six faces are generated into a temporary folder (256 px gradients), so the script
needs nothing but the checkout.

Run: .venv/bin/python benchmarks/bench_effects.py [--repeat 15] [--size 1280x720] [--each]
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
from PIL import Image

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ggl_cli.pipeline import Renderer  # noqa: E402
from ggl_cli.schema.validate import parse_scene_file  # noqa: E402

FACES = ("px", "nx", "py", "ny", "pz", "nz")


def write_faces(folder: Path, size: int = 256) -> dict[str, str]:
    y = np.linspace(0.0, 1.0, size)[:, None, None]
    out = {}
    for i, face in enumerate(FACES):
        top = np.array([0.25, 0.45, 0.85]) * (0.9 + 0.02 * i)
        img = (1 - y) * top + y * np.array([0.85, 0.9, 0.95])
        img = np.broadcast_to(img, (size, size, 3))
        path = folder / f"sky_{face}.png"
        Image.fromarray((np.clip(img, 0, 1) * 255).astype(np.uint8)).save(path)
        out[face] = str(path)
    return out


def scene(width: int, height: int, fog: bool, shadow: bool, skybox: dict[str, str] | None) -> dict:
    objects = [{"name": f"ball{i}", "mesh": "sphere", "material": "red" if i % 2 else "blue",
                "position": [(i % 4) * 1.6 - 2.4, 0.6, (i // 4) * -1.8 + 1.0], "scale": 1.1}
               for i in range(12)]
    objects.append({"name": "ring", "mesh": "torus", "material": "red", "position": [0, 1.8, -1]})
    data: dict = {
        "ggl": 1,
        "output": {"width": width, "height": height, "samples": 4, "background": [0.1, 0.1, 0.12]},
        "camera": {"position": [0, 3.5, 7], "target": [0, 0.4, -1], "fov": 50},
        "lights": [{"type": "ambient", "color": [0.15, 0.15, 0.18]},
                   {"type": "directional", "direction": [-0.5, -1, -0.4], "shadow": shadow}],
        "materials": {"red": {"diffuse": [0.7, 0.15, 0.1], "specular": [0.5, 0.5, 0.5]},
                      "blue": {"diffuse": [0.15, 0.3, 0.7], "specular": [0.5, 0.5, 0.5]},
                      "ground": {"diffuse": [0.6, 0.6, 0.55]}},
        "ground": {"size": 20, "material": "ground"},
        "objects": objects,
    }
    if fog:
        data["fog"] = {"mode": "exp2", "density": 0.06, "color": [0.7, 0.72, 0.75]}
    if skybox:
        data["skybox"] = {"faces": skybox}
    return data


def frame_seconds(renderer: Renderer, parsed) -> float:
    t = time.perf_counter()
    renderer.render(parsed)
    return time.perf_counter() - t


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--size", default="1280x720")
    ap.add_argument("--each", action="store_true", help="also time each effect alone")
    args = ap.parse_args()
    width, height = (int(v) for v in args.size.lower().split("x"))
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        faces = write_faces(tmp)
        variants = {"plain": scene(width, height, False, False, None),
                    "effects": scene(width, height, True, True, faces)}
        if args.each:
            variants.update({"fog": scene(width, height, True, False, None),
                             "shadow": scene(width, height, False, True, None),
                             "skybox": scene(width, height, False, False, faces)})
        parsed = {}
        for name, data in variants.items():
            p = tmp / f"{name}.yaml"
            p.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
            parsed[name] = parse_scene_file(p)
        times: dict[str, list[float]] = {k: [] for k in variants}
        with Renderer() as r:
            for name in variants:                    # warm-up: programs, meshes, targets
                r.render(parsed[name])
                r.render(parsed[name])
            tris = getattr(r.render(parsed["plain"]).stats, "triangles", 0)
            for _ in range(args.repeat):
                for name in variants:
                    times[name].append(frame_seconds(r, parsed[name]))
            info = r.gpu_info()
    med = {k: statistics.median(v) for k, v in times.items()}
    print(f"bench_effects: {width}x{height}, 4x MSAA, {tris} triangles drawn (plain), "
          f"{args.repeat} frames each, median, {info.renderer}")
    for name, s in med.items():
        ratio = "" if name == "plain" else f"   {s / med['plain']:.2f}x plain"
        print(f"  {name:8s} {1 / s:6.2f} fps  ({s * 1000:6.1f} ms){ratio}")
    print(f"ratio effects/plain: {med['effects'] / med['plain']:.2f} (target <= 2.0)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
