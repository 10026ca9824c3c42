"""The scene's ``environment`` (CONTRACT.md "Physically based shading"): light from all around.

Resolved once per view into :class:`~ggl_cli.compile.materials.EnvironmentParams`: the
prefiltered cubes surface draws sample (:class:`~ggl_cli.renderlist.EnvironmentRef`, made on
the GPU by ``gpu/environment.py`` from the images under their keys, cached in memory, on the GPU
and on disk), the intensity, and the rotation from world directions into the image's frame.
``source: skybox`` uses the scene's sky in any form (and its ``rotation``); a path is an
equirectangular image (``.hdr`` / ``.exr`` linear radiance, ``.png`` / ``.jpg`` sRGB) turned by
``environment.rotation``. The images are decoded and their layout checked here, so a bad file
fails compiling (``ggl check`` included) before anything touches the GPU.

``background: true`` with an image source (and no skybox) draws the image as the sky, times the
intensity (``skybox.py`` asks :func:`background`).
"""

from __future__ import annotations

import numpy as np

from ..assets import skybox as sky_assets
from ..assets.envcache import EnvironmentDiskCache, content_key
from ..errors import AssetError, Diagnostic, SceneError
from ..renderlist import EnvironmentRef, SkyboxRef
from . import transforms as tf
from .builder import FrameBuilder
from .materials import EnvironmentParams

#: What a prefiltered environment is (``gpu/environment.py`` makes it; every value is part of
#: its disk-cache key). Mip levels of the specular cube: level i is GGX-prefiltered for
#: roughness i / (levels - 1) (the shader picks lod = roughness * (levels - 1)).
SPECULAR_LEVELS = 6
BASE_MAX = 512                # face size of the base radiance cube, at most
SPECULAR_SIZE = 256           # level 0 of the specular cube, at most
SPECULAR_SAMPLES = 128        # GGX importance samples per texel
IRRADIANCE_SIZE = 32
IRRADIANCE_SOURCE = 16        # the base cube box-filtered to this for the irradiance sums
LUT_SIZE = 128
LUT_SAMPLES = 4096
PREFILTER_VERSION = 1         # bump when the shaders' maths changes
SKY_VERSION = 1               # the skybox textures' levels (gpu/skybox_textures.py)


def environment_key(form: str, keys: tuple[str, ...]) -> str:
    """The disk-cache key of an environment prefiltered from the images under ``keys`` (their
    path, mtime and size) in skybox ``form``."""
    params = (BASE_MAX, SPECULAR_SIZE, SPECULAR_SAMPLES, SPECULAR_LEVELS, IRRADIANCE_SIZE, IRRADIANCE_SOURCE)
    return content_key("environment", PREFILTER_VERSION, (form, ":".join(map(str, params)), *keys))


def lut_key(size: int) -> str:
    return content_key("brdf-lut", PREFILTER_VERSION, (str(size), str(LUT_SAMPLES)))


def sky_key(form: str, keys: tuple[str, ...]) -> str:
    """The disk-cache key of a skybox's texture levels."""
    return content_key("skybox", SKY_VERSION, (form, *keys))


def cached(library, key: str) -> bool:
    """Whether the disk cache holds ``key``: its images were decoded and checked when it was
    made, so compiling need not decode them again (``ggl check`` still does)."""
    if not library.use_disk_cache:
        return False
    root = library.disk_cache.root if library.disk_cache is not None else None
    return EnvironmentDiskCache(root).path(key).is_file()


def _source(b: FrameBuilder) -> tuple[str, tuple[str, ...], float] | None:
    """(form, image keys, rotation in degrees) of the environment, or None without one."""
    env = b.parsed.scene.environment
    if env is None:
        return None
    if env.from_skybox:
        sky = b.instant.skybox
        assert sky is not None                      # validation: source skybox needs a skybox
        paths = sky_assets.source_paths(sky, b.parsed.resolve)
        return sky.form, tuple(b.library.image_key(p) for p in paths), float(sky.rotation)
    key = b.library.image_key(b.parsed.resolve(env.source))
    return "equirect", (key,), float(env.rotation)


def at_source(b: FrameBuilder, check) -> None:
    """Run ``check()``; an asset error in the environment image is reported at ``environment.source``
    (file:line of the scene), the image's own message after it."""
    try:
        check()
    except AssetError as exc:
        parsed = b.parsed
        line, col = parsed.marks.find(("environment", "source"))
        raise SceneError(Diagnostic(str(parsed.path), line, col, "environment.source",
                                    exc.diagnostics[0].format())) from None


def rotation_to_image(degrees: float) -> bytes:
    """mat3 (column-major float32 bytes) turning a world direction into the image's frame: the
    inverse of the image's rotation about +Y (as the sky shader's ``u_sky_inverse`` does)."""
    r = tf.rotation_xyz((0.0, degrees, 0.0))[:3, :3].T
    return np.ascontiguousarray(r.T, np.float32).tobytes()


def params(b: FrameBuilder) -> EnvironmentParams | None:
    """The environment as surface draws sample it; decodes and checks its images."""
    src = _source(b)
    if src is None:
        return None
    form, keys, rotation = src
    env = b.parsed.scene.environment
    assert env is not None
    if cached(b.library, environment_key(form, keys)):
        pass                                               # checked when it was prefiltered
    elif env.from_skybox:
        sky_assets.validate(b.library, form, keys)         # the sky's own errors, as the skybox reports them
    else:
        at_source(b, lambda: sky_assets.validate(b.library, form, keys))
    return EnvironmentParams(specular=EnvironmentRef(form, keys, "specular"),
                             irradiance=EnvironmentRef(form, keys, "irradiance"),
                             intensity=float(env.intensity), rotation=rotation_to_image(rotation),
                             levels=SPECULAR_LEVELS)


def background(b: FrameBuilder) -> tuple[SkyboxRef, float, float] | None:
    """(sky texture, rotation, intensity) when the environment image is drawn as the sky."""
    env = b.parsed.scene.environment
    if env is None or not env.background or env.from_skybox or b.instant.skybox is not None:
        return None
    key = b.library.image_key(b.parsed.resolve(env.source))
    return SkyboxRef("equirect", (key,)), float(env.rotation), float(env.intensity)
