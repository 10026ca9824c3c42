"""ggl against f3d for a textured PBR GLB: whole process to a 1280x720 PNG, no scene file.

The model is made here (the shared assets hold no model of this kind): a 46k-triangle
bumpy sphere with positions, normals, tangents-free UVs and a metallic-roughness material
whose five maps are 2048x2048 JPEGs embedded in the GLB (base colour, metallic-roughness,
normal, occlusion, emissive), the shape of the Khronos DamagedHelmet.

- ggl: ``ggl render model.glb --size 1280x720 -o ggl.png`` (the model as the scene: framed,
  pbr in the studio HDR, a key light, pbr_neutral, 4x MSAA);
- f3d 4.0 (PyPI wheel, Python binding, EGL): ``scene.add`` of the GLB, its default lighting,
  1280x720, ``render_to_image``.

Two conditions, alternated runs and medians: **warm** (every cache filled by a first run:
ggl's disk cache holds the decoded textures, the primitives and the prefiltered studio) and
**cold** (ggl's cache folder emptied before every run; f3d keeps nothing between runs).
f3d is installed into ``$XDG_CACHE_HOME/ggl/bench-peers/f3d`` (``bench_peers.py``).

Run: .venv/bin/python benchmarks/bench_model_peers.py [--repeat N] [--keep DIR]
"""

from __future__ import annotations

import io
import json
import os
import shutil
import struct
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_peers import keep_images, timed_process, venv_python, warm_and_cold  # noqa: E402

W, H = 1280, 720
F3D_SCRIPT = """
import sys
import f3d
f3d.Log.set_verbose_level(f3d.Log.VerboseLevel.QUIET)
eng = f3d.Engine.create_egl()
eng.window.size = ({w}, {h})
eng.scene.add(sys.argv[1])
eng.window.camera.reset_to_bounds()
eng.window.render_to_image().save(sys.argv[2])
"""


def _texture(kind: str, size: int, rng: np.random.Generator) -> bytes:
    from PIL import Image
    y, x = np.mgrid[0:size, 0:size].astype(np.float32) / size
    noise = rng.random((size // 16, size // 16)).astype(np.float32)
    big = np.kron(noise, np.ones((16, 16), np.float32))
    if kind == "base":
        rgb = np.stack([0.5 + 0.4 * np.sin(9 * x), 0.4 + 0.3 * big, 0.3 + 0.3 * np.cos(7 * y)], -1)
    elif kind == "mr":
        rgb = np.stack([np.ones_like(x), 0.3 + 0.6 * big, (big > 0.5).astype(np.float32)], -1)
    elif kind == "normal":
        rgb = np.stack([0.5 + 0.2 * np.sin(40 * x), 0.5 + 0.2 * np.cos(40 * y), np.ones_like(x) * 0.9], -1)
    elif kind == "occlusion":
        rgb = np.repeat((0.6 + 0.4 * big)[..., None], 3, -1)
    else:
        rgb = np.stack([(big > 0.9) * 1.0, (big > 0.9) * 0.6, np.zeros_like(x)], -1)
    img = Image.fromarray((np.clip(rgb, 0, 1) * 255).astype(np.uint8))
    out = io.BytesIO()
    img.save(out, "JPEG", quality=90)
    return out.getvalue()


def write_model(path: Path, segments: int = 152, size: int = 2048) -> int:
    """The benchmark GLB; returns its triangle count."""
    rng = np.random.default_rng(7)
    rings, sides = segments, segments
    v, u = np.meshgrid(np.linspace(0, 1, rings + 1), np.linspace(0, 1, sides + 1), indexing="ij")
    theta, phi = v * np.pi, u * 2 * np.pi
    r = 1.0 + 0.03 * np.sin(12 * phi) * np.sin(9 * theta)
    pos = np.stack([r * np.sin(theta) * np.cos(phi), r * np.cos(theta), r * np.sin(theta) * np.sin(phi)], -1)
    nrm = pos / np.linalg.norm(pos, axis=-1, keepdims=True)
    uv = np.stack([u, v], -1)
    idx = []
    for i in range(rings):
        for j in range(sides):
            a, b = i * (sides + 1) + j, (i + 1) * (sides + 1) + j
            idx += [a, b, a + 1, a + 1, b, b + 1]
    pos = pos.reshape(-1, 3).astype(np.float32)
    nrm = nrm.reshape(-1, 3).astype(np.float32)
    uv = uv.reshape(-1, 2).astype(np.float32)
    ind = np.asarray(idx, np.uint32)
    images = [_texture(k, size, rng) for k in ("base", "mr", "normal", "occlusion", "emissive")]
    chunks, views, offset = [], [], 0
    for data in [pos.tobytes(), nrm.tobytes(), uv.tobytes(), ind.tobytes(), *images]:
        pad = (-len(data)) % 4
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(data)})
        chunks.append(data + b"\0" * pad)
        offset += len(data) + pad
    n = len(pos)
    doc = {
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": 3,
                                    "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0},
                                                "metallicRoughnessTexture": {"index": 1}},
                       "normalTexture": {"index": 2}, "occlusionTexture": {"index": 3},
                       "emissiveTexture": {"index": 4}, "emissiveFactor": [1, 1, 1]}],
        "textures": [{"source": i, "sampler": 0} for i in range(5)],
        "samplers": [{"magFilter": 9729, "minFilter": 9987}],
        "images": [{"bufferView": 4 + i, "mimeType": "image/jpeg"} for i in range(5)],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": n, "type": "VEC3",
             "min": pos.min(0).tolist(), "max": pos.max(0).tolist()},
            {"bufferView": 1, "componentType": 5126, "count": n, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": n, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5125, "count": len(ind), "type": "SCALAR"}],
        "bufferViews": views, "buffers": [{"byteLength": offset}],
    }
    js = json.dumps(doc).encode()
    js += b" " * ((-len(js)) % 4)
    binary = b"".join(chunks)
    total = 12 + 8 + len(js) + 8 + len(binary)
    path.write_bytes(struct.pack("<III", 0x46546C67, 2, total) + struct.pack("<II", len(js), 0x4E4F534A) + js
                     + struct.pack("<II", len(binary), 0x004E4942) + binary)
    return len(ind) // 3


def main() -> None:
    repeat = int(sys.argv[sys.argv.index("--repeat") + 1]) if "--repeat" in sys.argv else 5
    ggl = Path(sys.executable).parent / "ggl"
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        tris = write_model(tmp / "model.glb")
        (tmp / "f3d_render.py").write_text(F3D_SCRIPT.format(w=W, h=H))
        cache = tmp / "ggl-cache"
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        envs = {"ggl": {**env, "XDG_CACHE_HOME": str(cache)}, "f3d": env}
        cmds = {
            "ggl": [str(ggl), "render", str(tmp / "model.glb"), "--size", f"{W}x{H}", "-o", str(tmp / "ggl.png")],
            "f3d": [str(venv_python("f3d")), str(tmp / "f3d_render.py"), str(tmp / "model.glb"), str(tmp / "f3d.png")],
        }

        def run(name: str, cold: bool) -> float:
            if cold and name == "ggl":
                shutil.rmtree(cache, ignore_errors=True)
            return timed_process(name, cmds[name], envs[name], tmp)

        results = warm_and_cold(list(cmds), run, repeat)
        keep_images(cmds, tmp)
        print(f"GLB of {tris} triangles with five 2048x2048 JPEG maps, {W}x{H}, whole process to a PNG, "
              f"median of {repeat} alternated runs:")
        for cond, med in results.items():
            print(f"  {cond} ggl cache: ggl {med['ggl']:.3f} s, f3d {med['f3d']:.3f} s, "
                  f"f3d/ggl {med['f3d'] / med['ggl']:.2f}")


if __name__ == "__main__":
    main()
