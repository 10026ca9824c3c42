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
