"""What one OpenGL backend can do, measured in this process (``ggl doctor`` runs it in a
child process, because a broken driver can crash the process that loads it).

Creates a context the way ggl does (:func:`ggl_cli.gpu.context.create_context`), reads the
renderer, GL version and limits (max samples, max texture size, anisotropy), checks the
features ggl needs (GL 3.3 core, float render targets, multisample float targets) and
renders a tiny scene end to end through the real pipeline.
"""

from __future__ import annotations

import json
import sys
from typing import Any

_TEST_SCENE = """\
ggl: 1
output: {width: 32, height: 24, samples: SAMPLES, background: [0, 0, 0]}
camera: {position: [0, 0, 3], fov: 40}
lights:
  - {type: point, position: [1, 1, 2]}
materials:
  m: {diffuse: [0.8, 0.4, 0.2], specular: [1, 1, 1], shininess: 32}
objects:
  - {mesh: sphere, material: m}
"""


def _check(fn) -> dict[str, Any]:
    try:
        detail = fn()
        return {"ok": True, "detail": detail or ""}
    except Exception as exc:
        text = str(exc).strip()
        return {"ok": False, "detail": f"{type(exc).__name__}: {text.splitlines()[0] if text else ''}"}


def probe(backend: str) -> dict[str, Any]:
    """Everything doctor wants to know about one backend, in this process (may crash)."""
    import time

    import numpy as np

    from ..errors import GglError
    from ..gpu.context import REQUIRED_GL, create_context, gpu_info

    out: dict[str, Any] = {"backend": backend, "ok": False}
    try:
        ctx = create_context(backend)
    except GglError as exc:
        out["error"] = exc.format()
        return out
    except Exception as exc:
        out["error"] = f"{type(exc).__name__}: {exc}"
        return out
    try:
        info = gpu_info(ctx, backend)
        exts = set(ctx.extensions)
        out.update(renderer=info.renderer, version=info.version, vendor=info.vendor,
                   version_code=int(ctx.version_code), max_samples=info.max_samples,
                   max_texture_size=info.max_texture_size, max_anisotropy=info.max_anisotropy,
                   anisotropy_extension=bool(exts & {"GL_ARB_texture_filter_anisotropic",
                                                     "GL_EXT_texture_filter_anisotropic"}),
                   extension_count=len(exts))
        checks: dict[str, dict[str, Any]] = {}

        def core33():
            if ctx.version_code < REQUIRED_GL:
                raise RuntimeError(f"GL {ctx.version_code / 100:.1f} < 3.3")
            return f"GL {ctx.version_code // 100}.{ctx.version_code % 100 // 10}"

        def float_target():
            tex = ctx.texture((4, 4), 4, dtype="f4")
            fbo = ctx.framebuffer(color_attachments=[tex])
            try:
                fbo.use()
                fbo.clear(2.5, -1.0, 0.25, 1.0)
                px = np.frombuffer(fbo.read(components=4, dtype="f4"), np.float32)
                if not np.allclose(px[:4], [2.5, -1.0, 0.25, 1.0]):
                    raise RuntimeError(f"values are clamped: read {px[:4].tolist()}")
            finally:
                fbo.release()
                tex.release()
            return "RGBA32F keeps values outside 0..1"

        def msaa():
            n = min(4, int(ctx.max_samples))
            if n < 2:
                raise RuntimeError(f"max samples is {ctx.max_samples}")
            color = ctx.texture((4, 4), 4, samples=n, dtype="f4")   # what the executor draws into
            depth = ctx.depth_renderbuffer((4, 4), samples=n)
            fbo = ctx.framebuffer(color_attachments=[color], depth_attachment=depth)
            try:
                fbo.use()
                fbo.clear(0.5, 0.25, 0.125, 1.0)
            finally:
                for o in (fbo, depth, color):
                    o.release()
            return f"{n}x multisample float target"

        checks["gl33_core"] = _check(core33)
        checks["float_targets"] = _check(float_target)
        checks["msaa"] = _check(msaa)
        ctx.release()
        ctx = None

        def render():
            import tempfile
            from pathlib import Path

            from ..pipeline import Renderer
            samples = 4 if info.max_samples >= 4 else 1
            with tempfile.TemporaryDirectory(prefix="ggl-doctor-") as tmp:
                scene = Path(tmp) / "doctor.yaml"
                scene.write_text(_TEST_SCENE.replace("SAMPLES", str(samples)), encoding="utf-8")
                t0 = time.perf_counter()
                with Renderer(backend=backend, use_cache=False) as r:
                    px = r.render(scene).pixels
                ms = (time.perf_counter() - t0) * 1000
            if px.shape != (24, 32, 3) or int(px.max()) == 0 or int(px[0, 0].max()) != 0:
                raise RuntimeError("the test image is wrong (blank or not cleared)")
            return f"32x24, {samples} samples, {ms:.0f} ms"

        checks["render"] = _check(render)
        out["checks"] = checks
        out["ok"] = all(c["ok"] for c in checks.values())
    finally:
        if ctx is not None:
            ctx.release()
    return out


def probe_main(backend: str) -> None:
    """Entry of the child process: print the probe as one JSON line."""
    try:
        result = probe(backend)
    except Exception as exc:
        result = {"backend": backend, "ok": False, "error": f"{type(exc).__name__}: {exc}"}
    sys.stdout.write("GGL-DOCTOR " + json.dumps(result) + "\n")
    sys.stdout.flush()


