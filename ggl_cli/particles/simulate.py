"""A particle system's state at a time, in closed form: one vectorised numpy step, no history.

Emission (like Unity's and Godot's emitters at a constant rate). The system has ``count``
slots. Slot ``i`` gives birth at ``i / rate`` and then every ``P = max(lifetime, count /
rate)`` seconds, so a slot holds at most one live particle and at most ``count`` are alive:
with ``rate = count / lifetime`` (the default) every slot is refilled the moment its
particle dies; with a higher rate the system fills up in ``count / rate`` seconds and then
waits for deaths; with a lower rate births are simply ``1 / rate`` apart. Birth ``j`` of slot
``i`` is particle ``k = j * count + i``, born at ``j * P + i / rate``.

Motion. Particle ``k``'s random values come from a counter-based hash of ``(seed, k)``
(splitmix64), never from a generator's state, so any particle at any time is computed alone.
At age ``a`` its centre is ``position + Ry(swirl * a) * (s0 + v * a + gravity * a^2 / 2 +
wobble(a))``: ``s0`` a random point of the emitter's shape (a ring's points are at angles
``phi`` about +Y, right-handed: ``(r cos phi, 0, -r sin phi)``; with ``arms`` particle ``k``
starts at ``phi = 2 pi k / arms``), ``v`` a random direction in the cone of half-angle
``spread`` about ``direction`` times a random speed in ``speed``, ``wobble`` a sideways
``jitter * (sin(2 pi f a + phase) - sin(phase))`` on X and on Z, and ``Ry`` the turn about
the +Y axis through ``position``. Size and colour go linearly from their start to their end
values over the lifetime; alpha is ``opacity`` times the fade-in and fade-out ramps.

The state at scene time ``t`` is the state at system time ``t + prewarm``. Everything is a
function of the emitter, the seed and the time (births and ages in float64, the motion in
float32 like the GPU's): the same inputs give the same bytes in any process, and frame N
rendered alone equals frame N of a sequence.
"""

from __future__ import annotations

import math

import numpy as np

from .emitter import Emitter

#: Slots computed at once (bounds the temporary arrays for huge systems).
CHUNK = 1 << 20
#: Floats per particle in :func:`instance_data`: centre x, y, z, size, r, g, b, a.
FLOATS = 8

_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)


def _mix(x: np.ndarray) -> np.ndarray:
    """splitmix64's finaliser on a uint64 array (wrapping arithmetic)."""
    x = x ^ (x >> np.uint64(30))
    x = x * _M1
    x = x ^ (x >> np.uint64(27))
    x = x * _M2
    return x ^ (x >> np.uint64(31))


def randoms(seed: int, ids: np.ndarray, n: int) -> np.ndarray:
    """(n, len(ids)) float32 uniform in [0, 1): particle ``ids``' ``n`` random values for ``seed``
    (two 24-bit values per 64-bit hash)."""
    key = _mix(np.array([seed % 2 ** 64], np.uint64) + _GOLDEN)
    base = ids.astype(np.uint64) * _GOLDEN ^ key
    out = np.empty((n, len(ids)), np.float32)
    scale = np.float32(1.0 / 2 ** 24)
    for j in range((n + 1) // 2):
        h = _mix(base + np.uint64((2 * j + 1) * int(_M2) % 2 ** 64))
        np.multiply((h >> np.uint64(40)).astype(np.float32), scale, out=out[2 * j])
        if 2 * j + 1 < n:
            np.multiply(((h >> np.uint64(8)) & np.uint64(0xFFFFFF)).astype(np.float32), scale, out=out[2 * j + 1])
    return out


def alive(e: Emitter, tau: float, first: int = 0, last: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The particles alive at system time ``tau`` in slots ``first..last-1``: their ids
    (uint64, ascending slot order) and ages (float64 seconds, 0 <= age < lifetime)."""
    last = e.count if last is None else last
    slot = np.arange(first, last, dtype=np.float64)
    since = tau - slot / e.rate                       # time since the slot's first birth
    period = e.period
    births = np.floor(since / period)
    age = np.maximum(since - births * period, 0.0)
    ok = (since >= 0) & (age < e.lifetime)
    ids = (births[ok].astype(np.int64) * e.count + slot[ok].astype(np.int64)).astype(np.uint64)
    return ids, age[ok]


def _basis(d: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    dz = np.asarray(d, np.float64)
    helper = np.array([0.0, 1.0, 0.0]) if abs(dz[1]) < 0.999 else np.array([1.0, 0.0, 0.0])
    dx = np.cross(helper, dz)
    dx /= np.linalg.norm(dx)
    return dx, np.cross(dz, dx), dz


def positions(e: Emitter, ids: np.ndarray, age: np.ndarray) -> np.ndarray:
    """(3, n) float32 world centres (x, y, z rows) of particles ``ids`` at ``age`` (float32
    arithmetic, as the GPU's, component by component)."""
    f32 = np.float32
    n = len(ids)
    r = randoms(e.seed, ids, 8)
    a = age.astype(f32)
    q = np.zeros((3, n), f32)
    tau = f32(2.0 * math.pi)
    if e.shape == "box":
        for axis in range(3):
            q[axis] = (r[axis] - f32(0.5)) * f32(e.box[axis])
    elif e.shape == "sphere":
        cos = f32(2.0) * r[0] - f32(1.0)
        sin = np.sqrt(np.maximum(f32(0.0), f32(1.0) - cos * cos))
        phi = tau * r[1]
        rad = f32(e.radius) * np.cbrt(r[2])
        q[0] = rad * sin * np.cos(phi)
        q[1] = rad * cos
        q[2] = rad * sin * np.sin(phi)
    elif e.shape == "ring":
        if e.arms:
            phi = f32(2.0 * math.pi / e.arms) * (ids % np.uint64(e.arms)).astype(f32)
        else:
            phi = tau * r[0]
        q[0] = f32(e.radius) * np.cos(phi)
        q[2] = -f32(e.radius) * np.sin(phi)
    cos_t = f32(1.0) - r[3] * f32(1.0 - math.cos(math.radians(e.spread)))
    sin_t = np.sqrt(np.maximum(f32(0.0), f32(1.0) - cos_t * cos_t))
    phi = tau * r[4]
    dist = (f32(e.speed[0]) + f32(e.speed[1] - e.speed[0]) * r[5]) * a       # speed * age
    u = sin_t * np.cos(phi) * dist                  # the start direction in the cone's frame
    v = sin_t * np.sin(phi) * dist
    w = cos_t * dist
    dx, dy, dz = _basis(e.direction)
    half_a2 = f32(0.5) * a * a
    for axis in range(3):
        q[axis] += u * f32(dx[axis]) + v * f32(dy[axis]) + w * f32(dz[axis])
        if e.gravity[axis]:
            q[axis] += half_a2 * f32(e.gravity[axis])
    if e.jitter > 0:
        wob = f32(2.0 * math.pi * e.jitter_frequency) * a
        for axis, col in ((0, 6), (2, 7)):
            phase = tau * r[col]
            q[axis] += f32(e.jitter) * (np.sin(wob + phase) - np.sin(phase))
    if e.swirl != 0:
        theta = f32(math.radians(e.swirl)) * a
        c, s = np.cos(theta), np.sin(theta)
        x = q[0].copy()
        q[0] = x * c + q[2] * s
        q[2] = q[2] * c - x * s
    for axis in range(3):
        q[axis] += f32(e.position[axis])
    return q


def _ramp(x: np.ndarray, width: float) -> np.ndarray | np.float32:
    return np.clip(x * np.float32(1.0 / width), np.float32(0.0), np.float32(1.0)) if width > 0 else np.float32(1.0)


def instance_data(e: Emitter, t: float) -> np.ndarray:
    """(n, 8) float32 rows ``x, y, z, size, r, g, b, a`` of the particles alive at scene time
    ``t`` (``t + prewarm`` for the system), in slot order."""
    tau = t + e.prewarm
    parts = []
    for first in range(0, e.count, CHUNK):
        ids, age = alive(e, tau, first, min(e.count, first + CHUNK))
        if not len(ids):
            continue
        x = (age / e.lifetime).astype(np.float32)
        out = np.empty((FLOATS, len(ids)), np.float32)     # columns, transposed once at the end
        out[0:3] = positions(e, ids, age)
        out[3] = np.float32(e.size) + np.float32(e.size_end - e.size) * x
        for c in range(3):
            out[4 + c] = np.float32(e.color[c]) + np.float32(e.color_end[c] - e.color[c]) * x
        out[7] = np.float32(e.opacity) * _ramp(x, e.fade_in) * _ramp(np.float32(1.0) - x, e.fade_out)
        parts.append(out.T)
    if not parts:
        return np.zeros((0, FLOATS), np.float32)
    return np.ascontiguousarray(parts[0]) if len(parts) == 1 else np.concatenate(parts)
