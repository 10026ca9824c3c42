"""ggl against the tools users would pick instead: whole process to a finished PNG.

The same 100k-triangle OBJ (a UV sphere written by this script) at 1280x720, rendered by:

- ggl: ``ggl render scene.yaml -o out.png`` (4x MSAA, warm mesh disk cache);
- f3d 4.0 (PyPI wheel ``f3d``, the Python binding: the wheel ships no CLI): EGL engine, FXAA
  (f3d has no MSAA mode), ``render_to_image().save()``;
- pyrender (PyPI ``pyrender`` + trimesh, ``PYOPENGL_PLATFORM=egl``): ``OffscreenRenderer``
  (4x multisampled), PNG through Pillow.

f3d and pyrender are installed by this script into their own virtual environments under
``$XDG_CACHE_HOME/ggl/bench-peers`` (created once, reused). Every tool runs once first (warm
caches, byte-code compiled), then the three alternate, ``--repeat`` rounds; medians and the
ratios f3d/ggl and pyrender/ggl are printed (targets: >= 1.5 and >= 2.5).

Run: .venv/bin/python benchmarks/bench_peers.py [--repeat N]
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

CACHE = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "ggl" / "bench-peers"
PEERS = {"f3d": ["f3d==4.0.0"], "pyrender": ["pyrender==0.1.45", "trimesh"]}
W, H = 1280, 720
EYE, TARGET, FOV = (0.0, 0.3, 2.6), (0.0, 0.0, 0.0), 45.0

F3D_SCRIPT = """
import sys
import f3d
f3d.Log.set_verbose_level(f3d.Log.VerboseLevel.QUIET)
eng = f3d.Engine.create_egl()
eng.options["render.effect.antialiasing.mode"] = "fxaa"
eng.window.size = ({w}, {h})
eng.scene.add(sys.argv[1])
cam = eng.window.camera
cam.position, cam.focal_point, cam.view_up, cam.view_angle = {eye}, {target}, (0, 1, 0), {fov}
eng.window.render_to_image().save(sys.argv[2])
"""

PYRENDER_SCRIPT = """
import os, sys
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
import numpy as np, trimesh, pyrender
from PIL import Image
def look_at(eye, target):
    f = np.subtract(target, eye); f = f / np.linalg.norm(f)
    s = np.cross(f, (0, 1, 0)); s = s / np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.eye(4); m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = s, u, -f, eye
    return m
mesh = trimesh.load(sys.argv[1], force="mesh")
scene = pyrender.Scene(ambient_light=[0.1, 0.1, 0.1], bg_color=[0, 0, 0])
scene.add(pyrender.Mesh.from_trimesh(mesh, smooth=True))
scene.add(pyrender.PerspectiveCamera(yfov=np.radians({fov}), aspectRatio={w} / {h}), pose=look_at({eye}, {target}))
scene.add(pyrender.DirectionalLight(intensity=3.0), pose=look_at((1, 1, 1), (0, 0, 0)))
r = pyrender.OffscreenRenderer({w}, {h})
color, _ = r.render(scene)
Image.fromarray(color).save(sys.argv[2])
r.delete()
"""

SCENE = f"""ggl: 1
output: {{width: {W}, height: {H}, samples: 4}}
camera: {{position: {list(EYE)}, target: {list(TARGET)}, fov: {FOV}}}
lights:
  - {{type: ambient, color: [0.1, 0.1, 0.1]}}
  - {{type: directional, direction: [-1, -1, -1]}}
objects:
  - {{mesh: sphere.obj}}
"""


def venv_python(name: str) -> Path:
    """The peer's virtual environment (created and filled on first use)."""
    env = CACHE / name
    py = env / "bin" / "python"
    stamp = env / ".installed"
    if not stamp.exists():
        print(f"installing {name} into {env} ...", flush=True)
        subprocess.run([sys.executable, "-m", "venv", "--clear", str(env)], check=True)
        subprocess.run([str(py), "-m", "pip", "install", "-q", "--disable-pip-version-check", *PEERS[name]],
                       check=True)
        stamp.write_text(" ".join(PEERS[name]))
    return py


def timed_process(name: str, cmd: list[str], env: dict, cwd: Path) -> float:
    """Seconds ``cmd`` takes to write ``cwd/<name>.png`` (the benchmark stops if it does not)."""
    t = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=cwd)
    dt = time.perf_counter() - t
    if proc.returncode != 0 or not (cwd / f"{name}.png").exists():
        raise SystemExit(f"{name} failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
    return dt


def warm_and_cold(names, run, repeat: int) -> dict[str, dict[str, float]]:
    """Medians of ``repeat`` alternated ``run(name, cold)`` timings per name, warm (caches
    filled by a first run of each) then cold: ``{"warm": {name: s}, "cold": {name: s}}``."""
    results = {}
    for cold in (False, True):
        for name in names:                     # warm-up: byte-code, driver caches, disk caches
            run(name, False)
        times: dict[str, list[float]] = {k: [] for k in names}
        for _ in range(repeat):
            for name in names:
                times[name].append(run(name, cold))
        results["cold" if cold else "warm"] = {k: statistics.median(v) for k, v in times.items()}
    return results


def keep_images(names, tmp: Path) -> None:
    """``--keep DIR``: copy each tool's ``<name>.png`` there, to look at them side by side."""
    if "--keep" not in sys.argv:
        return
    import shutil
    keep = Path(sys.argv[sys.argv.index("--keep") + 1])
    keep.mkdir(parents=True, exist_ok=True)
    for name in names:
        shutil.copy(tmp / f"{name}.png", keep / f"{name}.png")


def write_obj(path: Path) -> int:
    from ggl_cli.assets.primitives import sphere
    m = sphere(224, 224)
    lines = [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in m.positions]
    lines += [f"vn {x:.6f} {y:.6f} {z:.6f}" for x, y, z in m.normals]
    lines += [f"f {a}//{a} {b}//{b} {c}//{c}" for a, b, c in (m.indices + 1)]
    path.write_text("\n".join(lines) + "\n")
    return int(m.triangle_count)


def main() -> None:
    repeat = int(sys.argv[sys.argv.index("--repeat") + 1]) if "--repeat" in sys.argv else 7
    ggl = Path(sys.executable).parent / "ggl"
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        tris = write_obj(tmp / "sphere.obj")
        (tmp / "scene.yaml").write_text(SCENE)
        fmt = {"w": W, "h": H, "eye": EYE, "target": TARGET, "fov": FOV}
        (tmp / "f3d_render.py").write_text(F3D_SCRIPT.format(**fmt))
        (tmp / "pyrender_render.py").write_text(PYRENDER_SCRIPT.format(**fmt))
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        cmds = {
            "ggl": [str(ggl), "render", str(tmp / "scene.yaml"), "-o", str(tmp / "ggl.png")],
            "f3d": [str(venv_python("f3d")), str(tmp / "f3d_render.py"), str(tmp / "sphere.obj"), str(tmp / "f3d.png")],
            "pyrender": [str(venv_python("pyrender")), str(tmp / "pyrender_render.py"), str(tmp / "sphere.obj"),
                         str(tmp / "pyrender.png")],
        }
        times: dict[str, list[float]] = {k: [] for k in cmds}

        def run(name: str) -> float:
            t = time.perf_counter()
            proc = subprocess.run(cmds[name], capture_output=True, text=True, env=env, cwd=tmp)
            dt = time.perf_counter() - t
            if proc.returncode != 0 or not (tmp / f"{name}.png").exists():
                raise SystemExit(f"{name} failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
            return dt

        for name in cmds:                       # warm-up: caches, byte-code, driver shader caches
            run(name)
        for _ in range(repeat):
            for name in cmds:
                times[name].append(run(name))
        med = {k: statistics.median(v) for k, v in times.items()}
        print(f"{tris} triangles, {W}x{H}, whole process to a PNG, median of {repeat} alternated runs:")
        for name in cmds:
            print(f"    {name:<9} {med[name]:.3f} s   (min {min(times[name]):.3f}, max {max(times[name]):.3f})")
        print(f"    f3d/ggl      {med['f3d'] / med['ggl']:.2f}   (target >= 1.5)")
        print(f"    pyrender/ggl {med['pyrender'] / med['ggl']:.2f}   (target >= 2.5)")


if __name__ == "__main__":
    main()
