"""Stages 3 and 4: cull the producers' rows against the camera frustum (bounding spheres),
then batch the visible rows that share a :class:`DrawKind` into instanced draw items, sorted
opaque-first by program, material, then near to far.

Transparent materials (CONTRACT.md "Transparency") are not instanced: each visible row gets one
item per transparent material group, drawn after every opaque item (``output.build`` puts the
producers' extra items, the sky, in between), sorted far to near by the distance from the eye
to the row's bounding-sphere centre. Ties are broken by what is drawn (mesh, triangles,
program, material, model matrix), never by names or file order, so reordering the file gives
the same bytes. They are depth-tested, not depth-written, alpha-blended into the linear main
target, and keep their face culling: a closed mesh shows its front faces only (one layer, like
three.js's default), an open one (plane, quad, OBJ) both sides.
"""

from __future__ import annotations

import operator
from dataclasses import replace

import numpy as np

from ..renderlist import CulledObject, DrawItem, MaterialParams
from .builder import DrawKind, FrameBuilder
from .culling import frustum_planes, spheres_visible
from .materials import surface_textures, surface_uniforms


def _pick(names: list[str], idx: np.ndarray) -> tuple[str, ...]:
    if len(idx) == 1:
        return (names[int(idx[0])],)
    if len(idx) == len(names):           # idx is sorted and unique: every row
        return tuple(names)
    return tuple(operator.itemgetter(*idx.tolist())(names))


def cull(b: FrameBuilder) -> tuple[np.ndarray, tuple[CulledObject, ...]]:
    """Indices of the visible rows, and the culled objects by name."""
    _, spheres, _ = b.rows()
    if not len(b.names):
        return np.zeros(0, np.int64), ()
    visible = spheres_visible(frustum_planes(b.camera.view_projection), spheres)
    return np.nonzero(visible)[0], tuple(CulledObject(b.names[i]) for i in np.nonzero(~visible)[0])


#: ``DrawItem.sort_key[0]`` of opaque and transparent items (:func:`split` tells them apart).
OPAQUE, TRANSPARENT = 0, 1
#: Distances are compared at this many decimals, so rounding noise never orders two rows that
#: are equally far (their content does).
DISTANCE_DECIMALS = 9


def split(items: list[DrawItem]) -> tuple[list[DrawItem], list[DrawItem]]:
    """:func:`batch`'s items as (opaque, transparent), each in drawing order."""
    return ([it for it in items if it.sort_key[:1] != (TRANSPARENT,)],
            [it for it in items if it.sort_key[:1] == (TRANSPARENT,)])


def _transparent_items(b: FrameBuilder, kind: DrawKind, idx: np.ndarray, world: np.ndarray,
                       spheres: np.ndarray, eye: np.ndarray) -> list[DrawItem]:
    state = replace(kind.state, depth_write=False, blend="alpha")
    textures = surface_textures(kind.material, kind.program, b.environment)
    uniforms = surface_uniforms(kind.material, kind.program, b.environment) + kind.uniforms
    content = (kind.mesh.key, kind.mesh.first_triangle, kind.mesh.triangle_count, kind.program.defines,
               repr(kind.material), repr(kind.layout), repr(kind.uniforms))
    out = []
    for i in idx.tolist():
        transforms = world[i:i + 1].astype(np.float32)
        bounds = spheres[i:i + 1].astype(np.float32)
        transforms.setflags(write=False)
        bounds.setflags(write=False)
        dist = round(float(np.linalg.norm(spheres[i, :3] - eye)), DISTANCE_DECIMALS)
        out.append(DrawItem(names=(b.names[i],), mesh=kind.mesh, program=kind.program, state=state,
                            transforms=transforms, bounds=bounds, layout=kind.layout, textures=textures,
                            uniforms=uniforms,
                            sort_key=(TRANSPARENT, -dist, content, transforms.tobytes(), bounds.tobytes())))
    return out


def batch(b: FrameBuilder, shown: np.ndarray) -> list[DrawItem]:
    """The visible rows as draw items: the opaque ones (instanced, by program, material, near
    to far), then the transparent ones (one per row, far to near); :func:`split` parts them."""
    world, spheres, kind_ids = b.rows()
    eye = np.asarray(b.camera.eye)
    batches: dict[DrawKind, np.ndarray] = {}
    shown_kinds = kind_ids[shown]
    for kid in sorted(set(shown_kinds.tolist())):  # rows drawn the same way batch together
        idx = shown[shown_kinds == kid]              # (not np.unique: it imports numpy.ma, ~20 ms)
        for kind in b.kinds[int(kid)]:
            prev = batches.get(kind)
            batches[kind] = idx if prev is None else np.sort(np.concatenate([prev, idx]))

    items: list[DrawItem] = []
    transparent: list[DrawItem] = []
    material_ids: dict[MaterialParams, int] = {}
    for kind, idx in batches.items():
        if kind.material.transparent:
            transparent.extend(_transparent_items(b, kind, idx, world, spheres, eye))
            continue
        transforms = world[idx].astype(np.float32)
        bounds = spheres[idx].astype(np.float32)
        transforms.setflags(write=False)
        bounds.setflags(write=False)
        depth = float(np.min(np.linalg.norm(bounds[:, :3] - eye, axis=1)))
        mid = material_ids.setdefault(kind.material, len(material_ids))
        items.append(DrawItem(names=_pick(b.names, idx), mesh=kind.mesh, program=kind.program, state=kind.state,
                              transforms=transforms, bounds=bounds, layout=kind.layout,
                              textures=surface_textures(kind.material, kind.program, b.environment),
                              uniforms=surface_uniforms(kind.material, kind.program, b.environment)
                              + kind.uniforms,
                              sort_key=(OPAQUE, kind.program.defines, mid, depth)))
    items.sort(key=lambda it: it.sort_key)
    transparent.sort(key=lambda it: it.sort_key)
    return items + transparent
