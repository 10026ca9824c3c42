"""GPU resources by kind behind one facade: programs, meshes and textures, each a
reference-counted cache keyed by what defines it (program key, mesh key, texture key).

The three caches share one :class:`~ggl_cli.gpu.refcache.IdleLru` (and its budget) with the
render-target pool: what no frame uses stays resident until the idle bytes exceed the budget.
Bytes are estimates: a mesh's vertex + index buffer sizes, a texture's RGBA8 pixels with its
mipmap chain, a program :data:`PROGRAM_BYTES`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import RenderFailure
from ..renderlist import BrdfLutRef, EnvironmentRef, ProgramKey, SkyboxRef, TextureRef
from . import passdata, shader_source
from .refcache import IdleLru, RefCache

if TYPE_CHECKING:
    import moderngl

GL_SRGB8_ALPHA8 = 0x8C43
GL_RGBA8 = 0x8058
#: A linked program's share of the budget: small, so programs are evicted last in practice.
PROGRAM_BYTES = 64 * 1024


def texture_bytes(width: int, height: int, mipmaps: bool, components: int = 4) -> int:
    """RGBA8 pixels of a texture, with every mipmap level down to 1x1 when it has them."""
    total = 0
    w, h = max(1, width), max(1, height)
    while True:
        total += w * h * components
        if not mipmaps or (w == 1 and h == 1):
            return total
        w, h = max(1, w // 2), max(1, h // 2)


def file_family(key: str) -> tuple[str, str] | None:
    """``path@version`` -> (path, version): an edited file's older GPU copies are dropped."""
    if key.startswith("builtin:") or "@" not in key:
        return None
    path, version = key.rsplit("@", 1)
    return path, version


def _mesh_family(key) -> tuple[str, str] | None:
    return file_family(key) if isinstance(key, str) and key.startswith("file:") else None


def _texture_family(ref) -> tuple[str, str] | None:
    if isinstance(ref, (SkyboxRef, EnvironmentRef)):     # its files together: editing any one is a new version
        fams = [file_family(k) for k in ref.keys]
        if any(f is None for f in fams):
            return None
        kind = "skybox" if isinstance(ref, SkyboxRef) else f"environment:{ref.part}"
        return (f"{kind}:{ref.form}:" + "|".join(f[0] for f in fams if f),
                "|".join(f[1] for f in fams if f))
    return file_family(ref.key) if isinstance(ref, TextureRef) else None


@dataclass
class GpuMesh:
    vbo: moderngl.Buffer | None      # None once released
    ibo: moderngl.Buffer | None
    has_colors: bool
    triangles: int
    components: int          # floats per vertex in ``vbo`` (position, normal, uv[, colour]...)
    mode: str = "triangles"  # MeshData.mode: what ``triangles`` counts (elements of 3, 2 or 1 indices)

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
    def __init__(self, ctx, lru: IdleLru | None = None):
        self.ctx = ctx
        self.cache: RefCache = RefCache("programs", free=lambda p: p.release(),
                                        size=lambda key, p: PROGRAM_BYTES, lru=lru if lru is not None else IdleLru())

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


def _mesh_bytes(key, mesh: GpuMesh) -> int:
    return sum(buf.size for buf in (mesh.vbo, mesh.ibo) if buf is not None)


class MeshManager:
    def __init__(self, ctx, lru: IdleLru | None = None):
        self.ctx = ctx
        self.cache: RefCache = RefCache("meshes", free=lambda m: m.release(), size=_mesh_bytes,
                                        lru=lru if lru is not None else IdleLru(), family=_mesh_family)

    def acquire(self, key: str, data_fn):
        def create() -> GpuMesh:
            data = data_fn()
            interleaved = data.vertex_array()          # the GPU layout; no copy for a cached mesh
            vbo = self.ctx.buffer(interleaved)
            ibo = self.ctx.buffer(np.ascontiguousarray(data.indices, np.uint32))
            return GpuMesh(vbo, ibo, data.colors is not None, data.triangle_count, int(interleaved.shape[1]),
                           data.mode)
        return self.cache.acquire(key, create)

    def release(self, key: str) -> None:
        self.cache.release(key)


def _texture_bytes(ref, tex) -> int:          # ref: TextureRef, SkyboxRef, EnvironmentRef or BrdfLutRef
    if isinstance(ref, EnvironmentRef):       # RGBA16F cubes (the specular one mipmapped)
        w, h = tex.size
        return texture_bytes(w, h, ref.part == "specular", components=8) * 6
    if isinstance(ref, BrdfLutRef):           # RG32F
        return texture_bytes(tex.size[0], tex.size[1], False, components=8)
    if isinstance(ref, SkyboxRef):            # mipmapped; a cube has six faces
        w, h = tex.size
        return texture_bytes(w, h, True) * (1 if ref.form == "equirect" else 6)
    return texture_bytes(tex.width, tex.height, ref.mipmaps)


#: GL filter enums by TextureRef filter name
_GL_FILTERS = {"nearest": 0x2600, "linear": 0x2601, "nearest_mipmap_nearest": 0x2700,
               "linear_mipmap_nearest": 0x2701, "nearest_mipmap_linear": 0x2702, "linear_mipmap_linear": 0x2703}
_GL_TEXTURE_2D, _GL_WRAP = 0x0DE1, {"s": 0x2802, "t": 0x2803}
_GL_MIRRORED_REPEAT = 0x8370
_tex_parameteri: Any = None


def _mirror(tex, wrap: tuple[str, str]) -> None:
    """GL_MIRRORED_REPEAT on the axes that ask for it: moderngl has no setting for it, so the
    GL function is called directly (found through EGL or GLX); where neither can be found the
    texture keeps GL_REPEAT."""
    global _tex_parameteri
    if _tex_parameteri is None:
        import ctypes
        fn = None
        for lib, getter in (("libEGL.so.1", "eglGetProcAddress"), ("libGL.so.1", "glXGetProcAddressARB")):
            try:
                get = getattr(ctypes.CDLL(lib), getter)
            except (OSError, AttributeError):
                continue
            get.restype = ctypes.c_void_p
            get.argtypes = [ctypes.c_char_p]
            addr = get(b"glTexParameteri")
            if addr:
                fn = ctypes.CFUNCTYPE(None, ctypes.c_uint, ctypes.c_uint, ctypes.c_int)(addr)
                break
        _tex_parameteri = fn or False
    if not _tex_parameteri:
        return
    tex.use(0)
    for axis, mode in zip("st", wrap):
        if mode == "mirror":
            _tex_parameteri(_GL_TEXTURE_2D, _GL_WRAP[axis], _GL_MIRRORED_REPEAT)


class TextureManager:
    def __init__(self, ctx, anisotropy: float = 16.0, lru: IdleLru | None = None):
        self.ctx = ctx
        self.anisotropy = anisotropy
        self.cache: RefCache = RefCache("textures", free=lambda t: t.release(), size=_texture_bytes,
                                        lru=lru if lru is not None else IdleLru(), family=_texture_family)

    def acquire(self, ref: TextureRef, image_fn, levels_fn=None):
        """The texture of an image file; ``levels_fn()`` (when given) supplies its level 0, rows
        bottom-up, and mipmap chain (from the disk cache), else ``image_fn()`` decodes it."""
        def create():
            import moderngl

            from .mipmaps import upload_mipmaps
            levels = None
            if levels_fn is not None:
                pixels, levels = levels_fn()
            else:
                pixels = np.ascontiguousarray(image_fn().pixels[::-1])   # row 0 = bottom for GL
            height, width = pixels.shape[:2]
            fmt = GL_SRGB8_ALPHA8 if ref.srgb else GL_RGBA8
            tex = self.ctx.texture((width, height), 4, np.ascontiguousarray(pixels), internal_format=fmt)
            if ref.mipmaps:
                if not upload_mipmaps(tex, pixels, fmt, ref.srgb, levels or None):
                    tex.build_mipmaps()
                tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
                if self.anisotropy > 1.0 and ref.min_filter is None:
                    tex.anisotropy = self.anisotropy
            else:
                tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
            if ref.min_filter is not None or ref.mag_filter is not None:
                low = ref.min_filter or ("linear_mipmap_linear" if ref.mipmaps else "linear")
                if not ref.mipmaps and "mipmap" in low:
                    low = "linear"
                tex.filter = (_GL_FILTERS[low], _GL_FILTERS[ref.mag_filter or "linear"])
            if ref.wrap is None:
                tex.repeat_x = tex.repeat_y = not ref.clamp
            else:
                tex.repeat_x, tex.repeat_y = (w != "clamp" for w in ref.wrap)
                if "mirror" in ref.wrap:
                    _mirror(tex, ref.wrap)
            return tex
        return self.cache.acquire(ref, create)

    def acquire_skybox(self, ref: SkyboxRef, data_fn):
        """The texture of a skybox (``data_fn()``: its :class:`~ggl_cli.gpu.skybox_textures.SkyLevels`),
        in the same cache as the image textures: one per set of files and versions, shared
        by every scene that uses it."""
        def create():
            from .skybox_textures import create_from_levels
            return create_from_levels(self.ctx, data_fn())
        return self.cache.acquire(ref, create)

    def acquire_made(self, ref: EnvironmentRef | BrdfLutRef, create):
        """A texture ``create()`` makes (prefiltered environments, the BRDF LUT), in the same cache."""
        return self.cache.acquire(ref, create)

    def release(self, ref: TextureRef | SkyboxRef | EnvironmentRef | BrdfLutRef) -> None:
        self.cache.release(ref)


class ResourceManager:
    """The facade: one manager per resource kind (the thesis's chapter-5 split), sharing ``lru``
    (default: its own, budget 0: free what no frame uses at once)."""

    def __init__(self, ctx, anisotropy: float = 16.0, lru: IdleLru | None = None):
        self.lru = lru if lru is not None else IdleLru()
        self.programs = ProgramManager(ctx, self.lru)
        self.meshes = MeshManager(ctx, self.lru)
        self.textures = TextureManager(ctx, anisotropy, self.lru)

    def caches(self) -> dict[str, RefCache]:
        return {"programs": self.programs.cache, "meshes": self.meshes.cache, "textures": self.textures.cache}

    def live_count(self) -> int:
        return sum(len(c) for c in self.caches().values())

    def trim(self) -> int:
        """Free every idle program, mesh and texture; returns how many."""
        return sum(cache.trim() for cache in self.caches().values())

    def release(self) -> None:
        for cache in self.caches().values():
            cache.clear()
