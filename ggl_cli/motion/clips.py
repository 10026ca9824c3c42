"""glTF animations (CONTRACT.md "Model files"): a clip's value at a time, and a model's pose.

- :func:`clip_time`: the object's ``clip_start + clip_speed * t``, wrapped at the clip's end
  (its samplers' largest key time) with ``clip_loop``, else held at the ends.
- :func:`sample`: one sampler at clip time ``t`` as the glTF specification defines it: before
  the first key the first value, after the last the last; ``STEP`` holds a key's value;
  ``LINEAR`` interpolates (rotations: spherical, the shorter arc, normalised); ``CUBICSPLINE``
  is the Hermite spline of the keys' values and in/out tangents, the tangents scaled by the
  key interval (rotations normalised).
- :func:`pose`: every node's local matrix and morph weights with a clip applied, then the
  world matrices of a scene's nodes (parents before children, no recursion: a 100,000-deep
  chain is fine).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..assets.gltf.document import Animation, AnimationSampler, Document, Node


def clip_time(t: float, duration: float, loop: bool) -> float:
    if duration <= 0.0:
        return 0.0
    if loop:
        return float(t % duration)
    return float(min(max(t, 0.0), duration))


def _normalize(q: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(q))
    return q / n if n > 0 else np.array([0.0, 0.0, 0.0, 1.0])


def _slerp(a: np.ndarray, b: np.ndarray, u: float) -> np.ndarray:
    a = _normalize(a)
    b = _normalize(b)
    d = float(np.dot(a, b))
    if d < 0.0:                      # the shorter arc
        b, d = -b, -d
    if d > 0.9995:                   # nearly equal: linear, normalised
        return _normalize(a + u * (b - a))
    theta = np.arccos(min(d, 1.0))
    s = np.sin(theta)
    return (np.sin((1.0 - u) * theta) / s) * a + (np.sin(u * theta) / s) * b


def sample(s: AnimationSampler, t: float, rotation: bool = False) -> np.ndarray:
    """The sampler's value at time ``t`` (float64, the output's components)."""
    times = s.input
    out = s.output.astype(np.float64)
    k = len(times)
    cubic = s.interpolation == "CUBICSPLINE"

    def value(i: int) -> np.ndarray:
        return out[3 * i + 1] if cubic else out[i]

    if k == 1 or t <= float(times[0]):
        v = value(0)
    elif t >= float(times[-1]):
        v = value(k - 1)
    else:
        i = int(np.searchsorted(times, t, side="right")) - 1
        t0, t1 = float(times[i]), float(times[i + 1])
        dt = t1 - t0
        u = (t - t0) / dt if dt > 0 else 0.0
        if s.interpolation == "STEP":
            v = value(i)
        elif cubic:
            p0, m0 = out[3 * i + 1], out[3 * i + 2] * dt          # value, out-tangent of key i
            p1, m1 = out[3 * (i + 1) + 1], out[3 * (i + 1)] * dt  # value, in-tangent of key i + 1
            u2, u3 = u * u, u * u * u
            v = ((2 * u3 - 3 * u2 + 1) * p0 + (u3 - 2 * u2 + u) * m0
                 + (-2 * u3 + 3 * u2) * p1 + (u3 - u2) * m1)
        elif rotation:
            return _slerp(out[i], out[i + 1], u)
        else:
            v = (1.0 - u) * out[i] + u * out[i + 1]
    return _normalize(v) if rotation else v


def trs_matrix(t, r, s) -> np.ndarray:
    """(4, 4) T * R * S from a translation, a unit quaternion (x, y, z, w) and a scale."""
    x, y, z, w = (float(c) for c in r)
    rot = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    m = np.eye(4)
    m[:3, :3] = rot * np.asarray(s, np.float64)[None, :]
    m[:3, 3] = t
    return m


def local_matrix(node: Node, trs: dict[str, np.ndarray] | None = None) -> np.ndarray:
    """A node's local matrix: its ``matrix``, or T * R * S with animated parts replacing its own."""
    if node.matrix is not None and not trs:
        return np.asarray(node.matrix, np.float64)
    trs = trs or {}
    return trs_matrix(trs.get("translation", node.translation), trs.get("rotation", node.rotation),
                      trs.get("scale", node.scale))


def find_clip(doc: Document, clip: str | int) -> int | None:
    """The index of animation ``clip`` (a name, or an index as an int), None if there is none."""
    if isinstance(clip, int):
        return clip if 0 <= clip < len(doc.animations) else None
    for i, a in enumerate(doc.animations):
        if a.name == clip:
            return i
    return None


def animated(anim: Animation, t: float) -> dict[int, dict[str, np.ndarray]]:
    """node -> {path: value} of ``anim`` at clip time ``t``."""
    out: dict[int, dict[str, np.ndarray]] = {}
    for ch in anim.channels:
        s = anim.samplers[ch.sampler]
        out.setdefault(ch.node, {})[ch.path] = sample(s, t, rotation=ch.path == "rotation")
    return out


@dataclass(frozen=True, eq=False)
class Pose:
    """A model at one instant, in the file's space."""

    order: tuple[int, ...]          # the scene's nodes, parents before children
    world: np.ndarray               # (nodes, 4, 4) float64 world matrices (rows of undrawn nodes: identity)
    weights: dict[int, np.ndarray]  # mesh node -> its morph weights at this instant (animated or the file's)


def scene_roots(doc: Document, scene: int | None) -> tuple[int, ...]:
    """The root nodes of scene ``scene`` (None: the default; a file without scenes: every root)."""
    if scene is None:
        scene = doc.scene
    if 0 <= scene < len(doc.scenes):
        return doc.scenes[scene]
    return tuple(i for i, p in enumerate(doc.parents) if p < 0)


def pose(doc: Document, roots: tuple[int, ...], values: dict[int, dict[str, np.ndarray]] | None = None,
         overrides: dict[int, np.ndarray] | None = None) -> Pose:
    """World matrices and morph weights of the nodes under ``roots``; ``values`` are animated
    TRS / weights per node (:func:`animated`), ``overrides`` replace nodes' local matrices."""
    values = values or {}
    overrides = overrides or {}
    n = len(doc.nodes)
    world = np.zeros((n, 4, 4))
    world[:] = np.eye(4)
    order: list[int] = []
    stack = [(r, -1) for r in reversed(roots)]
    while stack:
        i, parent = stack.pop()
        node = doc.nodes[i]
        local = overrides.get(i)
        if local is None:
            local = local_matrix(node, {k: v for k, v in values.get(i, {}).items() if k != "weights"})
        world[i] = local if parent < 0 else world[parent] @ local
        order.append(i)
        stack.extend((c, i) for c in reversed(node.children))
    weights: dict[int, np.ndarray] = {}
    for i in order:
        node = doc.nodes[i]
        if node.mesh is None:
            continue
        animated_w = values.get(i, {}).get("weights")
        w = animated_w if animated_w is not None else (
            node.weights if node.weights is not None else doc.meshes[node.mesh].weights)
        if w is not None and len(w):
            weights[i] = np.asarray(w, np.float64)
    return Pose(order=tuple(order), world=world, weights=weights)
