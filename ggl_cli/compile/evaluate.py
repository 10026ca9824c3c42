"""Stages 1 and 2 of compiling: collect the scene's structure once, evaluate it at a time ``t``.

``collect(parsed)`` flattens the object tree into columns (:class:`ObjectTable`: names,
parents, mesh/material/shading keys and the TRS values as numpy arrays). It reads every
pydantic object once per parsed scene and is memoised on it, so compiling many frames of a
scene does not walk the models again.

``evaluate(parsed, t)`` returns an :class:`Instant`: the resolved, time-independent
description of the scene at one instant (camera, lights, materials, ground, skybox, fog,
particle emitters and the object table's values). It is the one place where time enters
compiling: animation tracks are sampled at ``t`` and the camera's rig placed (particle systems
are evaluated at ``Instant.time`` by their producer). Nothing reads a clock, so any frame can
be compiled alone.
"""

from __future__ import annotations

import operator
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from itertools import chain
from typing import TYPE_CHECKING, Any

import numpy as np

from ..schema import models as m
from ..schema.validate import ParsedScene

if TYPE_CHECKING:                 # imported where used: a still scene without them never loads them
    from ..motion import tracks as tr
    from ..particles.emitter import Emitter


@dataclass(frozen=True, eq=False)
class ObjectTable:
    """The object tree flattened in pre-order (a parent always precedes its children)."""

    names: tuple[str, ...]
    parents: np.ndarray              # (n,) int64, -1 for a root
    kinds: tuple[tuple, ...]         # (mesh, material, shading, receive_shadows, smooth, point_size,
                                     # gltf_scene, clip...) per object: how it is drawn
    objects: tuple[m.SceneObject, ...]
    kind_keys: tuple[tuple, ...]     # the distinct kinds, in order of first use
    kind_objects: tuple[m.SceneObject, ...]   # an object of each distinct kind (the last one)
    kind_index: np.ndarray           # (n,) int64: each object's index into kind_keys
    position: np.ndarray             # (n, 3) float64
    rotation: np.ndarray             # (n, 3) float64, Euler degrees (R = Rz Ry Rx)
    scale: np.ndarray                # (n, 3) float64
    cast: np.ndarray                 # (n,) bool: cast_shadows

    def __len__(self) -> int:
        return len(self.names)


@dataclass(frozen=True, eq=False)
class Instant:
    """The scene at one instant: plain values, nothing left to evaluate."""

    time: float
    frame: int
    output: m.Output
    camera: m.Camera
    lights: tuple
    materials: Mapping[str, m.Material]
    ground: m.Ground | None
    objects: ObjectTable
    skybox: m.Skybox | None = None
    fog: m.Fog | None = None
    particles: tuple[Emitter, ...] = ()
    #: tracks on glTF nodes: object name -> node name -> {position | rotation | scale: value}
    nodes: Mapping[str, Mapping[str, Mapping[str, tuple]]] = field(default_factory=dict)


def _flatten(objects) -> tuple[list[str], list[int], list]:
    if not any(o.children for o in objects):      # flat scenes: no walk needed
        return [o.name or f"object{i + 1}" for i, o in enumerate(objects)], [-1] * len(objects), list(objects)
    names: list[str] = []
    parents: list[int] = []
    objs: list = []
    counter = 0

    def walk(children, parent: int) -> None:
        nonlocal counter
        for obj in children:
            counter += 1
            names.append(obj.name or f"object{counter}")
            parents.append(parent)
            objs.append(obj)
            if obj.children:
                walk(obj.children, len(objs) - 1)

    walk(objects, -1)
    return names, parents, objs


def _table(scene: m.Scene) -> ObjectTable:
    names, parents, objs = _flatten(scene.objects)
    n = len(objs)
    pos = np.fromiter(chain.from_iterable(o.position for o in objs), np.float64, 3 * n).reshape(n, 3)
    rot = np.fromiter(chain.from_iterable(o.rotation for o in objs), np.float64, 3 * n).reshape(n, 3)
    scales = [o.scale for o in objs]
    try:                                   # all uniform: one number each
        scl = np.repeat(np.fromiter(scales, np.float64, n)[:, None], 3, axis=1)
    except (TypeError, ValueError):        # some [x, y, z]
        scl = np.array([(v,) * 3 if isinstance(v, (int, float)) else v for v in scales], np.float64).reshape(n, 3)
    kinds = tuple(map(operator.attrgetter("mesh", "material", "shading", "receive_shadows", "smooth",
                                          "point_size", "gltf_scene", "clip", "clip_speed", "clip_start",
                                          "clip_loop"), objs))
    cast = np.fromiter((o.cast_shadows for o in objs), bool, n)
    representative = dict(zip(kinds, objs))
    index = {k: i for i, k in enumerate(representative)}
    kind_index = np.fromiter(map(index.__getitem__, kinds), np.int64, n)
    for a in (pos, rot, scl, kind_index, cast):
        a.setflags(write=False)
    return ObjectTable(names=tuple(names), parents=np.asarray(parents, np.int64), kinds=kinds,
                       objects=tuple(objs), kind_keys=tuple(representative),
                       kind_objects=tuple(representative.values()), kind_index=kind_index,
                       position=pos, rotation=rot, scale=scl, cast=cast)


def collect(parsed: ParsedScene) -> ObjectTable:
    """The scene's object table, built once per parsed scene."""
    table = parsed.memo.get("objects")
    if table is None:
        table = parsed.memo["objects"] = _table(parsed.scene)
    return table


def emitters(parsed: ParsedScene) -> tuple[Emitter, ...]:
    """The scene's particle systems with their presets resolved, once per parsed scene."""
    out = parsed.memo.get("emitters")
    if out is None:
        out = ()
        if parsed.scene.particles:
            from ..particles.emitter import resolve
            out = tuple(resolve(p, i) for i, p in enumerate(parsed.scene.particles))
        parsed.memo["emitters"] = out
    return out


def frame_time(scene: m.Scene, frame: int) -> float:
    """The time of frame ``frame``: ``frame / fps`` (contract), 24 fps without ``animation``."""
    fps = scene.animation.fps if scene.animation else 24.0
    return frame / fps


def tracks_of(parsed: ParsedScene) -> tuple[tr.Compiled, ...]:
    """The scene's animation tracks as arrays, once per parsed scene."""
    out = parsed.memo.get("tracks")
    if out is None:
        out = ()
        if parsed.scene.animation is not None and parsed.scene.animation.tracks:
            from ..motion.tracks import compile_tracks
            out = compile_tracks(parsed.scene)
        parsed.memo["tracks"] = out
    return out


def frame_count(scene: m.Scene) -> int:
    """Frames in the scene's clip (1 for a still; the shots' sum for a scene with shots)."""
    if scene.shots:
        from ..composition.shot_clip import total_frames
        return total_frames(scene)
    return scene.animation.frame_count if scene.animation else 1


def _vec(v: np.ndarray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def _value(track: tr.Compiled, v: np.ndarray):
    return float(v[0]) if track.scalar else _vec(v)


def _apply_objects(table: ObjectTable, tracks: list[tuple[tr.Compiled, np.ndarray]]) -> ObjectTable:
    arrays = {"position": table.position.copy(), "rotation": table.rotation.copy(), "scale": table.scale.copy()}
    index = {n: i for i, n in enumerate(table.names)}
    for track, v in tracks:
        arrays[track.target.key][index[track.target.name]] = v
    for a in arrays.values():
        a.setflags(write=False)
    return replace(table, **arrays)


def _apply_emitter(e: Emitter, key: str, v: np.ndarray, scalar: bool) -> Emitter:
    if key == "speed":
        return replace(e, speed=(float(v[0]), float(v[0])))
    if key == "direction":
        return replace(e, direction=_vec(v / np.linalg.norm(v)))
    if key == "gravity":
        return replace(e, gravity=_vec(v))
    value: Any = float(v[0]) if scalar else _vec(v)
    update: dict[str, Any] = {key: value}
    follows = {"color": "color_end", "size": "size_end"}.get(key)
    if follows is not None and getattr(e, follows) == getattr(e, key):     # the end value defaults to it
        update[follows] = value
    return replace(e, **update)


def _fix_cones(light):
    """An animated spot whose inner cone reached its outer cone keeps a sliver of falloff."""
    if light.type == "spot" and light.inner_cone >= light.outer_cone:
        return light.model_copy(update={"inner_cone": max(0.0, light.outer_cone - 1e-3)})
    return light


def evaluate(parsed: ParsedScene, t: float, frame: int = 0) -> Instant:
    """The scene at time ``t`` (seconds): the scene's values with every track sampled at ``t``
    (``motion/tracks.py``) and the camera's rig applied (``motion/rigs.py``)."""
    scene = parsed.scene
    table = collect(parsed)
    camera, lights, materials = scene.camera, tuple(scene.lights), scene.materials
    systems = emitters(parsed)
    tracks = tracks_of(parsed)
    nodes: dict[str, dict[str, dict[str, tuple]]] = {}
    if tracks:
        from ..motion.tracks import sample
        by_kind: dict[str, list[tuple[tr.Compiled, np.ndarray]]] = {}
        for track in tracks:
            by_kind.setdefault(track.target.kind, []).append((track, sample(track, t)))
        if "objects" in by_kind:
            table = _apply_objects(table, by_kind["objects"])
        if "nodes" in by_kind:
            for track, v in by_kind["nodes"]:
                vec = _vec(v) if len(v) >= 3 else (float(v[0]),) * 3      # a uniform scale: one number
                nodes.setdefault(track.target.name, {}).setdefault(track.target.node, {})[track.target.key] = vec
        cam_update = {track.target.key: _value(track, v) for track, v in by_kind.get("camera", ())}
        rig_update = {track.target.key: _value(track, v) for track, v in by_kind.get("rig", ())}
        if rig_update and camera.rig is not None:
            cam_update["rig"] = camera.rig.model_copy(update=rig_update)
        if cam_update:
            camera = camera.model_copy(update=cam_update)
        if "lights" in by_kind:
            named = {lt.name: i for i, lt in enumerate(lights) if lt.name is not None}
            lights_list = list(lights)
            for track, v in by_kind["lights"]:
                i = named[track.target.name]
                lights_list[i] = lights_list[i].model_copy(update={track.target.key: _value(track, v)})
            lights = tuple(_fix_cones(lt) for lt in lights_list)
        if "materials" in by_kind:
            mats = dict(materials)
            for track, v in by_kind["materials"]:
                name = track.target.name
                mats[name] = mats[name].model_copy(update={track.target.key: _value(track, v)})
            materials = mats
        if "particles" in by_kind:
            named = {e.name: i for i, e in enumerate(systems)}
            sys_list = list(systems)
            for track, v in by_kind["particles"]:
                i = named[track.target.name]
                sys_list[i] = _apply_emitter(sys_list[i], track.target.key, v, track.scalar)
            systems = tuple(sys_list)
    if camera.rig is not None:
        from ..motion.rigs import camera_at
        camera = camera_at(camera, t, scene.animation, table)
    return Instant(time=t, frame=frame, output=scene.output, camera=camera, lights=lights,
                   materials=materials, ground=scene.ground, objects=table,
                   skybox=scene.skybox, fog=scene.fog, particles=systems, nodes=nodes)
