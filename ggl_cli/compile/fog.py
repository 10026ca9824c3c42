"""Fog (CONTRACT.md, "Fog"): the scene's ``fog`` as the pass's :class:`FogParams`, which the
surface, sky and particle shaders apply per fragment (``shaders/include/fog.glsl``), and the
background colour fogged as if at distance ``far`` when ``sky: true``."""

from __future__ import annotations

import math

from ..renderlist import FogParams, Vec3
from ..schema import models as m


def fog_params(fog: m.Fog | None) -> FogParams | None:
    if fog is None:
        return None
    return FogParams(mode=fog.mode, color=fog.color, start=fog.start, end=fog.end, density=fog.density,
                     mul=fog.mul, power=fog.power, min=fog.min, max=fog.max)


def visibility(fog: FogParams, d: float) -> float:
    """The contract's visibility ``f`` at distance ``d`` (what ``fog_visibility`` computes on the GPU)."""
    if fog.mode == "linear":
        return min(1.0, max(0.0, (fog.end - d) / (fog.end - fog.start)))
    if fog.mode == "exp":
        return math.exp(-fog.density * d)
    if fog.mode == "exp2":
        return math.exp(-((fog.density * d) ** 2))
    return 1.0 - min(fog.max, max(fog.min, max(d * fog.mul, 0.0) ** (2.0 * fog.power)))


def fogged(fog: FogParams, color: Vec3, d: float) -> Vec3:
    f = visibility(fog, d)
    return (f * color[0] + (1 - f) * fog.color[0], f * color[1] + (1 - f) * fog.color[1],
            f * color[2] + (1 - f) * fog.color[2])


def background(inst) -> Vec3:
    """The clear colour of the main pass: ``output.background``, fogged at ``camera.far`` with ``sky: true``."""
    bg = tuple(inst.output.background)
    params = fog_params(inst.fog)
    if params is None or not inst.fog.sky:
        return bg
    return fogged(params, bg, inst.camera.far)
