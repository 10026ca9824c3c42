"""ggl against f3d for an HDR-lit PBR model: whole process to a finished PNG.

A 100k-triangle UV-sphere OBJ (``bench_peers.write_obj``), metallic 1, roughness 0.3, lit by a
2048x1024 HDR (the asset script's procedural studio at 2k) that is also the background, tone
mapped, 1280x720:

- ggl: ``ggl render scene.yaml -o out.png`` (``shading: pbr``, ``environment`` with
  ``background: true``, ``tone_mapping: aces``, 4x MSAA);
- f3d 4.0 (PyPI wheel, Python binding, EGL): ``render.hdri.file`` with ``render.hdri.ambient``
  and ``render.background.skybox``, ``render.effect.tone_mapping``, FXAA,
  ``model.material.metallic`` / ``roughness``.

Both prefilter the HDR on first use and cache the result on disk (ggl beside its mesh cache,
f3d in its ``cache_path``). Two conditions, each with alternated runs and medians: **warm**
(both caches filled by a first run) and **cold** (each cache emptied before every run: a new
HDR). f3d is installed into ``$XDG_CACHE_HOME/ggl/bench-peers/f3d`` (``bench_peers.py``'s).

Run: .venv/bin/python benchmarks/bench_pbr_peers.py [--repeat N] [--keep DIR] (DIR: where the two
PNGs are copied, to look at them side by side)
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "assets"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_peers import EYE, FOV, TARGET, H, W, keep_images, timed_process, venv_python, warm_and_cold, write_obj  # noqa: E402
from make_assets import studio_hdr  # type: ignore[import-not-found]  # noqa: E402

from ggl_cli.assets.hdr import write_hdr  # noqa: E402

F3D_SCRIPT = """
import sys
import f3d
f3d.Log.set_verbose_level(f3d.Log.VerboseLevel.QUIET)
eng = f3d.Engine.create_egl()
eng.cache_path = sys.argv[4]
opt = eng.options
opt["render.hdri.file"] = sys.argv[3]
opt["render.hdri.ambient"] = True
opt["render.background.skybox"] = "enabled"
opt["render.effect.tone_mapping"] = True
opt["render.effect.antialiasing.mode"] = "fxaa"
opt["model.material.metallic"] = 1.0
opt["model.material.roughness"] = 0.3
eng.window.size = ({w}, {h})
eng.scene.add(sys.argv[1])
cam = eng.window.camera
cam.position, cam.focal_point, cam.view_up, cam.view_angle = {eye}, {target}, (0, 1, 0), {fov}
eng.window.render_to_image().save(sys.argv[2])
"""

SCENE = f"""ggl: 1
output: {{width: {W}, height: {H}, samples: 4, tone_mapping: aces}}
camera: {{position: {list(EYE)}, target: {list(TARGET)}, fov: {FOV}}}
environment: {{source: studio_2k.hdr, background: true}}
materials:
  metal: {{base_color: [1, 1, 1], metallic: 1, roughness: 0.3}}
objects:
  - {{mesh: sphere.obj, material: metal, shading: pbr}}
"""


def main() -> None:
    repeat = int(sys.argv[sys.argv.index("--repeat") + 1]) if "--repeat" in sys.argv else 5
    ggl = Path(sys.executable).parent / "ggl"
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        tris = write_obj(tmp / "sphere.obj")
        write_hdr(tmp / "studio_2k.hdr", studio_hdr(2048, supersample=1))
        (tmp / "scene.yaml").write_text(SCENE)
        (tmp / "f3d_render.py").write_text(F3D_SCRIPT.format(w=W, h=H, eye=EYE, target=TARGET, fov=FOV))
        caches = {"ggl": tmp / "ggl-cache", "f3d": tmp / "f3d-cache"}
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        envs = {"ggl": {**env, "XDG_CACHE_HOME": str(caches["ggl"])}, "f3d": env}
        cmds = {
            "ggl": [str(ggl), "render", str(tmp / "scene.yaml"), "-o", str(tmp / "ggl.png")],
            "f3d": [str(venv_python("f3d")), str(tmp / "f3d_render.py"), str(tmp / "sphere.obj"), str(tmp / "f3d.png"),
                    str(tmp / "studio_2k.hdr"), str(caches["f3d"])],
        }

        def run(name: str, cold: bool) -> float:
            if cold:
                shutil.rmtree(caches[name], ignore_errors=True)
            caches[name].mkdir(exist_ok=True)
            return timed_process(name, cmds[name], envs[name], tmp)

        results = warm_and_cold(list(cmds), run, repeat)
        keep_images(cmds, tmp)
        print(f"{tris} triangles, metallic 1 roughness 0.3, 2048x1024 HDR lighting and background, {W}x{H}, "
              f"whole process to a PNG, median of {repeat} alternated runs:")
        for cond, med in results.items():
            print(f"  {cond} HDR caches: ggl {med['ggl']:.3f} s, f3d {med['f3d']:.3f} s, "
                  f"f3d/ggl {med['f3d'] / med['ggl']:.2f}")


if __name__ == "__main__":
    main()
