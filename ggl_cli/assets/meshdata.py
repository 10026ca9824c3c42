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
    roughness: float | None = None      # Pr (PBR extension), 0..1
    metallic: float | None = None       # Pm
    roughness_texture: str | None = None    # map_Pr, absolute path (linear, grey)
    metallic_texture: str | None = None     # map_Pm
    normal_texture: str | None = None       # norm: tangent-space normal map
    emissive_texture: str | None = None     # map_Ke (sRGB)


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
    #: the bounding sphere once known: ``(positions array it was computed from, centre, radius)``.
    #: Filled by :meth:`bounding_sphere` or by the disk cache (which stores it); trusted only
    #: while ``positions`` is that very array, so ``replace(mesh, positions=...)`` recomputes.
    sphere_memo: tuple[np.ndarray, tuple[float, float, float], float] | None = field(
        default=None, repr=False)
    #: the interleaved vertex array once built: ``((positions, normals, uvs, colors), array)``;
    #: trusted only while those are the very arrays it was built from (see :meth:`vertex_array`).
    vertex_memo: tuple[tuple[np.ndarray | None, ...], np.ndarray] | None = field(
        default=None, repr=False)
    #: (N, 4) float32 unit tangents and handedness, or None: only meshes drawn with a normal
    #: map have them (``AssetLibrary.mesh("tangents:" + key)``); last in the vertex array.
    tangents: np.ndarray | None = None

    @property
    def vertex_count(self) -> int:
        return int(self.positions.shape[0])

    @property
    def triangle_count(self) -> int:
        return int(self.indices.shape[0])

    def bounding_sphere(self) -> tuple[np.ndarray, float]:
        """Centre of the axis-aligned box and the radius that encloses every vertex.

        Computed once per positions array (the compiler asks on every frame), or not at all
        for a mesh from the disk cache, whose entry stores it.
        """
        memo = self.sphere_memo
        if memo is None or memo[0] is not self.positions:
            centre, radius = sphere_of(self.positions)
            memo = (self.positions, centre, radius)
            object.__setattr__(self, "sphere_memo", memo)     # frozen: a cache, not a change
        return np.array(memo[1], np.float32), memo[2]

    def vertex_array(self) -> np.ndarray:
        """(N, 8) float32, C-contiguous: position, normal, uv per vertex ((N, 11) with colours,
        then 4 more with tangents): the layout of the GPU vertex buffer (``renderlist.MESH_LAYOUT``).

        Built once per mesh; a mesh from the disk cache already has it (its ``positions``,
        ``normals``... are column views of the stored array), so no copy is made at all.
        """
        parts = (self.positions, self.normals, self.uvs, self.colors, self.tangents)
        memo = self.vertex_memo
        if memo is None or any(a is not b for a, b in zip(memo[0], parts)) or (
                len(memo[0]) < len(parts) and self.tangents is not None):
            cols = [a for a in parts if a is not None]
            arr = np.ascontiguousarray(np.concatenate(cols, axis=1), dtype=np.float32)
            memo = (parts, arr)
            object.__setattr__(self, "vertex_memo", memo)
        return memo[1]


def sphere_of(positions: np.ndarray) -> tuple[tuple[float, float, float], float]:
    """(centre, radius) of ``positions`` (N, 3): the box centre and the farthest vertex.

    Column by column: numpy reduces an (N, 3) array along axis 0 through a slow strided
    loop (about 15x slower on a million vertices). Same arithmetic (in the array's dtype), same result.
    """
    pos = np.asarray(positions)
    if pos.shape[0] == 0:
        return (0.0, 0.0, 0.0), 0.0
    cols = [pos[:, i] for i in range(3)]
    centre = np.array([(c.min() + c.max()) * 0.5 for c in cols], pos.dtype)
    d2 = np.square(cols[0] - centre[0])
    d2 += np.square(cols[1] - centre[1])
    d2 += np.square(cols[2] - centre[2])
    radius = float(np.sqrt(d2.max()))
    return (float(centre[0]), float(centre[1]), float(centre[2])), radius
