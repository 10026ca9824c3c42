"""The per-pass uniform block ``PassData`` (``shaders/include/pass.glsl``): its std140 layout
as a table, and :func:`pack` turning a :class:`~ggl_cli.renderlist.PassData` into its bytes.

The table and the GLSL declaration must list the same members in the same order; the
executor checks every program's block size against :data:`LAYOUT` and a test compares the
member lists. New per-pass values (fog, shadow matrices) are appended to both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..renderlist import FOG_MODES, MAX_LIGHTS, MAX_SHADOWS, SHADOW_KINDS, PassData

BLOCK = "PassData"
BINDING = 0

#: (name, GLSL type, array length or 0): the block's members in declaration order.
MEMBERS: tuple[tuple[str, str, int], ...] = (
    ("u_view_projection", "mat4", 0),
    ("u_view", "mat4", 0),
    ("u_projection", "mat4", 0),
    ("u_eye", "vec3", 0),
    ("u_time", "float", 0),
    ("u_ambient", "vec3", 0),
    ("u_light_count", "int", 0),
    ("u_light_type", "int", MAX_LIGHTS),
    ("u_light_position", "vec3", MAX_LIGHTS),
    ("u_light_direction", "vec3", MAX_LIGHTS),
    ("u_light_color", "vec3", MAX_LIGHTS),
    ("u_light_ambient", "vec3", MAX_LIGHTS),
    ("u_light_attenuation", "vec3", MAX_LIGHTS),
    ("u_light_cone", "vec3", MAX_LIGHTS),
    ("u_fog_color", "vec3", 0),
    ("u_fog_mode", "int", 0),                  # 0: no fog (FOG_MODES)
    ("u_fog_a", "vec4", 0),                    # start, end, density, mul
    ("u_fog_b", "vec4", 0),                    # power, min, max, unused
    ("u_light_shadow", "int", MAX_LIGHTS),     # index into the u_shadow_* arrays, -1: no shadow
    ("u_shadow_matrix", "mat4", 6 * MAX_SHADOWS),   # world -> map texture coordinates (6 per point light)
    ("u_shadow_info", "vec4", MAX_SHADOWS),    # kind (SHADOW_KINDS), first matrix, light index, texel
    ("u_shadow_filter", "vec4", MAX_SHADOWS),  # bias, softness (texels), 1 / map width, 1 / map height
)

_SIZE = {"float": 4, "int": 4, "vec3": 12, "vec4": 16, "mat4": 64}
_ALIGN = {"float": 4, "int": 4, "vec3": 16, "vec4": 16, "mat4": 16}
_LIGHT_KIND = {"directional": 1, "point": 2, "spot": 3}


@dataclass(frozen=True)
class Member:
    name: str
    type: str
    count: int        # 0: not an array
    offset: int
    stride: int       # array element stride (16 in std140), else the size


def _layout() -> tuple[tuple[Member, ...], int]:
    out, offset = [], 0
    for name, typ, count in MEMBERS:
        align = 16 if count else _ALIGN[typ]
        offset = (offset + align - 1) // align * align
        stride = max(16, _SIZE[typ]) if count else _SIZE[typ]
        out.append(Member(name, typ, count, offset, stride))
        offset += stride * count if count else _SIZE[typ]
    return tuple(out), (offset + 15) // 16 * 16


LAYOUT, SIZE = _layout()


def _values(data: PassData) -> dict[str, np.ndarray]:
    cam = data.camera
    lights = data.lights.lights
    n = len(lights)

    def arr(rows) -> np.ndarray:
        a = np.zeros((MAX_LIGHTS, 3), np.float32)
        if n:
            a[:n] = rows
        return a

    fog = data.fog
    types = np.zeros(MAX_LIGHTS, np.int32)
    types[:n] = [_LIGHT_KIND[lt.kind] for lt in lights]
    return {
        "u_view_projection": cam.view_projection.T,
        "u_view": cam.view.T,
        "u_projection": cam.projection.T,
        "u_eye": np.asarray(cam.eye, np.float32),
        "u_time": np.float32(data.time),
        "u_ambient": np.asarray(data.lights.ambient, np.float32),
        "u_light_count": np.int32(n),
        "u_light_type": types,
        "u_light_position": arr([lt.position for lt in lights]),
        "u_light_direction": arr([lt.direction for lt in lights]),
        "u_light_color": arr([lt.color for lt in lights]),
        "u_light_ambient": arr([lt.ambient for lt in lights]),
        "u_light_attenuation": arr([lt.attenuation for lt in lights]),
        "u_light_cone": arr([(lt.cos_outer, lt.cos_inner, lt.exponent) for lt in lights]),
        "u_fog_color": np.asarray(fog.color if fog else (0.0, 0.0, 0.0), np.float32),
        "u_fog_mode": np.int32(FOG_MODES[fog.mode] if fog else 0),
        "u_fog_a": np.asarray((fog.start, fog.end, fog.density, fog.mul) if fog else (0.0,) * 4, np.float32),
        "u_fog_b": np.asarray((fog.power, fog.min, fog.max, 0.0) if fog else (0.0,) * 4, np.float32),
        **_shadow_values(data),
    }


def _shadow_values(data: PassData) -> dict[str, np.ndarray]:
    light_shadow = np.full(MAX_LIGHTS, -1, np.int32)
    matrices = np.zeros((6 * MAX_SHADOWS, 4, 4), np.float32)
    info = np.zeros((MAX_SHADOWS, 4), np.float32)
    filt = np.zeros((MAX_SHADOWS, 4), np.float32)
    first = 0
    for j, sm in enumerate(data.shadows):
        light_shadow[sm.light] = j
        k = len(sm.matrices)
        matrices[first: first + k] = np.asarray(sm.matrices, np.float32).transpose(0, 2, 1)
        info[j] = (SHADOW_KINDS[sm.kind], first, sm.light, sm.texel)
        filt[j] = (sm.bias, sm.softness, 1.0 / sm.size[0], 1.0 / sm.size[1])
        first += k
    return {"u_light_shadow": light_shadow, "u_shadow_matrix": matrices, "u_shadow_info": info,
            "u_shadow_filter": filt}


def pack(data: PassData) -> bytes:
    """The block's bytes for ``data`` (matrices column-major, arrays at a 16-byte stride)."""
    if len(data.lights.lights) > MAX_LIGHTS:
        raise ValueError(f"{len(data.lights.lights)} lights: the pass block holds at most {MAX_LIGHTS}")
    if len(data.shadows) > MAX_SHADOWS:
        raise ValueError(f"{len(data.shadows)} shadow maps: the pass block holds at most {MAX_SHADOWS}")
    buf = np.zeros(SIZE, np.uint8)
    values = _values(data)
    for mem in LAYOUT:
        dtype = np.int32 if mem.type == "int" else np.float32
        v = np.ascontiguousarray(values[mem.name], dtype)
        if mem.count:
            rows = v.reshape(mem.count, -1).view(np.uint8)
            width = rows.shape[1]
            view = buf[mem.offset: mem.offset + mem.stride * mem.count].reshape(mem.count, mem.stride)
            view[:, :width] = rows
        else:
            raw = v.reshape(-1).view(np.uint8)
            buf[mem.offset: mem.offset + raw.size] = raw
    return buf.tobytes()
