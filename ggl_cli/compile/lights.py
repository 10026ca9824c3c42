"""Scene lights -> the pass's :class:`LightSet`: ambient lights summed, the others in world space
with colour * intensity, unit directions and the spot cones as cosines of the half angles."""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np

from ..renderlist import Light, LightSet


def light_set(lights: Iterable) -> LightSet:
    ambient = np.zeros(3)
    out: list[Light] = []
    for lt in lights:
        c = tuple(float(x) * lt.intensity for x in lt.color)
        if lt.type == "ambient":
            ambient += c
            continue
        kw: dict[str, Any] = {"kind": lt.type, "color": c, "ambient": tuple(lt.ambient)}
        if lt.type in ("directional", "spot"):
            d = np.asarray(lt.direction, np.float64)
            kw["direction"] = tuple(float(x) for x in d / np.linalg.norm(d))
        if lt.type in ("point", "spot"):
            kw["position"] = tuple(lt.position)
            a = lt.attenuation
            kw["attenuation"] = (a.constant, a.linear, a.quadratic)
        if lt.type == "spot":
            kw["cos_inner"] = math.cos(math.radians(lt.inner_cone) / 2.0)
            kw["cos_outer"] = math.cos(math.radians(lt.outer_cone) / 2.0)
            kw["exponent"] = lt.exponent
        out.append(Light(**kw))
    return LightSet(ambient=(float(ambient[0]), float(ambient[1]), float(ambient[2])), lights=tuple(out))
