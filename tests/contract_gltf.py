"""What a glTF 2.0 renderer must show, written out in numpy straight from the glTF 2.0
specification, independently of ggl_cli: the reference the glTF tests compare renders with.

Reading:

- :func:`read` ``(path) -> Gltf``: ``.gltf`` (external, percent-encoded and ``data:`` URI
  buffers) and ``.glb``; :meth:`Gltf.accessor` decodes an accessor (byteStride, matrix
  column padding, normalized integers, sparse substitution, no bufferView = zeros).

Evaluation (spec "Animations", "Transformations", "Skins", "Morph Targets", Appendix C):

- :func:`sample` ``(gltf, animation, t) -> {(node, path): value}``: STEP, LINEAR (slerp for
  rotations), CUBICSPLINE; t clamped to each sampler's key range. :func:`clip_time` maps a
  running time to clip time (wrap or clamp); :func:`animation_duration` is the last key time.
- :func:`local_matrix`, :func:`world_matrices`: ``M = T * R * S`` (or ``node.matrix``), column
  vectors, world = parent world @ local.
- :func:`morph_weights`, :func:`morphed_positions`, :func:`skinned_positions`.
- :func:`scene_triangles`: the world-space triangles a scene draws at a clip time.

Drawing:

- :func:`silhouette`: a numpy edge-function rasteriser of world-space triangles to a boolean
  coverage image (row 0 at the top, as a PNG is stored); :func:`look_at`, :func:`perspective`,
  :func:`orthographic` build OpenGL-convention view and projection matrices.

Conventions: every matrix is an ordinary numpy (4, 4) float64 matrix acting on column vectors
(``M @ [x, y, z, 1]``); glTF stores matrices column-major, and :meth:`Gltf.accessor` and
:func:`local_matrix` undo that. Quaternions are glTF's ``(x, y, z, w)``. An "overrides" dict
is what :func:`sample` returns: ``{(node_index, path): value}`` with path one of
``"translation"``, ``"rotation"``, ``"scale"``, ``"weights"``.
"""

from __future__ import annotations

import base64
import json
import struct
from pathlib import Path
from urllib.parse import unquote

import numpy as np

# --------------------------------------------------------------------------------------------
# Reading: files, buffers, accessors
# --------------------------------------------------------------------------------------------

#: componentType -> (numpy little-endian dtype, divisor for normalized, lower clamp)
_COMPONENT = {
    5120: (np.dtype("<i1"), 127.0, -1.0),     # BYTE:           max(c / 127, -1)
    5121: (np.dtype("<u1"), 255.0, 0.0),      # UNSIGNED_BYTE:  c / 255
    5122: (np.dtype("<i2"), 32767.0, -1.0),   # SHORT:          max(c / 32767, -1)
    5123: (np.dtype("<u2"), 65535.0, 0.0),    # UNSIGNED_SHORT: c / 65535
    5125: (np.dtype("<u4"), None, None),      # UNSIGNED_INT (never normalized)
    5126: (np.dtype("<f4"), None, None),      # FLOAT
}
#: accessor type -> (columns, rows); a column is the unit that starts on a 4-byte boundary
_TYPE = {"SCALAR": (1, 1), "VEC2": (1, 2), "VEC3": (1, 3), "VEC4": (1, 4),
         "MAT2": (2, 2), "MAT3": (3, 3), "MAT4": (4, 4)}

_GLB_MAGIC = 0x46546C67    # "glTF"
_CHUNK_JSON = 0x4E4F534A   # "JSON"
_CHUNK_BIN = 0x004E4942    # "BIN\0"


class Gltf:
    """A parsed glTF asset: ``doc`` (the JSON as a dict), ``path`` and ``buffers`` (bytes).

    The ``nodes``, ``meshes``, ``accessors``, ``animations``, ``skins``, ``scenes`` properties
    are the JSON arrays (``[]`` where absent)."""

    def __init__(self, doc: dict, buffers: list[bytes], path: Path | None = None):
        self.doc = doc
        self.buffers = buffers
        self.path = path

    def _list(self, key: str) -> list:
        return self.doc.get(key, [])

    nodes = property(lambda self: self._list("nodes"))
    meshes = property(lambda self: self._list("meshes"))
    accessors = property(lambda self: self._list("accessors"))
    animations = property(lambda self: self._list("animations"))
    skins = property(lambda self: self._list("skins"))
    scenes = property(lambda self: self._list("scenes"))

    def buffer_view(self, index: int) -> bytes:
        """The bytes of bufferView ``index`` (byteOffset .. byteOffset + byteLength)."""
        bv = self.doc["bufferViews"][index]
        start = bv.get("byteOffset", 0)
        data = self.buffers[bv["buffer"]][start:start + bv["byteLength"]]
        if len(data) != bv["byteLength"]:
            raise ValueError(f"bufferView {index} runs past the end of buffer {bv['buffer']}")
        return data

    def _read_elements(self, view: int | None, offset: int, count: int, ctype: int,
                       atype: str, stride: int | None) -> np.ndarray:
        """``count`` elements as a raw (count, columns, rows) array of the component dtype."""
        dtype = _COMPONENT[ctype][0]
        cols, rows = _TYPE[atype]
        size = dtype.itemsize
        # spec, "Data Alignment": each matrix column starts on a 4-byte boundary
        col_bytes = rows * size if cols == 1 else -(-rows * size // 4) * 4
        elem_bytes = cols * col_bytes
        if view is None:
            return np.zeros((count, cols, rows), dtype)
        data = self.buffer_view(view)
        stride = stride or elem_bytes
        if count and offset + (count - 1) * stride + elem_bytes > len(data):
            raise ValueError("accessor runs past the end of its bufferView")
        out = np.empty((count, cols, rows), dtype)
        for c in range(cols):
            # one strided view per column: element i, column c starts at offset + i*stride + c*col_bytes
            out[:, c, :] = np.ndarray((count, rows), dtype, buffer=data,
                                      offset=offset + c * col_bytes, strides=(stride, size))
        return out

    def accessor(self, index: int) -> np.ndarray:
        """Accessor ``index`` decoded: float64 for FLOAT and normalized integers, int64 for
        the other integers. Shape ``(count,)`` for SCALAR, ``(count, n)`` for VECn and
        ``(count, n, n)`` for MATn (``m[i, row, col]``, i.e. column-major storage undone)."""
        acc = self.accessors[index]
        ctype, atype, count = acc["componentType"], acc["type"], acc["count"]
        view = acc.get("bufferView")
        stride = self.doc["bufferViews"][view].get("byteStride") if view is not None else None
        raw = self._read_elements(view, acc.get("byteOffset", 0), count, ctype, atype, stride)
        sparse = acc.get("sparse")
        if sparse:
            raw = raw.copy()
            ind, val = sparse["indices"], sparse["values"]
            n = sparse["count"]
            idx = self._read_elements(ind["bufferView"], ind.get("byteOffset", 0), n,
                                      ind["componentType"], "SCALAR", None).reshape(n)
            vals = self._read_elements(val["bufferView"], val.get("byteOffset", 0), n,
                                       ctype, atype, None)
            raw[idx.astype(np.int64)] = vals
        _, divisor, low = _COMPONENT[ctype]
        if ctype == 5126:
            out = raw.astype(np.float64)
        elif acc.get("normalized", False):
            if divisor is None:
                raise ValueError("UNSIGNED_INT accessors cannot be normalized")
            out = np.maximum(raw.astype(np.float64) / divisor, low)
        else:
            out = raw.astype(np.int64)
        cols, rows = _TYPE[atype]
        if cols == 1:
            return out.reshape(count) if rows == 1 else out.reshape(count, rows)
        return np.swapaxes(out, 1, 2)   # stored [column][row] -> m[row, col]


def _load_uri(uri: str, base: Path) -> bytes:
    if uri.startswith("data:"):
        header, _, payload = uri.partition(",")
        if not header.endswith(";base64"):
            return unquote(payload).encode("latin-1")
        return base64.b64decode(payload)
    return (base / unquote(uri)).read_bytes()


def read(path) -> Gltf:
    """Read a ``.gltf`` (JSON with external or ``data:`` URI buffers) or ``.glb`` file."""
    path = Path(path)
    raw = path.read_bytes()
    glb_bin = None
    if raw[:4] == b"glTF":
        magic, version, length = struct.unpack_from("<III", raw, 0)
        if magic != _GLB_MAGIC or version != 2:
            raise ValueError(f"{path}: not a glTF 2.0 GLB")
        doc, pos = None, 12
        while pos + 8 <= min(length, len(raw)):
            chunk_len, chunk_type = struct.unpack_from("<II", raw, pos)
            chunk = raw[pos + 8:pos + 8 + chunk_len]
            if chunk_type == _CHUNK_JSON and doc is None:
                doc = json.loads(chunk.decode("utf-8"))
            elif chunk_type == _CHUNK_BIN and glb_bin is None:
                glb_bin = chunk
            pos += 8 + chunk_len   # chunks are padded to 4 bytes, chunk_len includes the padding
        if doc is None:
            raise ValueError(f"{path}: GLB without a JSON chunk")
    else:
        doc = json.loads(raw.decode("utf-8"))
    buffers = []
    for i, buf in enumerate(doc.get("buffers", [])):
        if "uri" in buf:
            data = _load_uri(buf["uri"], path.parent)
        elif i == 0 and glb_bin is not None:
            data = glb_bin
        else:
            raise ValueError(f"{path}: buffer {i} has no uri and no GLB BIN chunk")
        if len(data) < buf["byteLength"]:
            raise ValueError(f"{path}: buffer {i} is shorter than its byteLength")
        buffers.append(data[:buf["byteLength"]])
    return Gltf(doc, buffers, path)


# --------------------------------------------------------------------------------------------
# Animation (spec "Animations" and Appendix C "Interpolation")
# --------------------------------------------------------------------------------------------

def clip_time(t: float, duration: float, loop: bool = True) -> float:
    """Clip time for running time ``t``: ``t mod duration`` when looping, else ``t`` clamped
    to ``[0, duration]``. A zero duration gives 0."""
    if duration <= 0:
        return 0.0
    if loop:
        return float(np.mod(t, duration))
    return float(min(max(t, 0.0), duration))


def animation_duration(gltf: Gltf, animation: int) -> float:
    """The animation's length: the largest last key time over its samplers."""
    return max(float(gltf.accessor(s["input"])[-1]) for s in gltf.animations[animation]["samplers"])


def quat_normalize(q) -> np.ndarray:
    q = np.asarray(q, np.float64)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def slerp(q0, q1, s: float) -> np.ndarray:
    """Spherical interpolation of unit quaternions (x, y, z, w) along the shorter arc
    (Appendix C), normalized."""
    q0, q1 = np.asarray(q0, np.float64), np.asarray(q1, np.float64)
    d = float(np.dot(q0, q1))
    if d < 0.0:          # the shorter arc: q and -q are the same rotation
        q1, d = -q1, -d
    if d > 0.9995:       # nearly parallel: linear, then normalized
        return quat_normalize((1.0 - s) * q0 + s * q1)
    theta0 = np.arccos(min(d, 1.0))
    theta = s * theta0
    a = np.sin(theta0 - theta) / np.sin(theta0)
    b = np.sin(theta) / np.sin(theta0)
    return quat_normalize(a * q0 + b * q1)


def sample_sampler(gltf: Gltf, sampler: dict, path: str, t: float) -> np.ndarray:
    """One animation sampler's value at time ``t`` (clamped to its first..last key).

    Shapes: (3,) translation / scale, (4,) rotation (unit, x y z w), (N,) weights."""
    times = gltf.accessor(sampler["input"]).astype(np.float64).reshape(-1)
    interp = sampler.get("interpolation", "LINEAR")
    out = gltf.accessor(sampler["output"]).astype(np.float64)
    n = len(times)
    per_key = 3 if interp == "CUBICSPLINE" else 1
    out = out.reshape(n, per_key, -1)     # weights: N values per key (times 3 for cubic)
    if interp == "CUBICSPLINE":
        in_tan, values, out_tan = out[:, 0], out[:, 1], out[:, 2]
    else:
        values = out[:, 0]
    rotation = path == "rotation"
    t = min(max(float(t), times[0]), times[-1])
    if n == 1:
        v = values[0]
        return quat_normalize(v) if rotation else v.copy()
    if interp == "STEP":
        k = int(np.searchsorted(times, t, side="right")) - 1
        v = values[min(max(k, 0), n - 1)]
        return quat_normalize(v) if rotation else v.copy()
    k = min(max(int(np.searchsorted(times, t, side="right")) - 1, 0), n - 2)
    td = times[k + 1] - times[k]
    s = (t - times[k]) / td if td > 0 else 0.0
    if interp == "LINEAR":
        if rotation:
            return slerp(values[k], values[k + 1], s)
        return (1.0 - s) * values[k] + s * values[k + 1]
    if interp == "CUBICSPLINE":
        s2, s3 = s * s, s * s * s
        v = ((2 * s3 - 3 * s2 + 1) * values[k] + (s3 - 2 * s2 + s) * td * out_tan[k]
             + (-2 * s3 + 3 * s2) * values[k + 1] + (s3 - s2) * td * in_tan[k + 1])
        return quat_normalize(v) if rotation else v
    raise ValueError(f"unknown interpolation {interp!r}")


def sample(gltf: Gltf, animation: int, t: float) -> dict[tuple[int, str], np.ndarray]:
    """Every channel of animation ``animation`` at clip time ``t``:
    ``{(node, path): value}`` (channels without a target node are skipped)."""
    anim = gltf.animations[animation]
    result = {}
    for ch in anim["channels"]:
        target = ch["target"]
        if "node" not in target:
            continue
        path = target["path"]
        if path not in ("translation", "rotation", "scale", "weights"):
            continue
        result[(target["node"], path)] = sample_sampler(gltf, anim["samplers"][ch["sampler"]], path, t)
    return result


# --------------------------------------------------------------------------------------------
# Transforms (spec "Transformations")
# --------------------------------------------------------------------------------------------

def quat_to_matrix(q) -> np.ndarray:
    """(3, 3) rotation matrix of quaternion (x, y, z, w) (normalized first)."""
    x, y, z, w = quat_normalize(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def trs_matrix(translation=(0, 0, 0), rotation=(0, 0, 0, 1), scale=(1, 1, 1)) -> np.ndarray:
    """``T * R * S`` as a (4, 4) matrix."""
    m = np.eye(4)
    m[:3, :3] = quat_to_matrix(rotation) * np.asarray(scale, np.float64)[None, :]
    m[:3, 3] = translation
    return m


def local_matrix(node: dict, overrides: dict[str, np.ndarray] | None = None) -> np.ndarray:
    """A node's local matrix: ``node["matrix"]`` (column-major) when present, else
    ``T * R * S`` from the node's properties with ``overrides`` (``{path: value}`` for THIS
    node, e.g. ``{"rotation": q}``) replacing them. A node with a matrix cannot be animated
    (spec): overrides of its TRS raise ValueError."""
    overrides = overrides or {}
    trs = {k: v for k, v in overrides.items() if k in ("translation", "rotation", "scale")}
    if "matrix" in node:
        if trs:
            raise ValueError("a node with a matrix cannot be the target of a TRS animation")
        return np.asarray(node["matrix"], np.float64).reshape(4, 4).T
    return trs_matrix(trs.get("translation", node.get("translation", (0, 0, 0))),
                      trs.get("rotation", node.get("rotation", (0, 0, 0, 1))),
                      trs.get("scale", node.get("scale", (1, 1, 1))))


def _node_overrides(overrides, node: int) -> dict[str, np.ndarray]:
    if not overrides:
        return {}
    return {path: v for (n, path), v in overrides.items() if n == node}


def default_scene(gltf: Gltf, scene: int | None = None) -> int:
    """``scene`` if given, else the file's ``scene``, else 0."""
    return gltf.doc.get("scene", 0) if scene is None else scene


def world_matrices(gltf: Gltf, scene: int | None = None,
                   overrides: dict[tuple[int, str], np.ndarray] | None = None) -> dict[int, np.ndarray]:
    """``{node: world matrix}`` for every node of the scene (default: the file's default
    scene); world = parent world @ local; ``overrides`` as :func:`sample` returns."""
    nodes = gltf.nodes
    world: dict[int, np.ndarray] = {}
    stack = [(root, np.eye(4)) for root in gltf.scenes[default_scene(gltf, scene)].get("nodes", [])]
    while stack:
        index, parent = stack.pop()
        if index in world:
            raise ValueError(f"node {index} is reached twice: the node hierarchy is not a forest")
        node = nodes[index]
        world[index] = parent @ local_matrix(node, _node_overrides(overrides, index))
        stack.extend((child, world[index]) for child in node.get("children", []))
    return world


# --------------------------------------------------------------------------------------------
# Morph targets and skins (spec "Morph Targets", "Skins")
# --------------------------------------------------------------------------------------------

def morph_weights(gltf: Gltf, node: int,
                  overrides: dict[tuple[int, str], np.ndarray] | None = None) -> np.ndarray:
    """The morph weights a node's mesh is drawn with: the animation's ``weights`` channel
    (in ``overrides``), else ``node.weights``, else ``mesh.weights``, else zeros."""
    n = gltf.nodes[node]
    mesh = gltf.meshes[n["mesh"]]
    count = max((len(p.get("targets", [])) for p in mesh["primitives"]), default=0)
    if overrides and (node, "weights") in overrides:
        w = overrides[(node, "weights")]
    elif "weights" in n:
        w = n["weights"]
    elif "weights" in mesh:
        w = mesh["weights"]
    else:
        w = np.zeros(count)
    return np.asarray(w, np.float64).reshape(-1)


def morphed_positions(gltf: Gltf, mesh: int, primitive: int = 0, weights=None) -> np.ndarray:
    """``POSITION + sum_i weights[i] * targets[i].POSITION`` (targets without POSITION add
    nothing; ``weights`` None = all zero), (N, 3) float64."""
    prim = gltf.meshes[mesh]["primitives"][primitive]
    pos = gltf.accessor(prim["attributes"]["POSITION"]).copy()
    if weights is None:
        return pos
    weights = np.asarray(weights, np.float64).reshape(-1)
    for w, target in zip(weights, prim.get("targets", [])):
        if w != 0.0 and "POSITION" in target:
            pos += w * gltf.accessor(target["POSITION"])
    return pos


def joint_matrices(gltf: Gltf, skin: int, world: dict[int, np.ndarray]) -> np.ndarray:
    """(J, 4, 4): ``world[joint_j] @ inverseBindMatrix_j`` (identity where the skin has no
    inverseBindMatrices)."""
    sk = gltf.skins[skin]
    joints = sk["joints"]
    if "inverseBindMatrices" in sk:
        ibm = gltf.accessor(sk["inverseBindMatrices"])
    else:
        ibm = np.broadcast_to(np.eye(4), (len(joints), 4, 4))
    return np.stack([world[j] @ ibm[i] for i, j in enumerate(joints)])


def skin_weights(gltf: Gltf, prim: dict) -> tuple[np.ndarray, np.ndarray]:
    """(joints (N, 4k) int64, weights (N, 4k) float64) over JOINTS_0/WEIGHTS_0, _1, ..."""
    attrs = prim["attributes"]
    js, ws, i = [], [], 0
    while f"JOINTS_{i}" in attrs and f"WEIGHTS_{i}" in attrs:
        js.append(gltf.accessor(attrs[f"JOINTS_{i}"]).astype(np.int64))
        ws.append(gltf.accessor(attrs[f"WEIGHTS_{i}"]).astype(np.float64))
        i += 1
    if not js:
        raise ValueError("a skinned primitive needs JOINTS_0 and WEIGHTS_0")
    return np.concatenate(js, axis=1), np.concatenate(ws, axis=1)


def skinned_positions(gltf: Gltf, mesh_node: int, world: dict[int, np.ndarray], primitive: int = 0,
                      positions: np.ndarray | None = None) -> np.ndarray:
    """World-space (N, 3) positions of a skinned node's primitive:
    ``sum_i w_i * (world[joint_{j_i}] @ inverseBind_{j_i}) @ [p, 1]`` (the skinned node's own
    transform is ignored, as the spec says). ``positions`` (e.g. :func:`morphed_positions`)
    replaces the primitive's POSITION. The homogeneous coordinate is dropped, not divided by
    (weights sum to 1 in a valid file)."""
    n = gltf.nodes[mesh_node]
    prim = gltf.meshes[n["mesh"]]["primitives"][primitive]
    if positions is None:
        positions = gltf.accessor(prim["attributes"]["POSITION"])
    jm = joint_matrices(gltf, n["skin"], world)
    joints, weights = skin_weights(gltf, prim)
    skin = np.einsum("nk,nkij->nij", weights, jm[joints])             # (N, 4, 4)
    p = np.concatenate([positions, np.ones((len(positions), 1))], axis=1)
    return np.einsum("nij,nj->ni", skin, p)[:, :3]


# --------------------------------------------------------------------------------------------
# The triangles a scene draws
# --------------------------------------------------------------------------------------------

TRIANGLE_MODES = (4, 5, 6)   # TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN


def triangle_indices(mode: int, indices: np.ndarray) -> np.ndarray:
    """(T, 3) vertex indices of a triangle primitive (spec "Meshes", topology):
    TRIANGLES ``(3i, 3i+1, 3i+2)``; TRIANGLE_STRIP ``(i, i+1+i%2, i+2-i%2)``;
    TRIANGLE_FAN ``(i+1, i+2, 0)``. Other modes give no triangles."""
    idx = np.asarray(indices, np.int64).reshape(-1)
    n = len(idx)
    if mode == 4:
        return idx[:n - n % 3].reshape(-1, 3)
    if mode in (5, 6) and n >= 3:
        i = np.arange(n - 2)
        if mode == 5:
            return np.stack([idx[i], idx[i + 1 + i % 2], idx[i + 2 - i % 2]], axis=1)
        return np.stack([idx[i + 1], idx[i + 2], np.full(n - 2, idx[0])], axis=1)
    return np.zeros((0, 3), np.int64)


def instance_matrices(gltf: Gltf, node: int) -> np.ndarray | None:
    """(I, 4, 4) EXT_mesh_gpu_instancing ``T * R * S`` per instance, or None."""
    ext = gltf.nodes[node].get("extensions", {}).get("EXT_mesh_gpu_instancing")
    if not ext:
        return None
    attrs = ext.get("attributes", {})
    cols = {k: gltf.accessor(attrs[k]) for k in ("TRANSLATION", "ROTATION", "SCALE") if k in attrs}
    if not cols:
        return None
    count = len(next(iter(cols.values())))
    t = cols.get("TRANSLATION", np.zeros((count, 3)))
    r = cols.get("ROTATION", np.tile([0.0, 0.0, 0.0, 1.0], (count, 1)))
    s = cols.get("SCALE", np.ones((count, 3)))
    return np.stack([trs_matrix(t[i], r[i], s[i]) for i in range(count)])


def _apply(m: np.ndarray, p: np.ndarray) -> np.ndarray:
    return p @ m[:3, :3].T + m[:3, 3]


def scene_triangles(gltf: Gltf, t: float | None = None, animation: int | None = None,
                    scene: int | None = None) -> np.ndarray:
    """(T, 3, 3) float64 world-space triangles of every triangle primitive (modes 4, 5, 6)
    the scene draws at clip time ``t`` of ``animation`` (default 0 when the file has
    animations; ``t`` None = no animation, the nodes' own properties). Morph targets are
    applied, then the skin (skinned nodes: world-space joints, the node's own transform
    ignored), else the node's world matrix; EXT_mesh_gpu_instancing instances are expanded
    (``world @ instance``; on a skinned node the instances are applied to the skinned
    world-space positions, a combination the extension leaves undefined and nothing checks).
    Skin joints must be nodes of the drawn scene."""
    overrides = {}
    if t is not None and gltf.animations:
        overrides = sample(gltf, 0 if animation is None else animation, t)
    world = world_matrices(gltf, scene, overrides)
    tris = []
    for index in sorted(world):
        node = gltf.nodes[index]
        if "mesh" not in node:
            continue
        mesh = gltf.meshes[node["mesh"]]
        weights = morph_weights(gltf, index, overrides)
        instances = instance_matrices(gltf, index)
        for pi, prim in enumerate(mesh["primitives"]):
            mode = prim.get("mode", 4)
            if mode not in TRIANGLE_MODES:
                continue
            pos = morphed_positions(gltf, node["mesh"], pi, weights if prim.get("targets") else None)
            if "indices" in prim:
                idx = gltf.accessor(prim["indices"])
            else:
                idx = np.arange(len(pos))
            faces = triangle_indices(mode, idx)
            if "skin" in node:
                local = skinned_positions(gltf, index, world, pi, pos)
                mats = [np.eye(4)] if instances is None else list(instances)
            else:
                local = pos
                mats = [world[index]] if instances is None else [world[index] @ m for m in instances]
            tris.extend(_apply(m, local)[faces] for m in mats)
    if not tris:
        return np.zeros((0, 3, 3))
    return np.concatenate(tris, axis=0)


# --------------------------------------------------------------------------------------------
# Cameras and an independent silhouette rasteriser
# --------------------------------------------------------------------------------------------

def look_at(eye, target, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    """OpenGL ``gluLookAt`` view matrix: the camera at ``eye`` looks down -Z at ``target``."""
    eye, target, up = (np.asarray(v, np.float64) for v in (eye, target, up))
    f = target - eye
    f /= np.linalg.norm(f)
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def perspective(fovy_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """OpenGL ``gluPerspective`` projection (NDC z in [-1, 1])."""
    f = 1.0 / np.tan(np.radians(fovy_deg) / 2.0)
    return np.array([[f / aspect, 0, 0, 0],
                     [0, f, 0, 0],
                     [0, 0, (far + near) / (near - far), 2 * far * near / (near - far)],
                     [0, 0, -1, 0]], np.float64)


def orthographic(xmag: float, ymag: float, near: float, far: float) -> np.ndarray:
    """glTF orthographic camera projection (``xmag``, ``ymag`` half-extents)."""
    return np.array([[1 / xmag, 0, 0, 0],
                     [0, 1 / ymag, 0, 0],
                     [0, 0, 2 / (near - far), (far + near) / (near - far)],
                     [0, 0, 0, 1]], np.float64)


def project(points_world, view, projection, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """``(pixel xyz (..., 3), clip w (...))``: pixel x to the right from the left edge, y down
    from the TOP edge (row 0 = top, as a PNG), both in pixel units (centres at i + 0.5);
    z is NDC depth in [-1, 1]."""
    p = np.asarray(points_world, np.float64)
    ph = np.concatenate([p, np.ones(p.shape[:-1] + (1,))], axis=-1)
    clip = ph @ (np.asarray(projection, np.float64) @ np.asarray(view, np.float64)).T
    w = clip[..., 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        ndc = clip[..., :3] / w[..., None]
    px = np.stack([(ndc[..., 0] + 1.0) * 0.5 * width,
                   (1.0 - ndc[..., 1]) * 0.5 * height,
                   ndc[..., 2]], axis=-1)
    return px, w


def silhouette(triangles_world, view, projection, width: int, height: int) -> np.ndarray:
    """(height, width) bool: pixels whose centre lies inside (edges included) any of the
    (T, 3, 3) world-space triangles, either winding, with NDC depth in [-1, 1]. Triangles
    with a vertex in front of the near plane (or behind the eye) are dropped, not clipped."""
    img = np.zeros((height, width), bool)
    tris = np.asarray(triangles_world, np.float64).reshape(-1, 3, 3)
    if not len(tris):
        return img
    px, w = project(tris, view, projection, width, height)
    ok = np.all(w > 1e-12, axis=1) & np.all(px[..., 2] >= -1.0, axis=1)
    px = px[ok]
    x, y, z = px[..., 0], px[..., 1], px[..., 2]
    area = (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0])
    # pixel-centre bounding boxes, clipped to the image: columns i with x0 <= i + 0.5 <= x1
    x0 = np.clip(np.ceil(x.min(1) - 0.5), 0, width).astype(np.int64)
    x1 = np.clip(np.floor(x.max(1) - 0.5), -1, width - 1).astype(np.int64)
    y0 = np.clip(np.ceil(y.min(1) - 0.5), 0, height).astype(np.int64)
    y1 = np.clip(np.floor(y.max(1) - 0.5), -1, height - 1).astype(np.int64)
    keep = (np.abs(area) > 1e-12) & (x1 >= x0) & (y1 >= y0)
    x, y, z, area, x0, x1, y0, y1 = (a[keep] for a in (x, y, z, area, x0, x1, y0, y1))
    # batch triangles of similar bounding-box size: one (n, S, S) grid of pixel centres each
    size = np.maximum(x1 - x0, y1 - y0) + 1
    bucket = np.ceil(np.log2(size)).astype(np.int64)
    for b in np.unique(bucket):
        s = int(2 ** b)
        sel = np.nonzero(bucket == b)[0]
        chunk = max(1, (1 << 22) // (s * s))
        for c in range(0, len(sel), chunk):
            i = sel[c:c + chunk]
            gx = x0[i, None, None] + np.arange(s)[None, None, :]
            gy = y0[i, None, None] + np.arange(s)[None, :, None]
            cx, cy = gx + 0.5, gy + 0.5
            inside = (gx <= x1[i, None, None]) & (gy <= y1[i, None, None])
            sign = np.sign(area[i])[:, None, None]
            bary = []
            for a, bb in ((1, 2), (2, 0), (0, 1)):
                # edge a -> bb; the barycentric weight of the opposite vertex, times the area
                e = ((x[i, bb] - x[i, a])[:, None, None] * (cy - y[i, a][:, None, None])
                     - (y[i, bb] - y[i, a])[:, None, None] * (cx - x[i, a][:, None, None]))
                e = e * sign
                inside &= e >= 0
                bary.append(e)
            depth = sum(bw * z[i, k][:, None, None] for k, bw in enumerate(bary)) / np.abs(area[i])[:, None, None]
            inside &= (depth >= -1.0) & (depth <= 1.0)
            n_idx, r_idx, c_idx = np.nonzero(inside)
            img[y0[i][n_idx] + r_idx, x0[i][n_idx] + c_idx] = True
    return img
