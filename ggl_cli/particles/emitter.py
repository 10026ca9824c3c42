"""A particle system's resolved emitter: every value plain and final (scene entry, else its
preset, else the plain emitter's default; ``presets.py``)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ..schema import models as m
from .presets import DEFAULTS, PRESETS

Vec3 = tuple[float, float, float]
#: ``Particles`` fields that are not emitter values.
SYSTEM_KEYS = ("name", "preset", "count", "seed", "position")


@dataclass(frozen=True)
class Emitter:
    name: str
    count: int
    seed: int
    position: Vec3
    rate: float                      # births per second
    lifetime: float
    speed: tuple[float, float]       # min, max
    spread: float                    # degrees, half-angle
    direction: Vec3                  # unit
    gravity: Vec3                    # acceleration
    shape: str                       # point | box | sphere | ring
    box: Vec3                        # box: edge lengths
    radius: float                    # sphere, ring: radius
    arms: int                        # ring: start points (0: anywhere on it)
    swirl: float                     # degrees per second about +Y through position
    jitter: float
    jitter_frequency: float
    size: float
    size_end: float
    color: Vec3
    color_end: Vec3
    opacity: float
    fade_in: float
    fade_out: float
    blend: str                       # additive | alpha
    texture: str | None              # the sprite's path as the scene writes it
    prewarm: float                   # seconds

    @property
    def period(self) -> float:
        """Seconds between two births in one slot: ``max(lifetime, count / rate)``."""
        return max(self.lifetime, self.count / self.rate)


def _vec(v: Any) -> Vec3:
    x, y, z = (float(c) for c in v)
    return (x, y, z)


def _shape(value: Any) -> tuple[str, Vec3, float, int]:
    if isinstance(value, m.BaseModel):
        value = value.model_dump()
    kind = value["type"]
    radius = value.get("radius", 1.0 if kind == "ring" else 0.5)
    return kind, _vec(value.get("size", (1.0, 1.0, 1.0))), float(radius), int(value.get("arms", 0))


def resolve(p: m.Particles, index: int) -> Emitter:
    """The emitter of the ``index``-th system of a scene."""
    values = dict(DEFAULTS)
    if p.preset is not None:
        values.update(PRESETS[p.preset])
    values.update({k: v for k, v in p if k not in SYSTEM_KEYS and v is not None})
    lifetime = float(values["lifetime"])
    rate = float(values["rate"]) if values["rate"] is not None else p.count / lifetime
    speed = values["speed"]
    lo, hi = (float(speed), float(speed)) if isinstance(speed, (int, float)) else (float(speed[0]), float(speed[1]))
    d = _vec(values["direction"])
    n = math.sqrt(sum(c * c for c in d))
    g = values["gravity"]
    gravity = (0.0, -float(g), 0.0) if isinstance(g, (int, float)) else _vec(g)
    shape, box, radius, arms = _shape(values["shape"])
    size = float(values["size"])
    color = _vec(values["color"])
    prewarm = values["prewarm"]
    if prewarm == "steady":
        prewarm = max(lifetime, p.count / rate)
    return Emitter(
        name=p.name or f"particles{index + 1}", count=p.count, seed=p.seed, position=_vec(p.position),
        rate=rate, lifetime=lifetime, speed=(lo, hi), spread=float(values["spread"]),
        direction=(d[0] / n, d[1] / n, d[2] / n), gravity=gravity, shape=shape, box=box, radius=radius, arms=arms,
        swirl=float(values["swirl"]), jitter=float(values["jitter"]),
        jitter_frequency=float(values["jitter_frequency"]), size=size,
        size_end=size if values["size_end"] is None else float(values["size_end"]), color=color,
        color_end=color if values["color_end"] is None else _vec(values["color_end"]),
        opacity=float(values["opacity"]), fade_in=float(values["fade_in"]), fade_out=float(values["fade_out"]),
        blend=str(values["blend"]), texture=values["texture"], prewarm=float(prewarm))


def reach(e: Emitter) -> float:
    """Radius about ``position`` that no particle centre of ``e`` ever leaves: the shape's
    extent plus the farthest a particle travels in its lifetime (``speed`` max x lifetime +
    |gravity| x lifetime^2 / 2) plus the wobble (at most 2 x jitter on X and on Z). Turning
    about the +Y axis through ``position`` keeps the distance to ``position``."""
    if e.shape == "box":
        extent = 0.5 * math.sqrt(sum(c * c for c in e.box))
    elif e.shape in ("sphere", "ring"):
        extent = e.radius
    else:
        extent = 0.0
    g = math.sqrt(sum(c * c for c in e.gravity))
    return extent + e.speed[1] * e.lifetime + 0.5 * g * e.lifetime ** 2 + 2.0 * math.sqrt(2.0) * e.jitter
