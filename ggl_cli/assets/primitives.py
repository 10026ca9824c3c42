"""Built-in meshes generated in numpy: cube (edge 1), sphere (radius 0.5), plane (1 x 1 in XZ,
normal +Y), quad (1 x 1 in XY, normal +Z), cylinder, cone and torus; all centred on the origin.

Winding is counter-clockwise seen from outside. UV (0, 0) is the bottom-left of the image.
"""

from __future__ import annotations

import numpy as np

from .meshdata import MeshData, MeshGroup


def _mesh(name: str, pos, nrm, uv, idx) -> MeshData:
    idx = np.asarray(idx, np.int64).reshape(-1, 3)
    p = np.asarray(pos, np.float64)[idx]
    area = np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    idx = idx[area > 1e-12].astype(np.uint32)   # no degenerate triangles (poles, apex)
    return MeshData(positions=np.ascontiguousarray(pos, np.float32),
                    normals=np.ascontiguousarray(nrm, np.float32),
                    uvs=np.ascontiguousarray(uv, np.float32), indices=idx,
                    groups=(MeshGroup(None, 0, len(idx)),), source=f"builtin:{name}")


def cube() -> MeshData:
    faces = [  # normal, u axis, v axis
        ((1, 0, 0), (0, 0, -1), (0, 1, 0)),
        ((-1, 0, 0), (0, 0, 1), (0, 1, 0)),
        ((0, 1, 0), (1, 0, 0), (0, 0, -1)),
        ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
        ((0, 0, 1), (1, 0, 0), (0, 1, 0)),
        ((0, 0, -1), (-1, 0, 0), (0, 1, 0)),
    ]
    pos, nrm, uv, idx = [], [], [], []
    for f, axes in enumerate(faces):
        n, u, v = (np.array(a, np.float64) for a in axes)
        for su, sv in ((0, 0), (1, 0), (1, 1), (0, 1)):
            pos.append(0.5 * n + (su - 0.5) * u + (sv - 0.5) * v)
            nrm.append(n)
            uv.append((su, sv))
        b = 4 * f
        idx += [b, b + 1, b + 2, b, b + 2, b + 3]
    return _mesh("cube", pos, nrm, uv, idx)


def _grid_indices(rows: int, cols: int) -> np.ndarray:
    """Two CCW triangles per cell of a (rows+1) x (cols+1) vertex grid laid out row-major."""
    r, c = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    a = (r * (cols + 1) + c).ravel()
    b = a + 1
    d = a + (cols + 1)
    e = d + 1
    return np.stack([a, d, e, a, e, b], axis=1).reshape(-1, 3)


def sphere(segments: int = 64, rings: int = 32) -> MeshData:
    theta = np.linspace(0.0, np.pi, rings + 1)            # from +Y (top) down
    phi = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    n = np.stack([np.sin(t) * np.sin(p), np.cos(t), np.sin(t) * np.cos(p)], axis=-1).reshape(-1, 3)
    uv = np.stack([p / (2 * np.pi), 1.0 - t / np.pi], axis=-1).reshape(-1, 2)
    idx = _grid_indices(rings, segments)
    return _mesh("sphere", n * 0.5, n, uv, idx)


def plane(subdivisions: int = 1) -> MeshData:
    s = np.linspace(-0.5, 0.5, subdivisions + 1)
    z, x = np.meshgrid(s, s, indexing="ij")
    pos = np.stack([x, np.zeros_like(x), z], axis=-1).reshape(-1, 3)
    nrm = np.tile([0.0, 1.0, 0.0], (len(pos), 1))
    uv = np.stack([pos[:, 0] + 0.5, 0.5 - pos[:, 2]], axis=-1)
    idx = _grid_indices(subdivisions, subdivisions)
    # rows go from z=+0.5 to z=-0.5; make triangles face +Y (CCW seen from above)
    tri = pos[idx]
    ny = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])[:, 1]
    idx[ny < 0] = idx[ny < 0][:, ::-1]
    return _mesh("plane", pos, nrm, uv, idx)


def quad() -> MeshData:
    pos = [(-0.5, -0.5, 0), (0.5, -0.5, 0), (0.5, 0.5, 0), (-0.5, 0.5, 0)]
    return _mesh("quad", pos, [(0, 0, 1)] * 4, [(0, 0), (1, 0), (1, 1), (0, 1)], [0, 1, 2, 0, 2, 3])


def cylinder(segments: int = 48, cone: bool = False) -> MeshData:
    name = "cone" if cone else "cylinder"
    a = np.linspace(0.0, 2 * np.pi, segments + 1)
    ca, sa = np.cos(a), np.sin(a)
    top_r = 0.0 if cone else 0.5
    slope = 0.5 / 1.0 if cone else 0.0       # normal tilt of a cone of radius 0.5, height 1
    side_n = np.stack([sa, np.full_like(a, slope), ca], axis=-1)
    side_n /= np.linalg.norm(side_n, axis=1, keepdims=True)
    bottom = np.stack([0.5 * sa, np.full_like(a, -0.5), 0.5 * ca], axis=-1)
    top = np.stack([top_r * sa, np.full_like(a, 0.5), top_r * ca], axis=-1)
    pos = [bottom, top]
    nrm = [side_n, side_n]
    uv = [np.stack([a / (2 * np.pi), np.zeros_like(a)], -1), np.stack([a / (2 * np.pi), np.ones_like(a)], -1)]
    n = segments + 1
    i = np.arange(segments)
    idx = [np.stack([i, i + 1, n + i + 1, i, n + i + 1, n + i], axis=1).reshape(-1, 3)]
    base = 2 * n
    caps = [(-0.5, -1.0, 0.5)] + ([] if cone else [(0.5, 1.0, 0.5)])
    for y, ny, r in caps:
        ring = np.stack([r * sa, np.full_like(a, y), r * ca], axis=-1)
        centre = np.array([[0.0, y, 0.0]])
        pos += [ring, centre]
        nrm += [np.tile([0, ny, 0], (n + 1, 1))]
        uv += [np.stack([0.5 + 0.5 * sa, 0.5 + 0.5 * ca], -1), np.array([[0.5, 0.5]])]
        c = base + n
        tri = np.stack([np.full(segments, c), base + i + 1, base + i], axis=1) if ny < 0 else \
            np.stack([np.full(segments, c), base + i, base + i + 1], axis=1)
        idx.append(tri)
        base += n + 1
    return _mesh(name, np.concatenate(pos), np.concatenate(nrm), np.concatenate(uv), np.concatenate(idx))


def torus(segments: int = 64, sides: int = 24, major: float = 0.35, minor: float = 0.15) -> MeshData:
    u = np.linspace(0, 2 * np.pi, segments + 1)
    v = np.linspace(0, 2 * np.pi, sides + 1)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    centre = np.stack([np.sin(uu) * major, np.zeros_like(uu), np.cos(uu) * major], -1)
    n = np.stack([np.sin(uu) * np.cos(vv), np.sin(vv), np.cos(uu) * np.cos(vv)], -1)
    pos = (centre + minor * n).reshape(-1, 3)
    uv = np.stack([uu / (2 * np.pi), vv / (2 * np.pi)], -1).reshape(-1, 2)
    idx = _grid_indices(segments, sides)
    return _mesh("torus", pos, n.reshape(-1, 3), uv, idx)


BUILDERS = {
    "cube": cube,
    "sphere": sphere,
    "lowpoly_sphere": lambda: sphere(16, 8),
    "plane": plane,
    "quad": quad,
    "cylinder": cylinder,
    "cone": lambda: cylinder(cone=True),
    "torus": torus,
}


def builtin_mesh(name: str) -> MeshData:
    return BUILDERS[name]()
