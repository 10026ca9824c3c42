"""Creating the headless OpenGL context (EGL first), and what it can do."""

from __future__ import annotations

import ctypes.util
import os
from dataclasses import dataclass
from typing import Any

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


DEFAULT_MAX_TARGET_MB = 4096


def target_bytes(width: int, height: int, samples: int) -> int:
    """GPU memory of the render targets: RGBA32F colour + 32-bit depth per sample, RGBA8 output."""
    return width * height * (samples * (16 + 4) + 4)


def output_limit_problems(width: int, height: int, samples: int, info: GpuInfo) -> list[tuple[str, str]]:
    """What this GL implementation (and the render-target memory budget, ``GGL_MAX_TARGET_MB``)
    cannot do for an output of this size: ``(output key, message)`` pairs, empty when fine."""
    problems: list[tuple[str, str]] = []
    limit = info.max_texture_size
    for key, value in (("width", width), ("height", height)):
        if limit and value > limit:
            problems.append((key, f"{value} exceeds this GL implementation's limit of {limit} pixels "
                                  f"({info.renderer})"))
    if samples > max(1, info.max_samples):
        problems.append(("samples", f"{samples} exceeds this GL implementation's maximum of "
                                    f"{info.max_samples} samples ({info.renderer})"))
    budget_mb = int(os.environ.get("GGL_MAX_TARGET_MB", DEFAULT_MAX_TARGET_MB))
    need = target_bytes(width, height, samples)
    if not problems and need > budget_mb * 2 ** 20:
        problems.append(("width", f"{width}x{height} with {samples} samples needs {need / 2 ** 30:.1f} GiB "
                                  f"of render targets, over the {budget_mb / 1024:g} GiB budget: lower the "
                                  f"size or samples, or raise GGL_MAX_TARGET_MB"))
    return problems


def check_output_limits(parsed, info) -> None:
    """The limits of :func:`output_limit_problems` for a parsed scene's output, as scene errors
    at its ``output.*`` keys (``parsed``: a :class:`~ggl_cli.schema.validate.ParsedScene`)."""
    out = parsed.scene.output
    problems = output_limit_problems(out.width, out.height, out.samples, info)
    if problems:
        from ..errors import Diagnostic, SceneError
        diags = []
        for key, msg in problems:
            line, col = parsed.marks.find(("output", key))
            diags.append(Diagnostic(str(parsed.path), line, col, f"output.{key}", msg))
        raise SceneError(diags)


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
    kwargs: dict[str, Any] = {"require": REQUIRED_GL}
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
