"""CPU mesh data shared by the built-in generators, the OBJ loader and the GPU mesh cache."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class MtlMaterial:
    """A material as read from an MTL file (linear RGB, like the scene's materials)."""

    name: str
    ambient: tuple[float, float, float] | None = None      # Ka
    diffuse: tuple[float, float, float] = (0.8, 0.8, 0.8)  # Kd
    specular: tuple[float, float, float] = (0.0, 0.0, 0.0)  # Ks
    shininess: float = 32.0                                 # Ns
    emissive: tuple[float, float, float] = (0.0, 0.0, 0.0)  # Ke
    opacity: float = 1.0                                    # d, or 1 - Tr
    illum: int = 2
    texture: str | None = None          # map_Kd, absolute path (None when absent or missing)
    texture_scale: tuple[float, float] = (1.0, 1.0)   # map_Kd -s
    texture_offset: tuple[float, float] = (0.0, 0.0)  # map_Kd -o
    texture_clamp: bool = False                        # map_Kd -clamp on
    alpha_texture: str | None = None    # map_d, absolute path


@dataclass(frozen=True)
class MeshGroup:
    """A run of triangles drawn with one material: ``indices[start:start+count]`` (in triangles)."""

    material: str | None
    start: int
    count: int


@dataclass(frozen=True, eq=False)
class MeshData:
    """An indexed triangle mesh.

    positions (N,3) float32, normals (N,3) float32 (unit length), uvs (N,2) float32,
    colors (N,3) float32 or None, indices (M,3) uint32. ``groups`` split the triangles by
    material (one group with material None when the mesh has no materials).
    """

    positions: np.ndarray
    normals: np.ndarray
    uvs: np.ndarray
    indices: np.ndarray
    colors: np.ndarray | None = None
    groups: tuple[MeshGroup, ...] = ()
    materials: dict[str, MtlMaterial] = field(default_factory=dict)
    source: str = ""   # file path or built-in name
    dependencies: tuple[str, ...] = ()   # other files read (or looked for) to build it: MTLs
    source_positions: int = 0   # position records in the source file (OBJ ``v`` lines); 0 if built in

    @property
    def vertex_count(self) -> int:
        return int(self.positions.shape[0])

    @property
    def triangle_count(self) -> int:
        return int(self.indices.shape[0])

    def bounding_sphere(self) -> tuple[np.ndarray, float]:
        """Centre of the axis-aligned box and the radius that encloses every vertex."""
        if self.vertex_count == 0:
            return np.zeros(3, np.float32), 0.0
        lo = self.positions.min(axis=0)
        hi = self.positions.max(axis=0)
        centre = (lo + hi) * 0.5
        radius = float(np.sqrt(((self.positions - centre) ** 2).sum(axis=1).max()))
        return centre.astype(np.float32), radius
