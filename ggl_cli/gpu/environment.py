"""Prefiltered environments and the BRDF LUT on the GPU (CONTRACT.md "Physically based shading").

From an environment's images (any skybox form; 8-bit sRGB decoded to linear, or HDR radiance):

1. the **base cube**: the source resampled onto six faces of ``base`` texels (``shaders/environment``
   ``FACE``; an equirect is read at the contract's u/v), read back as float32;
2. the **specular cube**: ``SPECULAR_LEVELS`` mip levels from ``SPECULAR_SIZE`` texels down, level
   i GGX-prefiltered for roughness i / (levels - 1) by importance sampling the mipmapped base cube
   (filtered importance sampling, weights N.L: the Khronos glTF Sample Viewer's ``ibl_filtering``);
3. the **irradiance cube** (``IRRADIANCE_SIZE`` texels): E(N), the cosine-weighted mean radiance
   about N, summed in numpy over every texel of the base cube box-filtered to ``IRRADIANCE_SOURCE``
   texels, each weighted by its solid angle. The weights are normalised by their sum, so a
   constant environment gives back exactly its value (the white furnace), and so does the GGX
   prefilter (weights N.L over their sum).

Results are float16 RGBA arrays (:class:`PrefilteredEnvironment`), cached by the executor in
memory, as cube textures on the GPU (the texture cache, across scenes) and on disk
(``assets/envcache.py``). The BRDF LUT (``LUT`` mode: (A, B) so that the split-sum's specular is
``F0 * A + B``) is made once per context, and cached on disk too. Deterministic: fixed sample
sequences (Hammersley), no clock, no randomness.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..assets import skybox as sky_assets
from ..assets.skybox import gl_face
from ..compile.environment import (  # what the cached data is: its sizes, samples, version
    BASE_MAX,
    IRRADIANCE_SIZE,
    IRRADIANCE_SOURCE,
    LUT_SAMPLES,
    LUT_SIZE,
    SPECULAR_LEVELS,
    SPECULAR_SAMPLES,
    SPECULAR_SIZE,
)
from ..renderlist import ProgramKey, RenderState
from .mipmaps import _TO_LINEAR, float_chain, rgba_half

FULLSCREEN = RenderState(depth_test=False, depth_write=False, cull="none")


@dataclass(frozen=True, eq=False)
class PrefilteredEnvironment:
    """``specular``: per mip level, (6, s, s, 4) float16 (GL faces +X -X +Y -Y +Z -Z, first row
    uploaded first); ``irradiance``: (6, r, r, 4) float16."""

    specular: tuple[np.ndarray, ...]
    irradiance: np.ndarray

    @property
    def nbytes(self) -> int:
        return int(sum(a.nbytes for a in self.specular) + self.irradiance.nbytes)


def source_radiance(library, form: str, keys) -> tuple[str, list[np.ndarray]]:
    """("equirect", [(H, 2H, 3) float32]) or ("cube", six GL-ordered (S, S, 3) float32 faces):
    the environment's images in linear radiance (8-bit ones sRGB-decoded)."""
    data = sky_assets.load(library, form, keys)

    def linear(a: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(a[..., :3], np.float32) if a.dtype == np.float32 else _TO_LINEAR[a[..., :3]]
    if data.equirect is not None:
        return "equirect", [linear(data.equirect)]
    return "cube", [gl_face(i, linear(f)) for i, f in enumerate(data.faces)]


def _pow2_floor(n: float) -> int:
    return 1 << max(0, math.floor(math.log2(max(1.0, n))))


def base_size(kind: str, arrays: list[np.ndarray]) -> int:
    width = arrays[0].shape[1] / 4.0 if kind == "equirect" else arrays[0].shape[0]
    return max(8, min(BASE_MAX, _pow2_floor(width)))


class _Runner:
    """Full-screen draws into a float target of one size, read back as float32 (rows as uploaded)."""

    def __init__(self, ctx, program: Callable[[ProgramKey], Any], state):
        self.ctx = ctx
        self.program = program
        self.state = state            # the executor's StateApplier: the one place GL state is set
        self._targets: dict[int, tuple] = {}

    def draw(self, key: ProgramKey, size: tuple[int, int], uniforms: dict, textures: dict) -> np.ndarray:
        import moderngl
        ctx = self.ctx
        tgt = self._targets.get(size[0] * 100003 + size[1])
        if tgt is None:
            tex = ctx.texture(size, 4, dtype="f4")
            tgt = self._targets[size[0] * 100003 + size[1]] = (tex, ctx.framebuffer(color_attachments=[tex]))
        fbo = tgt[1]
        prog = self.program(key)
        for name, value in uniforms.items():
            if name in prog:
                prog[name].value = value
        for slot, (name, texture) in enumerate(textures.items()):
            texture.use(slot)
            if name in prog:
                prog[name].value = slot
        self.state.bind(fbo)
        ctx.viewport = (0, 0, *size)
        vao = ctx.vertex_array(prog, [])
        try:
            self.state.apply(FULLSCREEN)
            vao.render(moderngl.TRIANGLES, vertices=3)
        finally:
            vao.release()
        data = fbo.read(components=4, dtype="f4", alignment=1)
        return np.frombuffer(data, np.float32).reshape(size[1], size[0], 4).copy()

    def release(self) -> None:
        for tex, fbo in self._targets.values():
            fbo.release()
            tex.release()
        self._targets.clear()


def _key(mode: str, **extra: str) -> ProgramKey:
    return ProgramKey("environment", tuple(sorted({mode: "1", **extra}.items())))


def _source_texture(ctx, kind: str, arrays: list[np.ndarray], mipmaps: bool):
    """The source as a float texture, with mipmaps when it is larger than the base (they are read)."""
    import moderngl

    from .skybox_textures import create_float_cube
    if kind == "cube":
        faces = [rgba_half(f) for f in arrays]
        return create_float_cube(ctx, faces, None if mipmaps else [[] for _ in faces])
    from .mipmaps import GL_TEXTURE_2D, upload_levels
    half = rgba_half(arrays[0])
    h, w = half.shape[:2]
    tex = ctx.texture((w, h), 4, half.tobytes(), dtype="f2")
    tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
    if mipmaps:
        chain = float_chain(half)
        if not upload_levels(GL_TEXTURE_2D, tex.glo, [(0, i, img) for i, img in enumerate(chain, start=1)],
                             len(chain)):
            tex.build_mipmaps()
        tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
    tex.repeat_x = True
    tex.repeat_y = False
    return tex


def face_directions(n: int) -> np.ndarray:
    """(6, n, n, 3) unit directions of the texel centres of GL cube faces of n texels (rows as uploaded)."""
    c = (np.arange(n) + 0.5) / n * 2.0 - 1.0
    tc, sc = np.meshgrid(c, c, indexing="ij")
    one = np.ones_like(sc)
    faces = [(one, -tc, -sc), (-one, -tc, sc), (sc, one, tc), (sc, -one, -tc), (sc, -tc, one), (-sc, -tc, -one)]
    d = np.stack([np.stack(f, axis=-1) for f in faces])
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def texel_solid_angles(n: int) -> np.ndarray:
    """(n, n) the solid angle of each texel of a cube face of n texels (the same on every face)."""
    c = (np.arange(n) + 0.5) / n * 2.0 - 1.0
    tc, sc = np.meshgrid(c, c, indexing="ij")
    return (2.0 / n) ** 2 / (1.0 + sc * sc + tc * tc) ** 1.5


def irradiance(base: np.ndarray, size: int = IRRADIANCE_SIZE, source: int = IRRADIANCE_SOURCE) -> np.ndarray:
    """(6, size, size, 4) float16: E(N) of the base cube ((6, S, S, >=3) float32) at each texel
    direction, the cosine-weighted mean over the cube box-filtered to ``source`` texels."""
    s = base.shape[1]
    k = max(1, s // source)
    n = s // k
    small = base[:, :n * k, :n * k, :3].reshape(6, n, k, n, k, 3).mean(axis=(2, 4))
    dirs = face_directions(n).reshape(-1, 3)
    radiance = small.reshape(-1, 3).astype(np.float64)
    omega = np.tile(texel_solid_angles(n).reshape(-1), 6)
    out_dirs = face_directions(size).reshape(-1, 3)
    w = np.maximum(out_dirs @ dirs.T, 0.0) * omega
    e = (w @ radiance) / w.sum(axis=1, keepdims=True)
    out = np.ones((6 * size * size, 4), np.float16)
    out[:, :3] = e
    return out.reshape(6, size, size, 4)


def prefilter(ctx, program: Callable[[ProgramKey], Any], state, kind: str, arrays: list[np.ndarray]
              ) -> PrefilteredEnvironment:
    """The specular and irradiance cubes of an environment given as :func:`source_radiance`."""
    from .skybox_textures import create_float_cube
    runner = _Runner(ctx, program, state)
    src = base_tex = None
    try:
        size = base_size(kind, arrays)
        extent = arrays[0].shape[1] / 4.0 if kind == "equirect" else float(arrays[0].shape[0])
        lod = max(0.0, math.log2(extent / size))
        src = _source_texture(ctx, kind, arrays, mipmaps=lod > 0.0)
        face_key = _key("FACE", **({"SOURCE_EQUIRECT": "1"} if kind == "equirect" else {}))
        base = np.stack([runner.draw(face_key, (size, size), {"u_face": f, "u_source_lod": lod},
                                     {"u_source": src}) for f in range(6)])
        src.release()
        src = None
        base_tex = create_float_cube(ctx, [base[f].astype(np.float16) for f in range(6)])
        spec_size = min(SPECULAR_SIZE, size)
        levels = []
        for i in range(SPECULAR_LEVELS):
            n = max(1, spec_size >> i)
            roughness = i / (SPECULAR_LEVELS - 1)
            uniforms = {"u_roughness": roughness, "u_samples": SPECULAR_SAMPLES, "u_source_size": float(size),
                        "u_lod_floor": math.log2(size / n), "u_lod_max": math.log2(size)}
            faces = [runner.draw(_key("PREFILTER"), (n, n), {**uniforms, "u_face": f}, {"u_source": base_tex})
                     for f in range(6)]
            levels.append(np.stack(faces).astype(np.float16))
        return PrefilteredEnvironment(specular=tuple(levels), irradiance=irradiance(base))
    finally:
        if src is not None:
            src.release()
        if base_tex is not None:
            base_tex.release()
        runner.release()


def brdf_lut(ctx, program: Callable[[ProgramKey], Any], state, size: int = LUT_SIZE) -> np.ndarray:
    """(size, size, 2) float32: (A, B) at N.V = (i + 0.5) / size along a row and roughness =
    (j + 0.5) / size down the rows (row j first)."""
    runner = _Runner(ctx, program, state)
    try:
        out = runner.draw(_key("LUT"), (size, size), {"u_samples": LUT_SAMPLES}, {})
    finally:
        runner.release()
    return np.ascontiguousarray(out[..., :2])


def upload(ctx, env: PrefilteredEnvironment, part: str):
    """The cube texture of one part ("specular" with its levels, or "irradiance")."""
    import moderngl

    from .skybox_textures import create_float_cube
    if part == "irradiance":
        tex = create_float_cube(ctx, list(env.irradiance), levels=[[] for _ in range(6)])
        tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
        return tex
    top, rest = env.specular[0], env.specular[1:]
    return create_float_cube(ctx, list(top), levels=[[lvl[f] for lvl in rest] for f in range(6)])


def upload_lut(ctx, lut: np.ndarray):
    import moderngl
    tex = ctx.texture((lut.shape[1], lut.shape[0]), 2, np.ascontiguousarray(lut, np.float32).tobytes(), dtype="f4")
    tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
    tex.repeat_x = tex.repeat_y = False
    return tex
