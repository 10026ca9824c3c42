"""Stages 3 and 4: cull the producers' rows against the camera frustum (bounding spheres),
then batch the visible rows that share a :class:`DrawKind` into instanced draw items, sorted
opaque-first by program, material, then near to far."""

from __future__ import annotations

import operator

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


def batch(b: FrameBuilder, shown: np.ndarray) -> list[DrawItem]:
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
    material_ids: dict[MaterialParams, int] = {}
    for kind, idx in batches.items():
        transforms = world[idx].astype(np.float32)
        bounds = spheres[idx].astype(np.float32)
        transforms.setflags(write=False)
        bounds.setflags(write=False)
        depth = float(np.min(np.linalg.norm(bounds[:, :3] - eye, axis=1)))
        mid = material_ids.setdefault(kind.material, len(material_ids))
        items.append(DrawItem(names=_pick(b.names, idx), mesh=kind.mesh, program=kind.program, state=kind.state,
                              transforms=transforms, bounds=bounds, layout=kind.layout,
                              textures=surface_textures(kind.material),
                              uniforms=surface_uniforms(kind.material, kind.program),
                              sort_key=(kind.program.defines, mid, depth)))
    items.sort(key=lambda it: it.sort_key)
    return items
