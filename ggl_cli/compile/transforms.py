"""4x4 matrices in numpy (float64 while composing): TRS, look-at, projections."""

from __future__ import annotations

import math

import numpy as np


def translation(t) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = t
    return m


def rotation_xyz(degrees) -> np.ndarray:
    """Euler degrees applied X first, then Y, then Z: R = Rz @ Ry @ Rx (contract)."""
    rx, ry, rz = (math.radians(a) for a in degrees)
    cx, sx, cy, sy, cz, sz = math.cos(rx), math.sin(rx), math.cos(ry), math.sin(ry), math.cos(rz), math.sin(rz)
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    m = np.eye(4)
    m[:3, :3] = Rz @ Ry @ Rx
    return m


def scaling(s) -> np.ndarray:
    if isinstance(s, (int, float)):
        s = (s, s, s)
    return np.diag([s[0], s[1], s[2], 1.0])


def trs(position, rotation, scale) -> np.ndarray:
    return translation(position) @ rotation_xyz(rotation) @ scaling(scale)


def look_at(eye, target, up) -> np.ndarray:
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


def perspective(fov_y_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    f = 1.0 / math.tan(math.radians(fov_y_deg) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def orthographic(height: float, aspect: float, near: float, far: float) -> np.ndarray:
    top = height / 2.0
    right = top * aspect
    m = np.eye(4)
    m[0, 0] = 1.0 / right
    m[1, 1] = 1.0 / top
    m[2, 2] = -2.0 / (far - near)
    m[2, 3] = -(far + near) / (far - near)
    return m


def normal_matrix(model: np.ndarray) -> np.ndarray:
    """Inverse-transpose of the upper 3x3 (for non-uniform scale)."""
    return np.linalg.inv(model[..., :3, :3]).swapaxes(-1, -2)


def world_matrices(position: np.ndarray, rotation: np.ndarray, scale: np.ndarray,
                   parents: np.ndarray) -> np.ndarray:
    """parent * child model matrices of ``n`` rows in pre-order (``parents[i] < i``, -1 for a root),
    from (n, 3) positions, Euler degrees (R = Rz Ry Rx) and scales; vectorised per tree level."""
    n = len(position)
    if n == 0:
        return np.zeros((0, 4, 4))
    rot = np.radians(rotation)
    cx, sx = np.cos(rot[:, 0]), np.sin(rot[:, 0])
    cy, sy = np.cos(rot[:, 1]), np.sin(rot[:, 1])
    cz, sz = np.cos(rot[:, 2]), np.sin(rot[:, 2])
    # R = Rz @ Ry @ Rx, written out
    R = np.empty((n, 3, 3))
    R[:, 0, 0] = cz * cy
    R[:, 0, 1] = cz * sy * sx - sz * cx
    R[:, 0, 2] = cz * sy * cx + sz * sx
    R[:, 1, 0] = sz * cy
    R[:, 1, 1] = sz * sy * sx + cz * cx
    R[:, 1, 2] = sz * sy * cx - cz * sx
    R[:, 2, 0] = -sy
    R[:, 2, 1] = cy * sx
    R[:, 2, 2] = cy * cx
    local = np.zeros((n, 4, 4))
    local[:, :3, :3] = R * scale[:, None, :]
    local[:, :3, 3] = position
    local[:, 3, 3] = 1.0
    if (parents < 0).all():
        return local
    world = local.copy()
    depth = np.zeros(n, np.int64)
    for i in range(n):
        if parents[i] >= 0:
            depth[i] = depth[parents[i]] + 1
    for d in range(1, int(depth.max()) + 1):
        idx = np.nonzero(depth == d)[0]
        world[idx] = world[parents[idx]] @ local[idx]
    return world
