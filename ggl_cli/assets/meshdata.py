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


#: MeshData's per-vertex arrays in vertex-buffer order (``vertex_array``); the first three always exist.
VERTEX_STREAMS = ("positions", "normals", "uvs", "colors", "color_alpha", "uvs1", "joints", "weights", "tangents")
#: indices per element of each ``MeshData.mode``
MODE_WIDTH = {"triangles": 3, "lines": 2, "points": 1}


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
    #: what ``indices`` hold: "triangles" (M, 3), "lines" (M, 2) or "points" (M, 1); ``groups``
    #: and ``MeshRef`` ranges count these elements
    mode: str = "triangles"
    #: glTF's extra vertex streams (None when absent): a second uv set (N, 2), and skinning:
    #: joint indices (N, 4 * k) as float32 (exact below 2**24) and their weights (N, 4 * k)
    uvs1: np.ndarray | None = None
    #: (N, 1) vertex alpha (glTF COLOR_0's fourth component) where some vertex is not opaque
    color_alpha: np.ndarray | None = None
    joints: np.ndarray | None = None
    weights: np.ndarray | None = None

    def streams(self) -> tuple[tuple[str, int], ...]:
        """(field name, floats per vertex) of the streams in :meth:`vertex_array`, in its order."""
        out = []
        for name in VERTEX_STREAMS:
            arr = getattr(self, name)
            if arr is not None:
                out.append((name, int(arr.shape[1])))
        return tuple(out)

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
        """(N, 8) float32, C-contiguous: position, normal, uv per vertex, then the colours (3),
        second uvs (2), joints and weights (4 * k each) and tangents (4) of meshes that have
        them: the layout of the GPU vertex buffer (``renderlist.mesh_layout``).

        Built once per mesh; a mesh from the disk cache already has it (its ``positions``,
        ``normals``... are column views of the stored array), so no copy is made at all.
        """
        parts = tuple(getattr(self, name) for name in VERTEX_STREAMS)
        memo = self.vertex_memo
        if memo is None or any(a is not b for a, b in zip(memo[0] + (None,) * (len(parts) - len(memo[0])),
                                                            parts)):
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
