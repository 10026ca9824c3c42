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
from ..errors import AssetError, Diagnostic, SceneError
from ..renderlist import EnvironmentRef, SkyboxRef
from . import transforms as tf
from .builder import FrameBuilder
from .materials import EnvironmentParams

#: Mip levels of the prefiltered specular cube: level i is GGX-prefiltered for roughness
#: i / (levels - 1) (``gpu/environment.py`` makes them; the shader picks lod = roughness * (levels - 1)).
SPECULAR_LEVELS = 6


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
    if env.from_skybox:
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
