"""Frustum culling: the six planes of a view-projection matrix against bounding spheres."""

from __future__ import annotations

import numpy as np


def frustum_planes(view_projection: np.ndarray) -> np.ndarray:
    """(6, 4) planes ``a x + b y + c z + d >= 0`` inside, normalised (Gribb & Hartmann)."""
    m = np.asarray(view_projection, np.float64)
    rows = [m[3] + m[0], m[3] - m[0], m[3] + m[1], m[3] - m[1], m[3] + m[2], m[3] - m[2]]
    planes = np.array(rows)
    planes /= np.linalg.norm(planes[:, :3], axis=1, keepdims=True)
    return planes


def spheres_visible(planes: np.ndarray, spheres: np.ndarray) -> np.ndarray:
    """Boolean mask over ``spheres`` (N, 4: centre, radius) that are not fully outside a plane."""
    spheres = np.asarray(spheres, np.float64).reshape(-1, 4)
    dist = spheres[:, :3] @ planes[:, :3].T + planes[:, 3]
    return np.all(dist >= -spheres[:, 3:4], axis=1)
