"""Keyframe tracks (CONTRACT.md, "Animation and sequences"): what a track may target, its
values checked and normalised, and its value at a time.

A target is ``objects.<name>.<key>``, ``camera.<key>``, ``camera.rig.<key>``,
``lights.<name>.<key>``, ``materials.<name>.<key>`` or ``particles.<name>.<key>`` (a name may
itself contain dots: the key is the last part). :func:`problems` lists what is wrong with a
scene's tracks (for ``schema/validate.py``: unknown targets with a did-you-mean, values of the
wrong shape, keys out of time order or past the clip, ``slerp`` off a rotation);
:func:`compile_tracks` turns valid ones into arrays once per scene and :func:`sample` gives a
track's value at time ``t``:

- before the first key the first value, after the last key the last value;
- ``step`` holds each key's value until the next key;
- ``linear`` interpolates each component (Euler rotations too: keys 0 and 360 are a full turn);
- ``smooth`` is a cubic Hermite spline through the keys: Catmull-Rom slopes at inner keys
  (non-uniform: ``(v[k+1] - v[k-1]) / (t[k+1] - t[k-1])``), zero slope at the first and last
  key, so the velocity is continuous and a two-key track eases in and out;
- ``slerp`` (rotations only) turns the shortest way between the keys' orientations
  (quaternions of ``R = Rz Ry Rx``), returned as Euler angles.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..schema import models as m

Kind = str   # vec3 | color | scale | direction | number kinds below


def _num(lo: float | None = None, hi: float | None = None, lo_open: bool = False, hi_open: bool = False):
    return ("number", lo, hi, lo_open, hi_open)


VEC3, COLOR, SCALE, DIRECTION, GRAVITY = ("vec3",), ("color",), ("scale",), ("direction",), ("gravity",)
ANY_NUMBER = _num()
NON_NEG = _num(0.0)
POSITIVE = _num(0.0, lo_open=True)
UNIT = _num(0.0, 1.0)
CONE = _num(0.0, 180.0, lo_open=True, hi_open=True)

OBJECT_KEYS: dict[str, tuple] = {"position": VEC3, "rotation": VEC3, "scale": SCALE}
MATERIAL_KEYS: dict[str, tuple] = {"ambient": COLOR, "diffuse": COLOR, "specular": COLOR, "emissive": COLOR,
                                   "shininess": _num(0.0, 10000.0), "opacity": UNIT}
LIGHT_KEYS: dict[str, dict[str, tuple]] = {
    "ambient": {"color": COLOR, "intensity": NON_NEG},
    "directional": {"color": COLOR, "intensity": NON_NEG, "ambient": COLOR, "direction": DIRECTION},
    "point": {"color": COLOR, "intensity": NON_NEG, "ambient": COLOR, "position": VEC3},
    "spot": {"color": COLOR, "intensity": NON_NEG, "ambient": COLOR, "position": VEC3, "direction": DIRECTION,
             "inner_cone": _num(0.0, 180.0, hi_open=True), "outer_cone": CONE, "exponent": NON_NEG},
}
CAMERA_KEYS: dict[str, tuple] = {"position": VEC3, "target": VEC3, "up": DIRECTION, "fov": CONE,
                                 "ortho_height": POSITIVE}
RIG_KEYS: dict[str, dict[str, tuple]] = {
    "orbit": {"target": VEC3, "radius": POSITIVE, "height": ANY_NUMBER, "turns": ANY_NUMBER, "start": ANY_NUMBER},
    "path": {"target": VEC3},
    "follow": {"offset": VEC3, "look_offset": VEC3},
    "first_person": {"position": VEC3, "yaw": ANY_NUMBER, "pitch": _num(-89.0, 89.0)},
}
PARTICLE_KEYS: dict[str, tuple] = {
    "position": VEC3, "rate": POSITIVE, "speed": NON_NEG, "spread": _num(0.0, 180.0), "direction": DIRECTION,
    "gravity": GRAVITY, "swirl": ANY_NUMBER, "jitter": NON_NEG, "jitter_frequency": POSITIVE, "size": NON_NEG,
    "size_end": NON_NEG, "color": COLOR, "color_end": COLOR, "opacity": UNIT, "fade_in": UNIT, "fade_out": UNIT,
}
KINDS = ("objects", "camera", "lights", "materials", "particles")


@dataclass(frozen=True)
class Target:
    kind: str            # objects | nodes | camera | rig | lights | materials | particles
    name: str            # the object/light/material/system name ("" for the camera and its rig)
    key: str
    value_kind: tuple
    node: str = ""       # nodes: the glTF node's name (or index) in object ``name``'s file


@dataclass(frozen=True, eq=False)
class Compiled:
    """A valid track as arrays: ``times`` (k,) increasing, ``values`` (k, d) float64."""

    target: Target
    times: np.ndarray
    values: np.ndarray
    interpolation: str
    scalar: bool         # the value is one number, not a vector


# -- targets ---------------------------------------------------------------------------------

def _names(scene: m.Scene) -> dict[str, dict[str, Any]]:
    objects = {o.name: o for o, _ in m.iter_objects(scene.objects) if o.name is not None}
    lights = {lt.name: lt for lt in scene.lights if lt.name is not None}
    systems = {p.name: p for p in scene.particles or () if p.name is not None}
    return {"objects": objects, "lights": lights, "materials": dict(scene.materials), "particles": systems}


def resolve_target(scene: m.Scene, text: str) -> Target | str:
    """The target a track names, or a message saying what is wrong with it."""
    from ..schema.error_map import suggest
    parts = text.split(".")
    kind = parts[0]
    if kind not in KINDS:
        return (f"unknown track target '{text}': it starts with one of {', '.join(KINDS)}"
                f"{suggest(kind, KINDS)}")
    if kind == "camera":
        if len(parts) == 3 and parts[1] == "rig":
            rig = scene.camera.rig
            if rig is None:
                return f"'{text}': the camera has no rig"
            keys = RIG_KEYS[rig.type]
            if parts[2] not in keys:
                return (f"'{text}': a {rig.type} rig has no animatable key '{parts[2]}'{suggest(parts[2], keys)} "
                        f"(keys: {', '.join(keys)})")
            return Target("rig", "", parts[2], keys[parts[2]])
        if len(parts) != 2:
            return f"'{text}': a camera target is camera.<key> or camera.rig.<key>"
        if parts[1] not in CAMERA_KEYS:
            return (f"'{text}': the camera has no animatable key '{parts[1]}'{suggest(parts[1], CAMERA_KEYS)} "
                    f"(keys: {', '.join(CAMERA_KEYS)})")
        return Target("camera", "", parts[1], CAMERA_KEYS[parts[1]])
    if len(parts) < 3:
        return f"'{text}': a {kind} target is {kind}.<name>.<key>"
    name, key = ".".join(parts[1:-1]), parts[-1]
    known = _names(scene)[kind]
    noun = {"objects": "object", "lights": "light", "materials": "material", "particles": "particle system"}[kind]
    if kind == "objects" and name not in known:      # objects.<glTF object>.<node>.<key>
        inner = parts[1:-1]
        for k in range(len(inner) - 1, 0, -1):
            owner = ".".join(inner[:k])
            if owner in known and known[owner].mesh.lower().endswith((".gltf", ".glb")):
                if key not in OBJECT_KEYS:
                    return (f"'{text}': a glTF node has no animatable key '{key}'{suggest(key, OBJECT_KEYS)} "
                            f"(keys: {', '.join(OBJECT_KEYS)})")
                return Target("nodes", owner, key, OBJECT_KEYS[key], node=".".join(inner[k:]))
    if name not in known:
        listing = ", ".join(sorted(known)) or "none named"
        return f"'{text}': unknown {noun} '{name}'{suggest(name, known)} ({kind}: {listing})"
    if kind == "objects":
        keys = OBJECT_KEYS
    elif kind == "materials":
        keys = MATERIAL_KEYS
    elif kind == "lights":
        keys = LIGHT_KEYS[known[name].type]
        noun = f"{known[name].type} light"
    else:
        keys = PARTICLE_KEYS
    if key not in keys:
        article = "an" if noun[0] in "aeiou" else "a"
        return (f"'{text}': {article} {noun} has no animatable key '{key}'{suggest(key, keys)} "
                f"(keys: {', '.join(keys)})")
    return Target(kind, name, key, keys[key])


# -- values ----------------------------------------------------------------------------------

def _finite(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _vector(value: Any) -> list[float] | None:
    if isinstance(value, (list, tuple)) and len(value) == 3 and all(_finite(c) for c in value):
        return [float(c) for c in value]
    return None


def normalise(kind: tuple, value: Any) -> tuple[list[float] | None, str]:
    """(components, "") for a valid key value of ``kind``, else (None, what is expected)."""
    tag = kind[0]
    if tag == "number":
        _, lo, hi, lo_open, hi_open = kind
        if not _finite(value):
            return None, "should be a number"
        v = float(value)
        if lo is not None and (v <= lo if lo_open else v < lo):
            return None, f"should be {'greater than' if lo_open else 'at least'} {lo:g}"
        if hi is not None and (v >= hi if hi_open else v > hi):
            return None, f"should be {'less than' if hi_open else 'at most'} {hi:g}"
        return [v], ""
    if tag == "color":
        try:
            parsed = m._parse_color(value)
        except ValueError as exc:
            return None, str(exc)
        vec = _vector(parsed)
        if vec is None or min(vec) < 0:
            return None, "should be a colour: [r, g, b] floats 0 or more, or \"#rrggbb\""
        return vec, ""
    if tag == "scale":
        if _finite(value) and value > 0:
            return [float(value)] * 3, ""
        vec = _vector(value)
        if vec is None or min(vec) <= 0:
            return None, "should be a positive number or a list [x, y, z] of positive numbers"
        return vec, ""
    if tag == "gravity":
        if _finite(value):
            return [0.0, -float(value), 0.0], ""
        vec = _vector(value)
        return (vec, "") if vec is not None else (None, "should be a number or a list [x, y, z]")
    vec = _vector(value)
    if vec is None:
        return None, "should be a list of 3 numbers [x, y, z]"
    if tag == "direction" and math.sqrt(sum(c * c for c in vec)) < 1e-12:
        return None, "should not be the zero vector"
    return vec, ""


def problems(scene: m.Scene) -> list[tuple[tuple, str]]:
    """(location inside the scene, message) for each problem of the scene's tracks."""
    anim = scene.animation
    if anim is None:
        return []
    out: list[tuple[tuple, str]] = []
    explicit = anim.frames is not None or anim.duration is not None
    end = anim.clip_seconds
    for i, tr in enumerate(anim.tracks):
        here = ("animation", "tracks", i)
        target = resolve_target(scene, tr.target)
        if isinstance(target, str):
            out.append((here + ("target",), target))
            continue
        if tr.interpolation == "slerp" and not (target.kind in ("objects", "nodes") and target.key == "rotation"):
            out.append((here + ("interpolation",),
                        f"slerp interpolates rotations: use it on objects.<name>.rotation, not '{tr.target}'"))
        previous = None
        for j, (time, value) in enumerate(tr.keys):
            key_loc = here + ("keys", j)
            if time < 0:
                out.append((key_loc, f"key time {time:g} s is before the clip's start (0)"))
            elif explicit and time > end + 1e-9:
                out.append((key_loc, f"key time {time:g} s is past the clip's end ({anim.frame_count} frames "
                                     f"at {anim.fps:g} fps = {end:g} s)"))
            if previous is not None and time <= previous:
                out.append((key_loc, f"keys out of time order: {time:g} s comes after {previous:g} s"))
            previous = time
            _, why = normalise(target.value_kind, value)
            if why:
                out.append((key_loc + (1,), f"{tr.target}: value {why} (got {_short(value)})"))
    return out


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def compile_tracks(scene: m.Scene) -> tuple[Compiled, ...]:
    """The scene's (valid) tracks as arrays."""
    anim = scene.animation
    if anim is None:
        return ()
    out = []
    for tr in anim.tracks:
        target = resolve_target(scene, tr.target)
        assert not isinstance(target, str), target
        rows = [normalise(target.value_kind, v)[0] for _, v in tr.keys]
        values = np.array(rows, np.float64)
        times = np.array([t for t, _ in tr.keys], np.float64)
        out.append(Compiled(target, times, values, tr.interpolation, scalar=values.shape[1] == 1))
    return tuple(out)


# -- sampling ---------------------------------------------------------------------------------

def _hermite(times: np.ndarray, values: np.ndarray, k: int, u: float) -> np.ndarray:
    """The smooth spline on segment k at fraction u: Catmull-Rom slopes inside, 0 at the ends."""
    def slope(i: int) -> np.ndarray:
        if i == 0 or i == len(times) - 1:
            return np.zeros(values.shape[1])
        return (values[i + 1] - values[i - 1]) / (times[i + 1] - times[i - 1])
    h = times[k + 1] - times[k]
    u2, u3 = u * u, u * u * u
    return ((2 * u3 - 3 * u2 + 1) * values[k] + (u3 - 2 * u2 + u) * h * slope(k)
            + (-2 * u3 + 3 * u2) * values[k + 1] + (u3 - u2) * h * slope(k + 1))


def quaternion(euler: np.ndarray) -> np.ndarray:
    """(w, x, y, z) of R = Rz Ry Rx for Euler degrees (x, y, z)."""
    hx, hy, hz = (math.radians(float(a)) / 2 for a in euler)
    qx = np.array([math.cos(hx), math.sin(hx), 0.0, 0.0])
    qy = np.array([math.cos(hy), 0.0, math.sin(hy), 0.0])
    qz = np.array([math.cos(hz), 0.0, 0.0, math.sin(hz)])
    return _qmul(qz, _qmul(qy, qx))


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def euler(q: np.ndarray) -> np.ndarray:
    """Euler degrees (x, y, z) with R = Rz Ry Rx of a unit quaternion (w, x, y, z)."""
    w, x, y, z = q
    r20 = 2 * (x * z - w * y)                 # R[2][0] = -sin(ry)
    r21 = 2 * (y * z + w * x)
    r22 = 1 - 2 * (x * x + y * y)
    r10 = 2 * (x * y + w * z)
    r00 = 1 - 2 * (y * y + z * z)
    ry = math.asin(max(-1.0, min(1.0, -r20)))
    if abs(r20) < 1 - 1e-9:
        rx, rz = math.atan2(r21, r22), math.atan2(r10, r00)
    else:                                     # gimbal lock: put the whole turn in x
        r01 = 2 * (x * y - w * z)
        r11 = 1 - 2 * (x * x + z * z)
        rx, rz = math.atan2(-r01, r11) if r20 < 0 else math.atan2(r01, r11), 0.0
    return np.degrees([rx, ry, rz])


def _slerp(a: np.ndarray, b: np.ndarray, u: float) -> np.ndarray:
    qa, qb = quaternion(a), quaternion(b)
    d = float(np.dot(qa, qb))
    if d < 0:                                 # the shorter way round
        qb, d = -qb, -d
    if d > 0.9995:
        q = qa + u * (qb - qa)
    else:
        theta = math.acos(d)
        q = (math.sin((1 - u) * theta) * qa + math.sin(u * theta) * qb) / math.sin(theta)
    return euler(q / np.linalg.norm(q))


INTERPOLATE: dict[str, Callable[[np.ndarray, np.ndarray, int, float], np.ndarray]] = {
    "step": lambda times, values, k, u: values[k],
    "linear": lambda times, values, k, u: values[k] + u * (values[k + 1] - values[k]),
    "smooth": _hermite,
    "slerp": lambda times, values, k, u: _slerp(values[k], values[k + 1], u),
}


def sample(track: Compiled, t: float) -> np.ndarray:
    """The track's value (d,) at time ``t`` seconds."""
    times, values = track.times, track.values
    if t <= times[0]:
        return values[0]
    if t >= times[-1]:
        return values[-1]
    k = int(np.searchsorted(times, t, side="right")) - 1
    u = (t - times[k]) / (times[k + 1] - times[k])
    return INTERPOLATE[track.interpolation](times, values, k, u)
