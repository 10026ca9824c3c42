"""Stage 6, shadows (CONTRACT.md "Shadows"): a depth-only pass per light with ``shadow`` set,
and the maps bound to the surfaces that receive them.

For each shadowed light (at most :data:`~ggl_cli.renderlist.MAX_SHADOWS`, checked when
validating) this adds a sampled depth target and the passes that render the rows with
``cast_shadows`` into it, culled against the light's own frustum (a caster outside the view can
still throw a shadow into it), with ``shaders/shadow.*``:

- directional: an orthographic view along the light, fitted to what the camera can see of the
  scene (the camera frustum clipped to the rows' boxes, the ground's included), stretched
  toward the light to take in every caster over that region, the size rounded up in steps of
  2^(1/8) and the centre snapped to whole texels (stable while the camera moves a little);
- spot: a perspective view from the light along its direction, field of view the outer cone
  plus the filter margin, near and far from the casters and the scene's box;
- point: six 90-degree faces (+X -X +Y -Y +Z -Z, plus the filter margin so a filter never
  reads across a face edge) into one 3 x 2 atlas, one pass per face through ``Pass.viewport``
  (the first clears). The receiving shader picks the face from the direction to the light.

Casters draw with the culling of their main draw (closed meshes: back faces culled, so
shadows are cast by the faces toward the light and touch the caster at contact) and a
slope-scaled polygon offset of ``bias * (1 + softness)`` (units ``4 * bias``); the receiving
side adds the normal offset (``shaders/include/shadow.glsl``). The ground receives and does
not cast. The main pass gets a :class:`~ggl_cli.renderlist.ShadowMap` per light in its
PassData, the targets in ``reads``, and every item whose program has ``RECEIVE_SHADOWS`` one
texture binding per map (``u_shadow_map<j>`` on unit ``SHADOW_SLOT + j``).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from ..renderlist import (
    MAX_LIGHTS,
    SHADOW_KINDS,
    CameraData,
    DrawItem,
    Pass,
    PassData,
    ProgramKey,
    RenderState,
    ShadowMap,
    Target,
    TargetDesc,
    TargetRef,
    TextureBinding,
)
from ..schema import models as m
from . import transforms as tf
from .builder import FrameBuilder
from .culling import frustum_planes, spheres_visible

SHADOW_PROGRAM = ProgramKey("shadow", (("MAX_LIGHTS", str(MAX_LIGHTS)),))
#: Texture unit of map 0 (units 0 and 1 are the material's textures).
SHADOW_SLOT = 4
DEFAULT_RESOLUTION = 2048
DEFAULT_POINT_RESOLUTION = 1024
#: A point light's faces are at most this many texels on an edge (its atlas is 3 x 2 faces).
MAX_POINT_RESOLUTION = 2048
#: Bias matrix: normalised device coordinates -> texture coordinates and window depth (0..1).
_NDC_TO_TEX = np.array([[0.5, 0, 0, 0.5], [0, 0.5, 0, 0.5], [0, 0, 0.5, 0.5], [0, 0, 0, 1.0]])
#: Point-light faces: axis and up vector (any fixed choice: the map is only read through its matrices).
_FACES = (((1, 0, 0), (0, 1, 0)), ((-1, 0, 0), (0, 1, 0)), ((0, 1, 0), (0, 0, 1)),
          ((0, -1, 0), (0, 0, 1)), ((0, 0, 1), (0, 1, 0)), ((0, 0, -1), (0, 1, 0)))


def _settings(lt) -> tuple[int | None, float, float]:
    """(resolution or None for the default, bias, softness) of a light's ``shadow``
    (``true``: the defaults of :class:`~ggl_cli.schema.models.ShadowSettings`)."""
    s = m.ShadowSettings() if lt.shadow is True else lt.shadow
    return s.resolution, float(s.bias), float(s.softness)


def shadow_lights(lights) -> list[tuple[int, Any]]:
    """(index among the pass's non-ambient lights, scene light) of each light with a shadow."""
    out, i = [], 0
    for lt in lights:
        if lt.type == "ambient":
            continue
        if getattr(lt, "shadow", False):
            out.append((i, lt))
        i += 1
    return out


def filter_taps(softness: float) -> int:
    """Taps per axis of the PCF grid for a filter radius in texels (``SHADOW_TAPS_<j>``):
    at most a texel apart, 1 to 6."""
    return min(6, max(1, math.ceil(2.0 * softness)))


def shadow_signature(lights) -> tuple[tuple[int, int], ...]:
    """(kind code in :data:`~ggl_cli.renderlist.SHADOW_KINDS`, filter taps) of each shadow map
    a frame of these lights has: the surface programs' ``RECEIVE_SHADOWS`` (their number) and
    the per-map constants, so that the shaders compile each map's lookup with its kind and
    grid fixed (no branches or loops left to evaluate per pixel)."""
    return tuple((SHADOW_KINDS[lt.type], filter_taps(_settings(lt)[2])) for _, lt in shadow_lights(lights))


def _unit(v) -> np.ndarray:
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v)


def _up_for(d: np.ndarray) -> tuple[float, float, float]:
    return (0.0, 1.0, 0.0) if abs(d[1]) < 0.99 else (0.0, 0.0, 1.0)


def _margin(softness: float) -> int:
    """Texels kept free around the needed region: the filter radius, its bilinear taps, the normal offset."""
    return math.ceil(softness) + 2


# -- geometry ---------------------------------------------------------------------------------

_CORNERS = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], np.float64)
_EDGES = np.array([(a, b) for a in range(8) for b in range(a + 1, 8)
                   if bin(a ^ b).count("1") == 1])      # the 12 edges of a box's corner list


def _clip_segments(p0: np.ndarray, p1: np.ndarray, planes: np.ndarray) -> np.ndarray:
    """The end points of the parts of segments p0 -> p1 (k, 3) inside all ``planes``
    (``n . x + d >= 0``), as (m, 3)."""
    f0 = p0 @ planes[:, :3].T + planes[:, 3]
    f1 = p1 @ planes[:, :3].T + planes[:, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(f0 != f1, f0 / (f0 - f1), 0.0)
    t_in = np.max(np.where((f0 < 0) & (f1 >= 0), t, 0.0), axis=1)
    t_out = np.min(np.where((f1 < 0) & (f0 >= 0), t, 1.0), axis=1)
    keep = ~np.any((f0 < 0) & (f1 < 0), axis=1) & (t_in <= t_out)
    a = p0[keep] + (p1[keep] - p0[keep]) * t_in[keep, None]
    b = p0[keep] + (p1[keep] - p0[keep]) * t_out[keep, None]
    return np.concatenate([a, b])


def visible_region(view_projection: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Points spanning the part of the box ``lo..hi`` inside the camera frustum (the vertices
    of their intersection: each body's edges clipped to the other), (m, 3); empty when none."""
    vp = np.asarray(view_projection, np.float64)
    box_pts = lo + _CORNERS * (hi - lo)
    ndc = np.concatenate([_CORNERS * 2 - 1, np.ones((8, 1))], axis=1)
    fr = ndc @ np.linalg.inv(vp).T
    fr_pts = fr[:, :3] / fr[:, 3:]
    box_planes = np.array([[1, 0, 0, -lo[0]], [-1, 0, 0, hi[0]], [0, 1, 0, -lo[1]],
                           [0, -1, 0, hi[1]], [0, 0, 1, -lo[2]], [0, 0, -1, hi[2]]], np.float64)
    pts = [_clip_segments(box_pts[_EDGES[:, 0]], box_pts[_EDGES[:, 1]], frustum_planes(vp)),
           _clip_segments(fr_pts[_EDGES[:, 0]], fr_pts[_EDGES[:, 1]], box_planes)]
    return np.concatenate(pts)


def _to(m: np.ndarray, pts: np.ndarray) -> np.ndarray:
    return pts @ m[:3, :3].T + m[:3, 3]


# -- the light cameras ------------------------------------------------------------------------

def _directional(b: FrameBuilder, d: np.ndarray, lo, hi, spheres: np.ndarray, res: int, margin: int):
    """(view, projection, texel world size) of a directional light's map."""
    view = tf.look_at((0.0, 0.0, 0.0), d, _up_for(d))
    pts = visible_region(b.camera.view_projection, lo, hi)
    if not len(pts):
        pts = lo + _CORNERS * (hi - lo)
    lp = _to(view, pts)
    (x0, y0, z0), (x1, y1, z1) = lp.min(axis=0), lp.max(axis=0)
    if len(spheres):                # casters over the region, toward the light (+z in light space)
        c = _to(view, spheres[:, :3])
        r = spheres[:, 3]
        over = ((c[:, 0] + r >= x0) & (c[:, 0] - r <= x1) & (c[:, 1] + r >= y0) & (c[:, 1] - r <= y1)
                & (c[:, 2] + r >= z0))
        if over.any():
            z1 = max(z1, float((c[over, 2] + r[over]).max()))
    extent = max(x1 - x0, y1 - y0, 1e-4 * max(1.0, float(np.abs(lp).max())))
    extent = 2.0 ** (math.ceil(8.0 * math.log2(extent)) / 8.0)         # sizes in steps of 2^(1/8)
    texel = extent / (res - 2 * margin)
    full = texel * res
    cx = round((x0 + x1) / 2.0 / texel) * texel
    cy = round((y0 + y1) / 2.0 / texel) * texel
    pad = 0.01 * (z1 - z0) + 1e-4 * max(1.0, abs(z0), abs(z1))
    view = tf.translation((-cx, -cy, 0.0)) @ view
    proj = tf.orthographic(full, 1.0, -z1 - pad, -z0 + pad)
    return view, proj, texel


def _near_far(pos: np.ndarray, lo, hi, spheres: np.ndarray) -> tuple[float, float]:
    far = float(np.linalg.norm(lo + _CORNERS * (hi - lo) - pos, axis=1).max()) * 1.01 + 1e-3
    near = far * 0.05
    if len(spheres):
        near = min(near, float((np.linalg.norm(spheres[:, :3] - pos, axis=1) - spheres[:, 3]).min()) * 0.9)
    return max(near, far * 1e-4, 1e-3), far


def _perspective(pos, d, fov: float, near: float, far: float):
    view = tf.look_at(pos, pos + d, _up_for(d))
    return view, tf.perspective(fov, 1.0, near, far)


# -- passes -----------------------------------------------------------------------------------

def _caster_items(b: FrameBuilder, rows: np.ndarray, world: np.ndarray, spheres: np.ndarray,
                  kind_ids: np.ndarray, offset: tuple[float, float]) -> tuple[DrawItem, ...]:
    """Depth-only instanced draws of ``rows``: one per (mesh range, culling, layout)."""
    groups: dict[tuple, list[np.ndarray]] = {}
    row_kinds = kind_ids[rows]
    for kid in sorted(set(row_kinds.tolist())):
        idx = rows[row_kinds == kid]
        for key in dict.fromkeys((k.mesh, k.state.cull, k.layout, k.state.front_face, k.vertex_defines,
                                  k.uniforms) for k in b.kinds[int(kid)]):
            groups.setdefault(key, []).append(idx)
    items = []
    for (mesh, cull, layout, front, vdefines, uniforms), parts in groups.items():
        idx = np.sort(np.concatenate(parts))
        transforms = world[idx].astype(np.float32)
        bounds = spheres[idx].astype(np.float32)
        transforms.setflags(write=False)
        bounds.setflags(write=False)
        program = SHADOW_PROGRAM
        if vdefines:
            program = ProgramKey(program.shader, tuple(sorted(program.defines + vdefines)))
        items.append(DrawItem(names=tuple(b.names[i] for i in idx), mesh=mesh, program=program,
                              state=RenderState(cull=cull, color_write=False, polygon_offset=offset,
                                                front_face=front),
                              transforms=transforms, bounds=bounds, layout=layout, uniforms=uniforms))
        b.meshes.add(mesh.key)
    return tuple(items)


def _pass(b, name, target, view, proj, eye, casters, world, spheres, kind_ids, offset, **kw) -> Pass:
    vp = proj @ view
    rows = casters[spheres_visible(frustum_planes(vp), spheres[casters])] if len(casters) else casters
    cam = CameraData(view=view.astype(np.float32), projection=proj.astype(np.float32),
                     eye=(float(eye[0]), float(eye[1]), float(eye[2])))
    return Pass(name=name, target=target, items=_caster_items(b, rows, world, spheres, kind_ids, offset),
                data=PassData(camera=cam, time=b.instant.time), **kw)


def _matrix(proj, view, tile: np.ndarray | None = None) -> np.ndarray:
    tex = _NDC_TO_TEX @ proj @ view
    return tex if tile is None else tile @ tex


def produce(b: FrameBuilder, items: list[DrawItem]) -> list[DrawItem]:
    """Add the shadow targets and passes to ``b``; return ``items`` with the maps bound to the
    receivers (``b.items`` too)."""
    lights = shadow_lights(b.instant.lights)
    world, spheres, kind_ids = b.rows()
    if not lights or not len(b.names):
        return items
    casts, boxes = b.shadow_rows()
    lo, hi = boxes[:, 0].min(axis=0), boxes[:, 1].max(axis=0)
    pad = 1e-4 * float(np.abs(np.concatenate([lo, hi])).max()) + 1e-6
    lo, hi = lo - pad, hi + pad
    casters = np.nonzero(casts)[0]
    cs = spheres[casters]
    for j, (li, lt) in enumerate(lights):
        res, bias, softness = _settings(lt)
        margin = _margin(softness)
        name = f"{b.prefix}shadow{j}"
        offset = (bias * (1.0 + softness), 4.0 * bias)
        if lt.type == "point":
            res = min(res or DEFAULT_POINT_RESOLUTION, MAX_POINT_RESOLUTION)
            pos = np.asarray(lt.position, np.float64)
            near, far = _near_far(pos, lo, hi, cs)
            half = math.atan(res / (res - 2 * margin))
            fov = math.degrees(2 * half)
            mats, passes = [], []
            for f, (axis, up) in enumerate(_FACES):
                view = tf.look_at(pos, pos + np.asarray(axis, np.float64), up)
                proj = tf.perspective(fov, 1.0, near, far)
                col, row = f % 3, f // 3
                tile = np.array([[1 / 3, 0, 0, col / 3], [0, 0.5, 0, row / 2], [0, 0, 1, 0], [0, 0, 0, 1.0]])
                mats.append(_matrix(proj, view, tile))
                passes.append(_pass(b, f"{name}.face{f}", name, view, proj, pos, casters, world, spheres,
                                    kind_ids, offset, viewport=(col * res, row * res, res, res),
                                    clear_depth=1.0 if f == 0 else None))
            size = (3 * res, 2 * res)
            texel = 2.0 * math.tan(half) / res
        else:
            res = res or DEFAULT_RESOLUTION
            d = _unit(lt.direction)
            size = (res, res)
            if lt.type == "directional":
                view, proj, texel = _directional(b, d, lo, hi, cs, res, margin)
                eye = -d
            else:
                eye = np.asarray(lt.position, np.float64)
                half = math.atan(math.tan(math.radians(lt.outer_cone) / 2.0) * res / (res - 2 * margin))
                view, proj = _perspective(eye, d, math.degrees(2 * half), *_near_far(eye, lo, hi, cs))
                texel = 2.0 * math.tan(half) / res
            mats = [_matrix(proj, view)]
            passes = [_pass(b, name, name, view, proj, eye, casters, world, spheres, kind_ids, offset,
                            clear_depth=1.0)]
        b.targets.append(Target(name, TargetDesc(size[0], size[1], color=None, depth="depth24",
                                                 sampled_depth=True)))
        b.passes_before.extend(passes)
        b.main_reads.append(name)
        matrices = np.asarray(mats, np.float32)
        matrices.setflags(write=False)
        b.shadows.append(ShadowMap(light=li, kind=lt.type, target=name, matrices=matrices, texel=float(texel),
                                   bias=bias, softness=softness, size=size))
    bindings = tuple(TextureBinding(SHADOW_SLOT + j, f"u_shadow_map{j}", TargetRef(sm.target, "depth"))
                     for j, sm in enumerate(b.shadows))
    b.items[:] = _bind(b.items, bindings)
    return _bind(items, bindings)


def _bind(items: list[DrawItem], bindings: tuple[TextureBinding, ...]) -> list[DrawItem]:
    out = []
    for it in items:
        n = it.program.define_dict().get("RECEIVE_SHADOWS")
        out.append(replace(it, textures=it.textures + bindings[:int(n)]) if n else it)
    return out
