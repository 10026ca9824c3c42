"""Creating the headless OpenGL context (EGL first), and what it can do."""

from __future__ import annotations

import ctypes.util
import os
from dataclasses import dataclass

from ..errors import GpuUnavailable

REQUIRED_GL = 330


@dataclass(frozen=True)
class GpuInfo:
    renderer: str
    version: str
    vendor: str
    max_samples: int
    max_texture_size: int
    max_anisotropy: float
    backend: str


def _missing_libraries(backend: str) -> list[str]:
    names = {"egl": ["EGL", "GL"], "x11": ["GL", "X11"]}.get(backend, [])
    return [f"lib{n}.so" for n in names if ctypes.util.find_library(n) is None]


def install_hint() -> str:
    return ("install Mesa's EGL and OpenGL libraries: "
            "apt-get install -y libegl1 libgl1 libgles2 libegl-mesa0 libgl1-mesa-dri")


def create_context(backend: str | None = None):
    """A standalone moderngl context. Raises :class:`GpuUnavailable` with the fix when none can be made."""
    import moderngl

    backend = backend or os.environ.get("GGL_GL_BACKEND", "egl")
    kwargs = {"require": REQUIRED_GL}
    if backend != "x11":
        kwargs["backend"] = backend
    try:
        ctx = moderngl.create_standalone_context(**kwargs)
    except Exception as exc:  # glcontext raises plain Exceptions with the loader's words
        missing = _missing_libraries(backend)
        what = f"missing {', '.join(missing)}" if missing else str(exc).strip().splitlines()[0]
        raise GpuUnavailable(f"no usable OpenGL {REQUIRED_GL // 100}.{REQUIRED_GL % 100 // 10} context "
                             f"through {backend.upper()} ({what}); {install_hint()}") from None
    return ctx


def gpu_info(ctx, backend: str = "egl") -> GpuInfo:
    info = ctx.info
    return GpuInfo(renderer=str(info.get("GL_RENDERER", "?")), version=str(info.get("GL_VERSION", "?")),
                   vendor=str(info.get("GL_VENDOR", "?")), max_samples=int(ctx.max_samples),
                   max_texture_size=int(info.get("GL_MAX_TEXTURE_SIZE", 0)),
                   max_anisotropy=float(getattr(ctx, "max_anisotropy", 0.0) or 0.0), backend=backend)
