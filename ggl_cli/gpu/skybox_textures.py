"""GPU textures of a skybox (``assets/skybox.py`` gives the CPU data): one sRGB cube map with
CPU-built mipmaps (linear-light box filter, ``gpu/mipmaps.py``), clamped edges and seamless
filtering across faces; or, for an equirect image, one sRGB 2D texture with mipmaps that
repeats in u (the atan2 wrap) and clamps in v (the poles).

Seamless cube filtering is set on the texture itself (``GL_ARB_seamless_cubemap_per_texture``,
which Mesa and AMD expose) so no other cube map changes; where that extension is missing the
context-wide ``GL_TEXTURE_CUBE_MAP_SEAMLESS`` (core since GL 3.2) is enabled instead. moderngl
has no call for either, nor for cube mip levels or wrap modes: they go through the GL entry
points that ``gpu/mipmaps.py`` loads.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass

import numpy as np

from ..assets.skybox import SkyboxData, gl_face
from ..errors import AssetError
from .mipmaps import GL_TEXTURE_2D, _gl, float_chain, mip_chain, rgba_half, upload_levels, upload_mipmaps

GL_SRGB8_ALPHA8 = 0x8C43
GL_TEXTURE_CUBE_MAP = 0x8513
GL_TEXTURE_CUBE_MAP_POSITIVE_X = 0x8515
GL_TEXTURE_CUBE_MAP_SEAMLESS = 0x884F
GL_TEXTURE_WRAP_S = 0x2802
GL_TEXTURE_WRAP_T = 0x2803
GL_TEXTURE_WRAP_R = 0x8072
GL_CLAMP_TO_EDGE = 0x812F
GL_TEXTURE_MAX_LEVEL = 0x813D
GL_TEXTURE0 = 0x84C0
GL_RGBA = 0x1908
GL_UNSIGNED_BYTE = 0x1401
GL_UNPACK_ALIGNMENT = 0x0CF5
PER_TEXTURE_SEAMLESS = ("GL_ARB_seamless_cubemap_per_texture", "GL_AMD_seamless_cubemap_per_texture")


def seamless_per_texture(ctx) -> bool:
    return any(ext in ctx.extensions for ext in PER_TEXTURE_SEAMLESS)


def set_cube_sampling(ctx, tex) -> None:
    """Clamped edges and seamless filtering on a cube texture (moderngl has no call for either)."""
    gl = _gl()
    per_texture = seamless_per_texture(ctx)
    if gl is not None:
        gl["glActiveTexture"](GL_TEXTURE0)
        gl["glBindTexture"](GL_TEXTURE_CUBE_MAP, tex.glo)
        for wrap in (GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R):
            gl["glTexParameteri"](GL_TEXTURE_CUBE_MAP, wrap, GL_CLAMP_TO_EDGE)
        if per_texture:
            gl["glTexParameteri"](GL_TEXTURE_CUBE_MAP, GL_TEXTURE_CUBE_MAP_SEAMLESS, 1)
        gl["glBindTexture"](GL_TEXTURE_CUBE_MAP, 0)
    if gl is None or not per_texture:
        ctx.enable_direct(GL_TEXTURE_CUBE_MAP_SEAMLESS)


def create_float_cube(ctx, faces: list[np.ndarray], levels: list[list[np.ndarray]] | None = None):
    """An RGBA16F cube texture from six GL-ordered float16 RGBA faces (+X -X +Y -Y +Z -Z, first
    row uploaded first) and their levels 1.. (box-filtered here when not given), trilinear,
    clamped, seamless. HDR skyboxes and the prefiltered environments (``gpu/environment.py``)."""
    import moderngl
    size = int(faces[0].shape[0])
    tex = ctx.texture_cube((size, size), 4, b"".join(np.ascontiguousarray(f, np.float16).tobytes() for f in faces),
                           dtype="f2")
    chains = levels if levels is not None else [float_chain(f) for f in faces]
    images = [(GL_TEXTURE_CUBE_MAP_POSITIVE_X + i, level, img)
              for i, chain in enumerate(chains) for level, img in enumerate(chain, start=1)]
    if not upload_levels(GL_TEXTURE_CUBE_MAP, tex.glo, images, len(chains[0]), GL_TEXTURE_CUBE_MAP):
        tex.build_mipmaps(0, len(chains[0]))
    set_cube_sampling(ctx, tex)
    tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR) if chains[0] else (moderngl.LINEAR, moderngl.LINEAR)
    return tex


@dataclass(frozen=True, eq=False)
class SkyLevels:
    """A skybox's texture as uploaded: every mip level, level 0 first. A cube form's levels are
    (6, s, s, 4) (GL faces +X -X +Y -Y +Z -Z, first row uploaded first), an equirect's (h, w, 4)
    (row 0 straight up); uint8 sRGB, or float16 linear radiance for HDR images. What the disk
    cache stores (``executor._sky_levels``), so a second process neither decodes nor filters."""

    levels: tuple[np.ndarray, ...]
    source: str = "skybox"

    @property
    def cube(self) -> bool:
        return self.levels[0].ndim == 4

    @property
    def hdr(self) -> bool:
        return self.levels[0].dtype == np.float16


def prepare(sky: SkyboxData) -> SkyLevels:
    """The levels of a decoded skybox: level 0 from the images, levels 1.. box-filtered on the
    CPU (in linear light; ``gpu/mipmaps.py``)."""
    source = sky.sources[0] if sky.sources else "skybox"
    if sky.form == "equirect":
        assert sky.equirect is not None
        top = rgba_half(sky.equirect) if sky.hdr else np.ascontiguousarray(sky.equirect)
        chain = float_chain(top) if sky.hdr else mip_chain(top, True)
        return SkyLevels((top, *chain), source)
    faces = [gl_face(i, rgba_half(f) if sky.hdr else f) for i, f in enumerate(sky.faces)]
    chains = [float_chain(f) if sky.hdr else mip_chain(f, True) for f in faces]
    levels = [np.stack(faces)] + [np.stack([c[k] for c in chains]) for k in range(len(chains[0]))]
    return SkyLevels(tuple(levels), source)


def create_from_levels(ctx, sky: SkyLevels):
    """The texture of a skybox's levels: a cube (trilinear, clamped, seamless) or an equirect."""
    if sky.cube:
        faces = list(sky.levels[0])
        chains = [[lvl[f] for lvl in sky.levels[1:]] for f in range(6)]
        if sky.hdr:
            return create_float_cube(ctx, faces, chains)
        return create_cube(ctx, faces, chains, sky.source)
    return create_equirect(ctx, sky)


def create_cube(ctx, faces: list[np.ndarray], chains: list[list[np.ndarray]], source: str = "skybox"):
    """The sRGB cube texture of a cube-form skybox: level 0 from the GL-ordered faces, levels 1..
    from ``chains``, trilinear filtering, edges clamped, seamless."""
    import moderngl
    size = int(faces[0].shape[0])
    limit = int(ctx.info.get("GL_MAX_CUBE_MAP_TEXTURE_SIZE", 0) or 0)
    if limit and size > limit:
        raise AssetError.at(source,
                            f"skybox faces are {size}x{size} pixels; this GL implementation's cube maps "
                            f"are at most {limit}x{limit}")
    data = b"".join(f.tobytes() for f in faces)
    tex = ctx.texture_cube((size, size), 4, data, internal_format=GL_SRGB8_ALPHA8)
    gl = _gl()
    if gl is None:                              # no GL entry points: the GPU builds the levels
        tex.build_mipmaps()
    else:
        gl["glActiveTexture"](GL_TEXTURE0)
        gl["glBindTexture"](GL_TEXTURE_CUBE_MAP, tex.glo)
        gl["glPixelStorei"](GL_UNPACK_ALIGNMENT, 1)
        for i, chain in enumerate(chains):
            for level, img in enumerate(chain, start=1):
                h, w = img.shape[:2]
                gl["glTexImage2D"](GL_TEXTURE_CUBE_MAP_POSITIVE_X + i, level, GL_SRGB8_ALPHA8, w, h, 0, GL_RGBA,
                                   GL_UNSIGNED_BYTE, img.ctypes.data_as(ctypes.c_void_p))
        gl["glTexParameteri"](GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MAX_LEVEL, len(chains[0]))
        gl["glBindTexture"](GL_TEXTURE_CUBE_MAP, 0)
    set_cube_sampling(ctx, tex)
    tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
    return tex


def create_equirect(ctx, sky: SkyLevels):
    """The 2D texture of an equirect skybox, row 0 (straight up) uploaded first, so the
    shader samples it at the contract's (u, v) as they are. Trilinear, not anisotropic: the
    shader's gradients already give the poles their true footprint, and llvmpipe's
    anisotropic path, given explicit gradients, samples far off at the atan2 wrap."""
    import moderngl
    top, chain = sky.levels[0], list(sky.levels[1:])
    h, w = top.shape[:2]
    if sky.hdr:                                 # linear radiance, RGBA16F
        tex = ctx.texture((w, h), 4, top.tobytes(), dtype="f2")
        if not upload_levels(GL_TEXTURE_2D, tex.glo, [(0, i, img) for i, img in enumerate(chain, start=1)],
                             len(chain)):
            tex.build_mipmaps()
    else:
        tex = ctx.texture((w, h), 4, top.tobytes(), internal_format=GL_SRGB8_ALPHA8)
        if not upload_mipmaps(tex, top, GL_SRGB8_ALPHA8, True, levels=chain):
            tex.build_mipmaps()
    tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
    tex.repeat_x = True                         # u wraps around at the back (+Z)
    tex.repeat_y = False                        # v stops at the poles
    return tex


def create(ctx, sky: SkyboxData):
    return create_from_levels(ctx, prepare(sky))
