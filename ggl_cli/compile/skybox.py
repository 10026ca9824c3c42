"""Producer: the skybox (CONTRACT.md, "Skybox"), one full-screen draw item in the main pass.

The item is drawn after the opaque surfaces and before the transparent ones, on the far
plane with depth test ``<=`` and no depth write, so it fills exactly the pixels nothing else
covers (``output.background`` then never shows). Its vertex shader turns each corner of the
screen into a direction with ``u_sky_inverse``: the inverse of projection x view rotation
(no translation: the sky is infinitely far) x the sky's rotation about +Y. An orthographic
camera has parallel rays, which would show one texel of the sky; it gets the sky a
perspective camera with its orientation and ``fov`` would see, as a backdrop. With
``fog.sky: true`` the sky is fogged as if at distance ``camera.far``.

The images are decoded and their layout checked here (through the asset library), so a bad
skybox fails compiling, ``ggl check`` included, before anything touches the GPU.
"""

from __future__ import annotations

import numpy as np

from ..assets import skybox as sky_assets
from ..renderlist import MAX_LIGHTS, ProgramKey, RenderState, SkyboxRef, TextureBinding, fullscreen_item
from . import transforms as tf
from .builder import FrameBuilder

#: Far plane, no depth write, both faces: what the sky item draws with.
SKY_STATE = RenderState(depth_test=True, depth_write=False, depth_func="<=", cull="none")


def sky_ref(b: FrameBuilder) -> SkyboxRef | None:
    sky = b.instant.skybox
    if sky is None:
        return None
    paths = sky_assets.source_paths(sky, b.parsed.resolve)
    return SkyboxRef(form=sky.form, keys=tuple(b.library.image_key(p) for p in paths))


def sky_program(equirect: bool, fog_sky: bool, scaled: bool = False) -> ProgramKey:
    defines = {"MAX_LIGHTS": str(MAX_LIGHTS)}
    if equirect:
        defines["EQUIRECT"] = "1"
    if fog_sky:
        defines["FOG_SKY"] = "1"
    if scaled:
        defines["SKY_SCALE"] = "1"
    return ProgramKey("skybox", tuple(sorted(defines.items())))


def sky_inverse(b: FrameBuilder, rotation: float) -> np.ndarray:
    """(4, 4) float64: clip-space position on the far plane -> direction in the sky's frame."""
    cam = b.instant.camera
    out = b.instant.output
    proj = tf.perspective(cam.fov, out.width / out.height, cam.near, cam.far)
    rot = np.eye(4)
    rot[:3, :3] = tf.look_at(cam.position, cam.target, cam.up)[:3, :3]     # float64, as the view
    spin = tf.rotation_xyz((0.0, rotation, 0.0))
    return np.linalg.inv(proj @ rot @ spin)


def produce(b: FrameBuilder) -> None:
    ref = sky_ref(b)
    scale = 1.0
    if ref is None:                      # environment.background: the environment image as the sky
        if b.parsed.scene.environment is None:
            return
        from .environment import background
        shown = background(b)
        if shown is None:
            return
        ref, rotation, scale = shown
    else:
        assert b.instant.skybox is not None
        rotation = b.instant.skybox.rotation
    from .environment import cached, sky_key
    if not cached(b.library, sky_key(ref.form, ref.keys)):    # else checked when it was cached
        sky_assets.validate(b.library, ref.form, ref.keys)
    fog = b.instant.fog
    fog_sky = fog is not None and fog.sky
    uniforms: tuple = (("u_sky_inverse", sky_inverse(b, rotation).T.astype(np.float32).tobytes()),)
    if fog_sky:
        uniforms += (("u_far", float(b.instant.camera.far)),)
    if scale != 1.0:
        uniforms += (("u_sky_scale", scale),)
    b.items.append(fullscreen_item("skybox", sky_program(ref.form == "equirect", fog_sky, scale != 1.0),
                                   textures=(TextureBinding(0, "u_sky", ref),), uniforms=uniforms,
                                   state=SKY_STATE))
