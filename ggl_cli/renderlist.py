"""The RenderList: a small frozen value describing one frame. stdlib + numpy only.

A frame is a tuple of :class:`Pass` values; each pass draws :class:`DrawItem` values into a
target (the main colour target, or later an offscreen one) with one camera and one light set.
Draw items hold no GPU objects: meshes, textures and programs are named by keys that the
executor's caches turn into GPU objects. Items that share mesh, program, material and state
are batched into one instanced item (``transforms`` holds one model matrix per instance).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class ProgramKey:
    """A shader program is defined by its shader name (``shaders/<name>.vert|frag``) and defines."""

    shader: str
    defines: tuple[tuple[str, str], ...] = ()

    def define_dict(self) -> dict[str, str]:
        return dict(self.defines)


@dataclass(frozen=True)
class RenderState:
    """Fixed-function state for one draw; applied by ``gpu.state`` only."""

    depth_test: bool = True
    depth_write: bool = True
    cull_back: bool = True
    blend: bool = False


@dataclass(frozen=True)
class MeshRef:
    """A mesh in the asset library (``key``) and the triangle range of one of its groups."""

    key: str
    first_triangle: int = 0
    triangle_count: int = -1      # -1: all


@dataclass(frozen=True)
class TextureRef:
    key: str                      # absolute path of the image file
    srgb: bool = True
    mipmaps: bool = True
    clamp: bool = False


@dataclass(frozen=True)
class MaterialParams:
    ambient: Vec3
    diffuse: Vec3
    specular: Vec3
    shininess: float
    emissive: Vec3
    texture: TextureRef | None = None
    uv_scale: tuple[float, float] = (1.0, 1.0)
    uv_offset: tuple[float, float] = (0.0, 0.0)


@dataclass(frozen=True)
class Light:
    """One non-ambient light in world space, already combined (``color`` = colour * intensity)."""

    kind: str                       # directional | point | spot
    color: Vec3
    ambient: Vec3 = (0.0, 0.0, 0.0)
    position: Vec3 = (0.0, 0.0, 0.0)
    direction: Vec3 = (0.0, -1.0, 0.0)   # unit, the way the light travels
    attenuation: Vec3 = (1.0, 0.0, 0.0)  # constant, linear, quadratic
    cos_inner: float = 1.0               # cos(inner_cone / 2)
    cos_outer: float = 1.0               # cos(outer_cone / 2)
    exponent: float = 1.0


@dataclass(frozen=True)
class LightSet:
    ambient: Vec3                    # sum of ambient lights, colour * intensity
    lights: tuple[Light, ...] = ()


@dataclass(frozen=True, eq=False)
class CameraData:
    view: np.ndarray                 # 4x4 float32, column vectors (world -> eye)
    projection: np.ndarray           # 4x4 float32
    eye: Vec3

    @property
    def view_projection(self) -> np.ndarray:
        return (self.projection.astype(np.float64) @ self.view.astype(np.float64)).astype(np.float32)


@dataclass(frozen=True, eq=False)
class DrawItem:
    """One (possibly instanced) draw call."""

    names: tuple[str, ...]           # scene objects drawn by this item, one per instance
    mesh: MeshRef
    program: ProgramKey
    material: MaterialParams
    state: RenderState
    transforms: np.ndarray           # (instances, 4, 4) float32 model matrices, read-only
    bounds: np.ndarray               # (instances, 4) world bounding spheres: x, y, z, radius
    sort_key: tuple = ()

    @property
    def instances(self) -> int:
        return int(self.transforms.shape[0])


@dataclass(frozen=True, eq=False)
class Pass:
    name: str
    target: str                      # "main" or the name of an offscreen target
    camera: CameraData
    lights: LightSet
    clear_color: Vec3 | None
    items: tuple[DrawItem, ...]


@dataclass(frozen=True)
class CulledObject:
    name: str
    reason: str = "outside the view frustum"


@dataclass(frozen=True, eq=False)
class RenderList:
    width: int
    height: int
    samples: int
    color_space: str                 # srgb | linear
    passes: tuple[Pass, ...]
    culled: tuple[CulledObject, ...] = ()
    time: float = 0.0
    frame: int = 0
    meshes: tuple[str, ...] = field(default=())      # every mesh key used, for prefetch/release
    textures: tuple[str, ...] = field(default=())

    def drawn_names(self) -> set[str]:
        return {n for p in self.passes for it in p.items for n in it.names}

    @property
    def draw_count(self) -> int:
        return sum(len(p.items) for p in self.passes)
