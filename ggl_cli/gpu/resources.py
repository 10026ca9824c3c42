"""GPU resources by kind behind one facade: programs, meshes and textures, each a
reference-counted cache keyed by what defines it (program key, mesh key, texture key)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import RenderFailure
from ..renderlist import ProgramKey, TextureRef
from . import passdata, shader_source
from .refcache import RefCache

if TYPE_CHECKING:
    import moderngl

GL_SRGB8_ALPHA8 = 0x8C43
GL_RGBA8 = 0x8058


@dataclass
class GpuMesh:
    vbo: moderngl.Buffer | None      # None once released
    ibo: moderngl.Buffer | None
    has_colors: bool
    triangles: int
    components: int          # floats per vertex in ``vbo`` (position, normal, uv[, colour])

    def release(self) -> None:
        for buf in (self.vbo, self.ibo):
            if buf is not None:
                buf.release()
        self.vbo = self.ibo = None


def _program_error(key: ProgramKey, exc: Exception) -> RenderFailure:
    text = str(exc).strip().splitlines()
    detail = next((ln for ln in text if "error" in ln.lower()), text[0] if text else "compile error")
    return RenderFailure(f"shaders/{key.shader}.vert|frag {dict(key.defines)}: shader compile failed: {detail.strip()}")


class ProgramManager:
    def __init__(self, ctx):
        self.ctx = ctx
        self.cache: RefCache = RefCache("programs", free=lambda p: p.release())

    def acquire(self, key: ProgramKey):
        def create():
            try:
                program = self.ctx.program(vertex_shader=shader_source.source(f"{key.shader}.vert", key.defines),
                                           fragment_shader=shader_source.source(f"{key.shader}.frag", key.defines))
            except Exception as exc:
                if isinstance(exc, RenderFailure):
                    raise
                raise _program_error(key, exc) from None
            if passdata.BLOCK in program:           # the per-pass block: check its layout, bind it
                block = program[passdata.BLOCK]
                if block.size != passdata.SIZE:
                    program.release()
                    raise RenderFailure(f"shaders/{key.shader}.vert|frag: uniform block {passdata.BLOCK} is "
                                        f"{block.size} bytes, gpu/passdata.py packs {passdata.SIZE}")
                block.binding = passdata.BINDING
            return program
        return self.cache.acquire(key, create)

    def release(self, key: ProgramKey) -> None:
        self.cache.release(key)


class MeshManager:
    def __init__(self, ctx):
        self.ctx = ctx
        self.cache: RefCache = RefCache("meshes", free=lambda m: m.release())

    def acquire(self, key: str, data_fn):
        def create() -> GpuMesh:
            data = data_fn()
            cols = [data.positions, data.normals, data.uvs]
            if data.colors is not None:
                cols.append(data.colors)
            interleaved = np.ascontiguousarray(np.concatenate(cols, axis=1), dtype=np.float32)
            vbo = self.ctx.buffer(interleaved.tobytes())
            ibo = self.ctx.buffer(np.ascontiguousarray(data.indices, np.uint32).tobytes())
            return GpuMesh(vbo, ibo, data.colors is not None, data.triangle_count, int(interleaved.shape[1]))
        return self.cache.acquire(key, create)

    def release(self, key: str) -> None:
        self.cache.release(key)


class TextureManager:
    def __init__(self, ctx, anisotropy: float = 16.0):
        self.ctx = ctx
        self.anisotropy = anisotropy
        self.cache: RefCache = RefCache("textures", free=lambda t: t.release())

    def acquire(self, ref: TextureRef, image_fn):
        def create():
            import moderngl
            img = image_fn()
            from .mipmaps import upload_mipmaps
            pixels = np.ascontiguousarray(img.pixels[::-1])   # row 0 = bottom for GL
            fmt = GL_SRGB8_ALPHA8 if ref.srgb else GL_RGBA8
            tex = self.ctx.texture((img.width, img.height), 4, pixels.tobytes(), internal_format=fmt)
            if ref.mipmaps:
                if not upload_mipmaps(tex, pixels, fmt, ref.srgb):
                    tex.build_mipmaps()
                tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
                if self.anisotropy > 1.0:
                    tex.anisotropy = self.anisotropy
            else:
                tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
            tex.repeat_x = tex.repeat_y = not ref.clamp
            return tex
        return self.cache.acquire(ref, create)

    def release(self, ref: TextureRef) -> None:
        self.cache.release(ref)


class ResourceManager:
    """The facade: one manager per resource kind (the thesis's chapter-5 split)."""

    def __init__(self, ctx, anisotropy: float = 16.0):
        self.programs = ProgramManager(ctx)
        self.meshes = MeshManager(ctx)
        self.textures = TextureManager(ctx, anisotropy)

    def caches(self) -> dict[str, RefCache]:
        return {"programs": self.programs.cache, "meshes": self.meshes.cache, "textures": self.textures.cache}

    def live_count(self) -> int:
        return sum(len(c) for c in self.caches().values())

    def release(self) -> None:
        for cache in self.caches().values():
            cache.clear()
