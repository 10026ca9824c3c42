"""``ggl watch`` latency: from saving the scene file to the new image decoded in the page.

A headless Chromium (Playwright) opens the preview of a showcase-like scene at 640x480; the
scene is edited N times (the camera's field of view moves a little each time, so every save is a
real re-render). For each edit Python notes ``time.time()*1000`` just before writing the file,
and the page notes ``Date.now()`` when the new frame has decoded and been swapped in
(``window.__ggl.frames``); the difference is the latency (same machine, same clock).

The baseline, timed in the same run with a warm Renderer of its own: a direct render + PNG
encode of the same scene with the same edits (what ``ggl render`` costs without process start).
The ratio says what watching adds (debounce, file event, HTTP, decode). Target: median <= 300 ms.

Scene: a copy of ``scenes/showcase.yaml`` (file paths made absolute) when it renders here,
else of ``/tmp/t/s.yaml``, else a built-in copy of that small scene; always at 640x480.

Run: .venv/bin/python benchmarks/bench_watch_latency.py [-n 15] [--scene PATH] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

CHROMIUM = os.environ.get("GGL_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic",
                 "--force-color-profile=srgb"]
TARGET_MS = 300.0

FALLBACK_SCENE = """\
ggl: 1
output: {width: 640, height: 480}
camera: {position: [0, 2, 5]}
lights:
  - {type: ambient, color: [0.1, 0.1, 0.1]}
  - {type: directional, direction: [-1, -1, -1]}
  - {type: point, position: [2, 2, 2], color: [1, 0.5, 0.2]}
materials:
  red: {diffuse: [0.8, 0.1, 0.1], specular: [0.5, 0.5, 0.5], shininess: 32}
ground: {size: 10}
objects:
  - {mesh: sphere, material: red, position: [0, 0.5, 0]}
  - {mesh: cube, position: [1.5, 0.5, 0], rotation: [0, 30, 0]}
  - {mesh: cube, position: [100, 0.5, 0], name: far}
"""


def percentile(xs: list[float], q: float) -> float:
    s = sorted(xs)
    k = (len(s) - 1) * q
    lo, hi = int(k), min(int(k) + 1, len(s) - 1)
    return s[lo] + (s[hi] - s[lo]) * (k - lo)


def edited(data: dict, i: int) -> str:
    d = json.loads(json.dumps(data))
    cam = d.setdefault("camera", {})
    cam["fov"] = float(cam.get("fov", 50.0)) + 0.25 * (i + 1)
    return yaml.safe_dump(d, sort_keys=False)


def absolute_assets(data: dict, base: Path) -> dict:
    """Make every file path the scene names (``io.scene_files.declared_files``: meshes,
    textures, skybox images, particle sprites) absolute, so a copy renders anywhere."""
    from ggl_cli.io.scene_files import declared_files
    for f in declared_files(data, base):
        node = data
        for part in f.loc[:-1]:
            node = node[part]
        node[f.loc[-1]] = str(Path(f.path).expanduser().resolve())
    return data


def prepare(workdir: Path, scene_arg: str | None) -> tuple[Path, str]:
    """Copy the scene (at 640x480, asset paths made absolute) into ``workdir``; falls back to
    the next candidate when it does not render here. Returns (scene path, description)."""
    from ggl_cli.pipeline import Renderer
    candidates = [Path(scene_arg)] if scene_arg else [ROOT / "scenes" / "showcase.yaml", Path("/tmp/t/s.yaml")]
    reasons = []
    for src in candidates:
        if not src.is_file():
            reasons.append(f"{src}: missing")
            continue
        data = absolute_assets(yaml.safe_load(src.read_text(encoding="utf-8")), src.resolve().parent)
        data.setdefault("output", {}).update(width=640, height=480)
        dst = workdir / src.name
        dst.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
        try:
            with Renderer() as r:
                r.render(dst)
        except Exception as exc:
            reasons.append(f"{src} does not render here ({type(exc).__name__}: {str(exc).splitlines()[0]})")
            dst.unlink()
            continue
        return dst, str(src) + ("" if not reasons else f"  [fallback: {'; '.join(reasons)}]")
    dst = workdir / "builtin_small.yaml"
    dst.write_text(FALLBACK_SCENE, encoding="utf-8")
    return dst, f"built-in copy of /tmp/t/s.yaml at 640x480  [fallback: {'; '.join(reasons)}]"


def run(n: int, scene_arg: str | None) -> dict:
    from playwright.sync_api import sync_playwright

    from ggl_cli.pipeline import Renderer
    from ggl_cli.watch.session import WatchSession
    from ggl_cli.writers.image import encode_png

    with tempfile.TemporaryDirectory(prefix="ggl-bench-watch-") as tmp:
        scene, desc = prepare(Path(tmp), scene_arg)
        base = yaml.safe_load(scene.read_text(encoding="utf-8"))
        latencies, render_ms, encode_ms = [], [], []
        with WatchSession(scene, port=0) as s, sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": 1000, "height": 800})
            page.goto(s.url)
            page.wait_for_function("() => (window.__ggl.shown[0] || 0) >= 1", timeout=60_000)
            st = s.state.slot(0)
            assert st is not None                   # a one-file session has scene 0
            if st.errors:
                raise SystemExit(f"the scene does not render: {st.errors}")
            for i in range(n):
                s.wait_idle(30)
                time.sleep(0.25)                    # separate saves, well past the debounce
                slot = s.state.slot(0)
                assert slot is not None
                v = slot.version
                text = edited(base, i)
                t_save = time.time() * 1000.0
                scene.write_text(text, encoding="utf-8")
                page.wait_for_function(f"() => (window.__ggl.shown[0] || 0) >= {v + 1}", timeout=30_000)
                t_shown = page.evaluate(f"() => window.__ggl.frames.find(f => f.id === 0 && f.v === {v + 1}).t")
                latencies.append(t_shown - t_save)
                slot = s.state.slot(0)
                assert slot is not None
                render_ms.append(slot.seconds * 1000)
                encode_ms.append(slot.encode_seconds * 1000)
            browser.close()
        # baseline: the same scene, the same edits, a direct warm render + encode
        baseline = []
        with Renderer() as r:
            r.render(scene)
            for i in range(n):
                scene.write_text(edited(base, i), encoding="utf-8")
                t = time.perf_counter()
                encode_png(r.render(scene).pixels)
                baseline.append((time.perf_counter() - t) * 1000)
    med, p90, bmed = statistics.median(latencies), percentile(latencies, 0.9), statistics.median(baseline)
    return {"scene": desc, "n": n, "median_ms": med, "p90_ms": p90, "min_ms": min(latencies),
            "max_ms": max(latencies), "baseline_median_ms": bmed, "ratio": med / bmed,
            "render_median_ms": statistics.median(render_ms), "encode_median_ms": statistics.median(encode_ms),
            "target_ms": TARGET_MS, "pass": med <= TARGET_MS, "latencies_ms": latencies}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-n", type=int, default=15, help="number of edits (default 15)")
    ap.add_argument("--scene", help="scene to use instead of scenes/showcase.yaml")
    ap.add_argument("--json", action="store_true", help="print the result as JSON")
    args = ap.parse_args()
    if not Path(CHROMIUM).exists():
        print(f"{CHROMIUM} not found: apt-get install -y chromium", file=sys.stderr)
        return 2
    res = run(args.n, args.scene)
    if args.json:
        print(json.dumps(res, indent=2))
        return 0 if res["pass"] else 1
    print(f"ggl watch latency, save -> new image decoded in the page ({res['n']} edits)")
    print(f"  scene:     {res['scene']}")
    print(f"  median:    {res['median_ms']:7.1f} ms   (target <= {TARGET_MS:.0f} ms: "
          f"{'PASS' if res['pass'] else 'FAIL'})")
    print(f"  p90:       {res['p90_ms']:7.1f} ms   (min {res['min_ms']:.1f}, max {res['max_ms']:.1f})")
    print(f"  in watch:  render {res['render_median_ms']:.1f} ms + encode {res['encode_median_ms']:.1f} ms (medians)")
    print(f"  baseline:  {res['baseline_median_ms']:7.1f} ms   (direct warm render + PNG encode, same scene, same run)")
    print(f"  ratio:     {res['ratio']:7.2f}x  (watch latency / baseline)")
    return 0 if res["pass"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
