"""Mipmap chains built on the CPU and uploaded level by level.

Box-filtered in linear light (sRGB decoded, averaged, encoded again), deterministic, and
without the GPU's mipmap blit (which llvmpipe JIT-compiles on first use in every process,
about 90 ms). moderngl has no call to allocate a level, so the few GL 1.1 entry points
needed (bind, pixel store, tex-image) come from the GL library through ctypes.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools

import numpy as np

GL_TEXTURE_2D = 0x0DE1
GL_RGBA = 0x1908
GL_UNSIGNED_BYTE = 0x1401
GL_UNPACK_ALIGNMENT = 0x0CF5
GL_TEXTURE_MAX_LEVEL = 0x813D
GL_TEXTURE0 = 0x84C0


@functools.lru_cache(maxsize=1)
def _gl():
    for name in ("libOpenGL.so.0", "libGL.so.1", ctypes.util.find_library("OpenGL"), ctypes.util.find_library("GL")):
        if not name:
            continue
        try:
            lib = ctypes.CDLL(name)
        except OSError:
            continue
        try:
            fns = {n: getattr(lib, n) for n in ("glBindTexture", "glTexImage2D", "glPixelStorei",
                                                "glTexParameteri", "glActiveTexture")}
        except AttributeError:
            continue
        fns["glBindTexture"].argtypes = [ctypes.c_uint, ctypes.c_uint]
        fns["glTexImage2D"].argtypes = [ctypes.c_uint, ctypes.c_int, ctypes.c_int, ctypes.c_int, ctypes.c_int,
                                        ctypes.c_int, ctypes.c_uint, ctypes.c_uint, ctypes.c_void_p]
        fns["glPixelStorei"].argtypes = [ctypes.c_uint, ctypes.c_int]
        fns["glTexParameteri"].argtypes = [ctypes.c_uint, ctypes.c_uint, ctypes.c_int]
        fns["glActiveTexture"].argtypes = [ctypes.c_uint]
        return fns
    return None


_TO_LINEAR = np.where(np.arange(256) / 255.0 <= 0.04045, np.arange(256) / 255.0 / 12.92,
                      ((np.arange(256) / 255.0 + 0.055) / 1.055) ** 2.4).astype(np.float32)


def _encode_srgb(c: np.ndarray) -> np.ndarray:
    c = np.clip(c, 0.0, 1.0)
    s = np.where(c <= 0.0031308, c * 12.92, 1.055 * np.power(c, 1 / 2.4) - 0.055)
    return np.round(s * 255.0).astype(np.uint8)


def _halve(a: np.ndarray, axis: int) -> np.ndarray:
    """Halve ``a`` along ``axis`` to floor(n / 2) (GL's level size): pairs are averaged, and for
    an odd length the last output averages the last three inputs."""
    n = a.shape[axis]
    if n == 1:
        return a
    a = np.moveaxis(a, axis, 0)
    m = n // 2
    # (even + odd) * 0.5: what .mean(axis=1) of the pairs computes (a sum, then a division by
    # 2, exact), bit for bit, without its reduction machinery (about 3x faster)
    out = (a[0: 2 * m: 2] + a[1: 2 * m: 2]) * np.float32(0.5)
    if n % 2:
        out[-1] = (a[2 * m - 2] + a[2 * m - 1] + a[2 * m]) / 3.0
    return np.moveaxis(out, 0, axis)


def mip_chain(pixels: np.ndarray, srgb: bool) -> list[np.ndarray]:
    """Levels 1.. of an RGBA8 image (rows as uploaded), each floor(size / 2) (a box filter).
    RGB is averaged in linear light when ``srgb``."""
    levels = []
    if srgb:
        cur = np.concatenate([_TO_LINEAR[pixels[..., :3]], pixels[..., 3:].astype(np.float32) / 255.0], axis=-1)
    else:
        cur = pixels.astype(np.float32) / 255.0
    h, w = cur.shape[:2]
    while h > 1 or w > 1:
        cur = _halve(_halve(cur, 0), 1)
        h, w = cur.shape[:2]
        if srgb:
            rgb = _encode_srgb(cur[..., :3])
            alpha = np.round(np.clip(cur[..., 3:], 0, 1) * 255.0).astype(np.uint8)
            levels.append(np.ascontiguousarray(np.concatenate([rgb, alpha], axis=-1)))
        else:
            levels.append(np.round(np.clip(cur, 0, 1) * 255.0).astype(np.uint8))
    return levels


def upload_mipmaps(texture, pixels: np.ndarray, internal_format: int, srgb: bool,
                   levels: list[np.ndarray] | None = None) -> bool:
    """Allocate and fill levels 1.. of ``texture`` (level 0 already holds ``pixels``; ``levels``:
    its :func:`mip_chain` when already made). Returns False when the GL entry points are
    unavailable (the caller then uses the GPU)."""
    gl = _gl()
    if gl is None:
        return False
    if levels is None:
        levels = mip_chain(pixels, srgb)
    gl["glActiveTexture"](GL_TEXTURE0)
    gl["glBindTexture"](GL_TEXTURE_2D, texture.glo)
    gl["glPixelStorei"](GL_UNPACK_ALIGNMENT, 1)
    for i, img in enumerate(levels, start=1):
        h, w = img.shape[:2]
        gl["glTexImage2D"](GL_TEXTURE_2D, i, internal_format, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE,
                           img.ctypes.data_as(ctypes.c_void_p))
    gl["glTexParameteri"](GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, len(levels))
    gl["glBindTexture"](GL_TEXTURE_2D, 0)
    return True


GL_RGBA16F = 0x881A
GL_HALF_FLOAT = 0x140B


def rgba_half(pixels: np.ndarray) -> np.ndarray:
    """(H, W, 3 or 4) float linear radiance -> (H, W, 4) float16, alpha 1."""
    rgb = np.asarray(pixels, np.float32)[..., :3]
    out = np.ones((*rgb.shape[:2], 4), np.float16)
    out[..., :3] = rgb
    return out


def float_chain(pixels: np.ndarray) -> list[np.ndarray]:
    """Levels 1.. of a float16 RGBA image (rows as uploaded), box-filtered like :func:`mip_chain`
    (averaged in float32, stored as float16)."""
    levels = []
    cur = pixels.astype(np.float32)
    while cur.shape[0] > 1 or cur.shape[1] > 1:
        cur = _halve(_halve(cur, 0), 1)
        levels.append(np.ascontiguousarray(cur.astype(np.float16)))
    return levels


def upload_levels(target: int, texture_glo: int, images: list[tuple[int, int, np.ndarray]], max_level: int,
                  bind_target: int = GL_TEXTURE_2D) -> bool:
    """Upload float16 RGBA ``images`` as (GL face/2D target, level, pixels) into the texture
    ``texture_glo`` bound at ``bind_target``, and set its max level. False without GL entry points."""
    gl = _gl()
    if gl is None:
        return False
    gl["glActiveTexture"](GL_TEXTURE0)
    gl["glBindTexture"](bind_target, texture_glo)
    gl["glPixelStorei"](GL_UNPACK_ALIGNMENT, 1)
    for face_target, level, img in images:
        img = np.ascontiguousarray(img, np.float16)
        h, w = img.shape[:2]
        gl["glTexImage2D"](face_target if face_target else target, level, GL_RGBA16F, w, h, 0, GL_RGBA,
                           GL_HALF_FLOAT, img.ctypes.data_as(ctypes.c_void_p))
    gl["glTexParameteri"](bind_target, GL_TEXTURE_MAX_LEVEL, max_level)
    gl["glBindTexture"](bind_target, 0)
    return True
