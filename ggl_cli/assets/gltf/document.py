"""A glTF 2.0 asset as plain CPU data: what :func:`ggl_cli.assets.gltf.load_gltf` returns.

Every array is decoded (accessors resolved: byteStride, normalized integers, sparse
substitution, KHR_mesh_quantization, Draco / meshopt) into numpy arrays of the dtypes named
below; every index has been checked against the array it indexes. Nothing here refers back
to the JSON. Rotations are quaternions (x, y, z, w) as in glTF; matrices are (4, 4) float64
with column vectors (``m @ [x, y, z, 1]``), i.e. glTF's column-major arrays transposed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: glTF primitive modes
POINTS, LINES, LINE_LOOP, LINE_STRIP, TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN = range(7)


@dataclass(frozen=True, eq=False)
class Primitive:
    """One primitive of a mesh, its attributes decoded (None: absent in the file).

    positions (N, 3) float32; normals (N, 3) float32 or None; tangents (N, 4) float32 or None;
    uv0 / uv1 (N, 2) float32 (normalized integers already scaled to 0..1); colors (N, 4)
    float32 (COLOR_0; RGB gets alpha 1); joints (N, 4 * sets) uint16 and weights (N, 4 * sets)
    float32 (JOINTS_0/1..., WEIGHTS_0/1... side by side); indices (M,) uint32 or None (in
    ``mode``'s own order: not yet triangulated). ``targets``: morph targets, each a dict with
    any of "POSITION", "NORMAL", "TANGENT" -> (N, 3) float32 displacements.
    """

    mode: int
    positions: np.ndarray
    normals: np.ndarray | None = None
    tangents: np.ndarray | None = None
    uv0: np.ndarray | None = None
    uv1: np.ndarray | None = None
    colors: np.ndarray | None = None
    joints: np.ndarray | None = None
    weights: np.ndarray | None = None
    indices: np.ndarray | None = None
    material: int | None = None
    targets: tuple[dict[str, np.ndarray], ...] = ()


@dataclass(frozen=True, eq=False)
class Mesh:
    name: str
    primitives: tuple[Primitive, ...]
    weights: tuple[float, ...] = ()       # default morph weights (len == len(targets))


@dataclass(frozen=True)
class TextureTransform:
    """KHR_texture_transform: uv' = T(offset) R(rotation) S(scale) uv (the extension's matrix)."""

    offset: tuple[float, float] = (0.0, 0.0)
    rotation: float = 0.0
    scale: tuple[float, float] = (1.0, 1.0)


@dataclass(frozen=True)
class TextureInfo:
    texture: int                 # index into Document.textures
    texcoord: int = 0            # TEXCOORD_n set (KHR_texture_transform's texCoord override applied)
    transform: TextureTransform | None = None
    scale: float = 1.0           # normalTexture.scale, occlusionTexture.strength


@dataclass(frozen=True)
class Material:
    name: str
    base_color: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)   # linear
    base_color_texture: TextureInfo | None = None
    metallic: float = 1.0
    roughness: float = 1.0
    metallic_roughness_texture: TextureInfo | None = None
    normal_texture: TextureInfo | None = None          # scale in TextureInfo.scale
    occlusion_texture: TextureInfo | None = None       # strength in TextureInfo.scale
    emissive: tuple[float, float, float] = (0.0, 0.0, 0.0)
    emissive_texture: TextureInfo | None = None
    emissive_strength: float = 1.0                     # KHR_materials_emissive_strength
    alpha_mode: str = "OPAQUE"                          # OPAQUE | MASK | BLEND
    alpha_cutoff: float = 0.5
    double_sided: bool = False
    unlit: bool = False                                # KHR_materials_unlit


@dataclass(frozen=True)
class Sampler:
    mag_filter: int | None = None      # 9728 NEAREST, 9729 LINEAR, None: unset
    min_filter: int | None = None      # 9728, 9729, 9984..9987 (mipmap modes), None: unset
    wrap_s: int = 10497                # 33071 CLAMP_TO_EDGE, 33648 MIRRORED_REPEAT, 10497 REPEAT
    wrap_t: int = 10497


@dataclass(frozen=True)
class Texture:
    image: int | None                  # index into Document.images (None: no usable source)
    sampler: Sampler = Sampler()


@dataclass(frozen=True, eq=False)
class Image:
    """An image: a file beside the asset (``path``, absolute, URI percent-decoded) or bytes
    inside it (``data``: a bufferView or a ``data:`` URI) with its ``mime_type``."""

    name: str
    path: str | None = None
    data: bytes | None = None
    mime_type: str | None = None


@dataclass(frozen=True)
class Camera:
    name: str
    type: str                           # perspective | orthographic
    yfov: float = 0.8                   # radians (perspective)
    aspect_ratio: float | None = None   # perspective; None: the viewport's
    znear: float = 0.01
    zfar: float | None = None           # None: infinite (perspective)
    xmag: float = 1.0                   # orthographic half extents
    ymag: float = 1.0


@dataclass(frozen=True)
class Light:
    """KHR_lights_punctual: points along the node's -Z (spot, directional)."""

    name: str
    type: str                           # directional | point | spot
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    range: float | None = None
    inner_cone: float = 0.0             # radians
    outer_cone: float = np.pi / 4.0


@dataclass(frozen=True, eq=False)
class Node:
    name: str                           # the node's name, or its index as a string when unnamed
    children: tuple[int, ...] = ()
    matrix: np.ndarray | None = None    # (4, 4) float64, column vectors; None: use TRS
    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)   # x y z w
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    mesh: int | None = None
    skin: int | None = None
    camera: int | None = None
    light: int | None = None
    weights: tuple[float, ...] | None = None    # morph weights overriding the mesh's
    #: EXT_mesh_gpu_instancing: "TRANSLATION" (K, 3), "ROTATION" (K, 4) xyzw, "SCALE" (K, 3) float32
    instancing: dict[str, np.ndarray] | None = None


@dataclass(frozen=True, eq=False)
class Skin:
    name: str
    joints: tuple[int, ...]             # node indices
    inverse_bind: np.ndarray            # (J, 4, 4) float64, column vectors (identity when absent)
    skeleton: int | None = None


@dataclass(frozen=True, eq=False)
class AnimationSampler:
    input: np.ndarray                   # (K,) float32 key times, strictly increasing, >= 0
    output: np.ndarray                  # (K, C) float32 (CUBICSPLINE: (3K, C): in-tangent, value, out-tangent per key)
    interpolation: str = "LINEAR"       # STEP | LINEAR | CUBICSPLINE


@dataclass(frozen=True)
class Channel:
    sampler: int                        # index into Animation.samplers
    node: int
    path: str                           # translation | rotation | scale | weights


@dataclass(frozen=True, eq=False)
class Animation:
    name: str                           # the animation's name, or its index as a string
    channels: tuple[Channel, ...]
    samplers: tuple[AnimationSampler, ...]

    @property
    def duration(self) -> float:
        return max((float(s.input[-1]) for s in self.samplers if len(s.input)), default=0.0)


@dataclass(frozen=True, eq=False)
class Document:
    path: str                           # absolute path of the .gltf / .glb
    nodes: tuple[Node, ...]
    scenes: tuple[tuple[int, ...], ...]   # root node indices per scene
    scene: int                          # the default scene (``scene``, else 0; -1: no scenes)
    meshes: tuple[Mesh, ...] = ()
    materials: tuple[Material, ...] = ()
    textures: tuple[Texture, ...] = ()
    images: tuple[Image, ...] = ()
    cameras: tuple[Camera, ...] = ()
    lights: tuple[Light, ...] = ()
    skins: tuple[Skin, ...] = ()
    animations: tuple[Animation, ...] = ()
    extensions_used: tuple[str, ...] = ()
    dependencies: tuple[str, ...] = ()  # other files read (external buffers, images): absolute paths
    #: node index -> parent index (-1: a root); every node has at most one parent, no cycles
    parents: tuple[int, ...] = field(default=())
