"""The RenderList: a small frozen value describing one frame as a graph of passes. stdlib + numpy only.

A frame declares its render targets by description (:class:`TargetDesc`: size, colour and
depth formats, samples, 2D or cube) and runs :class:`Pass` values in order. Each pass names
the target it writes and the targets it reads (samples); the executor allocates targets
from a pool keyed by description and walks the passes. Resolving MSAA and encoding to 8
bits is an ordinary pass (see ``compile/output.py``); the target named by
``RenderList.output`` is read back.

Per-pass data (camera, lights, time) is :class:`PassData`, uploaded once per pass as a
uniform block. A :class:`DrawItem` names its program, vertex layout, textures by slot and
its own uniforms; it holds no GPU objects: meshes, textures and programs are keys that the
executor's caches turn into GPU objects. Items that share mesh, program, material and state
are batched into one instanced item (``transforms`` holds one model matrix per instance).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

Vec3 = tuple[float, float, float]
UniformValue = float | int | tuple[float, ...] | bytes

#: Non-ambient lights in one pass's uniform block (the block's array length in shaders).
MAX_LIGHTS = 32
#: Lights with a shadow map in one pass (``shadow:`` on more lights is a scene error).
MAX_SHADOWS = 4


@dataclass(frozen=True)
class ProgramKey:
    """A shader program is defined by its shader name (``shaders/<name>.vert|frag``) and defines."""

    shader: str
    defines: tuple[tuple[str, str], ...] = ()

    def define_dict(self) -> dict[str, str]:
        return dict(self.defines)


DepthFunc = Literal["<", "<=", "==", ">=", ">", "!=", "never", "always"]
Blend = Literal["none", "alpha", "premultiplied", "additive"]
Cull = Literal["back", "front", "none"]


@dataclass(frozen=True)
class RenderState:
    """Fixed-function state for one draw; applied by ``gpu.state`` only.

    ``blend``: ``alpha`` is ``a * src + (1 - a) * dst``, ``premultiplied`` is
    ``src + (1 - a) * dst``, ``additive`` is ``a * src + dst``. ``color_write=False`` with
    ``depth_write=True`` is a depth-only pass (shadow maps); ``polygon_offset`` is
    (factor, units) of glPolygonOffset, (0, 0) = off.
    """

    depth_test: bool = True
    depth_write: bool = True
    depth_func: DepthFunc = "<"
    cull: Cull = "back"
    blend: Blend = "none"
    color_write: bool = True
    polygon_offset: tuple[float, float] = (0.0, 0.0)
    front_face: Literal["ccw", "cw"] = "ccw"     # cw: a mirroring model matrix (glTF negative-determinant nodes)


@dataclass(frozen=True)
class MeshRef:
    """A mesh in the asset library (``key``) and the triangle range of one of its groups."""

    key: str
    first_triangle: int = 0
    triangle_count: int = -1      # -1: all


@dataclass(frozen=True)
class TextureRef:
    """An image file sampled as a texture."""

    key: str                      # absolute path of the image file
    srgb: bool = True
    mipmaps: bool = True
    clamp: bool = False
    #: glTF samplers: wrap (s, t) each "repeat", "clamp" or "mirror" (None: ``clamp`` says), and
    #: GL filter names (min: nearest, linear or e.g. linear_mipmap_linear; mag: nearest or
    #: linear; None: trilinear with anisotropy)
    wrap: tuple[str, str] | None = None
    min_filter: str | None = None
    mag_filter: str | None = None


@dataclass(frozen=True)
class SkyboxRef:
    """A skybox's images sampled as one texture (``gpu/skybox_textures.py``): a cube map for
    ``form`` faces, cross and strip, a 2D latitude-longitude map for ``equirect``. ``keys``
    are the image keys (faces: px nx py ny pz nz; else the one image)."""

    form: str
    keys: tuple[str, ...]


@dataclass(frozen=True)
class EnvironmentRef:
    """One part of a prefiltered environment (``gpu/environment.py``) made from the images
    under ``keys`` in skybox ``form`` (faces, cross, strip, equirect; HDR or sRGB images):
    ``specular`` (a cube map whose mip level i is GGX-prefiltered for roughness i / (levels - 1))
    or ``irradiance`` (a cube map of the cosine-weighted mean radiance about each direction)."""

    form: str
    keys: tuple[str, ...]
    part: Literal["specular", "irradiance"] = "specular"


@dataclass(frozen=True)
class BrdfLutRef:
    """The split-sum BRDF lookup table (scale and bias on F0 by (N.V, roughness)), one per context."""

    size: int = 128


def image_keys(source) -> tuple[str, ...]:
    """The image keys a texture source reads (none for a render target or the BRDF LUT)."""
    if isinstance(source, TextureRef):
        return (source.key,)
    if isinstance(source, (SkyboxRef, EnvironmentRef)):
        return source.keys
    return ()


@dataclass(frozen=True)
class TargetRef:
    """An attachment of a render target of this frame, sampled as a texture."""

    target: str
    attachment: Literal["color", "depth"] = "color"


@dataclass(frozen=True)
class TextureBinding:
    """A texture bound to unit ``slot`` and the sampler uniform that reads it."""

    slot: int
    uniform: str
    source: TextureRef | TargetRef | SkyboxRef | EnvironmentRef | BrdfLutRef


#: Per-vertex attributes of a mesh's vertex buffer, in buffer order (``gpu.resources`` interleaves them).
MESH_ATTRIBUTES: tuple[tuple[str, int], ...] = (("in_position", 3), ("in_normal", 3), ("in_uv", 2))
COLOR_ATTRIBUTE: tuple[str, int] = ("in_color", 3)
#: Normal-mapped draws: xyz the unit tangent, w the handedness (``assets/tangents.py``), after the colour.
TANGENT_ATTRIBUTE: tuple[str, int] = ("in_tangent", 4)
#: Per-instance attributes built from ``DrawItem.transforms``: the model matrix and its normal matrix.
INSTANCE_ATTRIBUTES: tuple[tuple[str, int], ...] = (("in_model", 16), ("in_normal_matrix", 9))


@dataclass(frozen=True)
class VertexLayout:
    """The attributes a draw feeds its program: per vertex (from the mesh's buffer, in buffer
    order) and per instance (from the item's transforms). Empty for procedural draws."""

    vertex: tuple[tuple[str, int], ...] = MESH_ATTRIBUTES
    instance: tuple[tuple[str, int], ...] = INSTANCE_ATTRIBUTES


MESH_LAYOUT = VertexLayout()
MESH_LAYOUT_COLORS = VertexLayout(vertex=MESH_ATTRIBUTES + (COLOR_ATTRIBUTE,))
MESH_LAYOUT_TANGENTS = VertexLayout(vertex=MESH_ATTRIBUTES + (TANGENT_ATTRIBUTE,))
PROCEDURAL_LAYOUT = VertexLayout(vertex=(), instance=())
#: Particles: no vertex buffer (the shader makes each quad's six corners), one row of
#: ``DrawItem.instance_data`` per particle: centre, size, linear RGBA.
PARTICLE_LAYOUT = VertexLayout(vertex=(), instance=(("in_center", 3), ("in_size", 1), ("in_color", 4)))


@dataclass(frozen=True)
class MaterialParams:
    """A resolved material; ``compile/materials.py`` turns it into a draw's uniforms and textures.

    Alpha (CONTRACT.md "Transparency") is ``opacity`` times the ``texture``'s alpha times the
    ``alpha_texture`` (MTL ``map_d``) value. ``blend`` says how the material draws: ``opaque``
    (alpha 1 everywhere: alpha is not computed at all), ``cutoff`` (``alpha_cutoff`` set and
    alpha below 1 somewhere: fragments below it are discarded, the rest drawn opaque) or
    ``transparent`` (blended after the opaque surfaces, sorted far to near).
    """

    ambient: Vec3
    diffuse: Vec3
    specular: Vec3
    shininess: float
    emissive: Vec3
    texture: TextureRef | TargetRef | None = None     # TargetRef: an offscreen view (``texture: target:<name>``)
    uv_scale: tuple[float, float] = (1.0, 1.0)
    uv_offset: tuple[float, float] = (0.0, 0.0)
    opacity: float = 1.0
    alpha_cutoff: float | None = None
    alpha_texture: TextureRef | None = None       # MTL map_d, linear (not sRGB-decoded)
    alpha_channel: Literal["a", "luma"] = "a"     # what of alpha_texture is read
    blend: Literal["opaque", "cutoff", "transparent"] = "opaque"
    # shading: pbr (CONTRACT.md "Physically based shading"); other shadings ignore these
    base: Vec3 = (0.8, 0.8, 0.8)                  # base colour (linear), times ``texture``
    metallic: float = 0.0
    roughness: float = 0.5
    metallic_roughness_texture: TextureRef | None = None   # linear: G roughness, B metallic
    normal_texture: TextureRef | None = None      # tangent space, linear
    normal_scale: float = 1.0
    occlusion_texture: TextureRef | None = None   # linear, R
    occlusion_strength: float = 1.0
    emissive_texture: TextureRef | None = None    # sRGB
    emissive_strength: float = 1.0
    roughness_texture: TextureRef | None = None   # MTL map_Pr: R multiplies roughness (linear)
    metallic_texture: TextureRef | None = None    # MTL map_Pm: R multiplies metallic (linear)
    # glTF: the uv set the textures read (TEXCOORD_0 / _1) and a KHR_texture_transform with a
    # rotation (a column-major 3x3, replacing uv_scale and uv_offset)
    uv_set: int = 0
    uv_matrix: tuple[float, ...] | None = None
    #: pbr maps (their field names) that read the other uv set
    other_uv_maps: tuple[str, ...] = ()
    #: pbr maps with their own KHR_texture_transform (field name, column-major 3x3 in the
    #: renderer's uv convention), applied to their set's untransformed uvs
    map_transforms: tuple[tuple[str, tuple[float, ...]], ...] = ()

    @property
    def transparent(self) -> bool:
        return self.blend == "transparent"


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


#: ``FogParams.mode`` values (``u_fog_mode`` in ``shaders/include/fog.glsl``); 0 is no fog.
FOG_MODES = {"linear": 1, "exp": 2, "exp2": 3, "power": 4}


@dataclass(frozen=True)
class FogParams:
    """Distance fog of CONTRACT.md ("Fog"): the visibility ``f`` of a point at distance ``d``
    from the eye for ``mode`` (linear, exp, exp2, power), blended ``f * C + (1 - f) * color``."""

    mode: str
    color: Vec3
    start: float = 0.0
    end: float = 100.0
    density: float = 0.05
    mul: float = 0.05
    power: float = 1.0
    min: float = 0.2
    max: float = 1.0


#: ``ShadowMap.kind`` values (``u_shadow_info.x`` in ``shaders/include/shadow.glsl``).
SHADOW_KINDS = {"directional": 1, "point": 2, "spot": 3}


@dataclass(frozen=True, eq=False)
class ShadowMap:
    """One light's shadow map as the passes that receive it read it (``shaders/include/shadow.glsl``).

    ``matrices`` map world positions to the map's texture coordinates (x, y in 0..1 of the
    whole ``target``, z the depth compared): one for a directional or spot light, six for a
    point light (faces +X -X +Y -Y +Z -Z, tiles of a 3 x 2 atlas). ``texel`` is the world
    size of one texel: for a directional light everywhere, for spot and point lights per
    unit of distance along the light's (face's) axis. ``bias`` scales the normal-offset and
    slope-scaled bias, ``softness`` is the filter radius in texels.
    """

    light: int                        # index into the pass's LightSet.lights
    kind: str                         # directional | point | spot
    target: str                       # the depth target (sampled_depth) holding the map
    matrices: np.ndarray              # (1 or 6, 4, 4) float32, column vectors
    texel: float
    bias: float = 1.0
    softness: float = 1.0
    size: tuple[int, int] = (2048, 2048)   # the target's texels (width, height)


@dataclass(frozen=True, eq=False)
class PassData:
    """What a pass's programs share, uploaded once per pass (``gpu/passdata.py`` packs it)."""

    camera: CameraData
    lights: LightSet = LightSet((0.0, 0.0, 0.0))
    time: float = 0.0
    fog: FogParams | None = None
    shadows: tuple[ShadowMap, ...] = ()     # the shadow maps its surface programs sample


@dataclass(frozen=True, eq=False)
class DrawItem:
    """One (possibly instanced) draw call.

    ``mesh`` None draws ``vertex_count`` vertices with no vertex buffer (a full-screen
    triangle); with ``instance_data`` (float32 rows laid out as ``layout.instance``, instead of
    model matrices from ``transforms``) it draws them once per row (particles). ``uniforms``
    are the item's own values (the pass's shared ones are in :class:`PassData`).
    """

    names: tuple[str, ...]           # scene objects drawn by this item, one per instance
    mesh: MeshRef | None
    program: ProgramKey
    state: RenderState
    transforms: np.ndarray           # (instances, 4, 4) float32 model matrices, read-only
    bounds: np.ndarray               # (instances, 4) world bounding spheres: x, y, z, radius
    layout: VertexLayout = MESH_LAYOUT
    textures: tuple[TextureBinding, ...] = ()
    uniforms: tuple[tuple[str, UniformValue], ...] = ()
    vertex_count: int = 0            # procedural draws (``mesh`` None)
    sort_key: tuple = ()
    instance_data: np.ndarray | None = None   # (instances, floats) float32, read-only

    @property
    def instances(self) -> int:
        if self.instance_data is not None:
            return int(self.instance_data.shape[0])
        return int(self.transforms.shape[0])

    def uniform(self, name: str) -> UniformValue:
        return dict(self.uniforms)[name]


NO_INSTANCES = np.zeros((1, 4, 4), np.float32)
NO_INSTANCES.setflags(write=False)
NO_BOUNDS = np.zeros((1, 4), np.float32)
NO_BOUNDS.setflags(write=False)


def fullscreen_item(name: str, program: ProgramKey, textures: tuple[TextureBinding, ...] = (),
                    uniforms: tuple[tuple[str, UniformValue], ...] = (),
                    state: RenderState | None = None) -> DrawItem:
    """A full-screen triangle drawn with ``program`` (vertex shader makes the positions)."""
    return DrawItem(names=(name,), mesh=None, program=program,
                    state=state or RenderState(depth_test=False, depth_write=False, cull="none"),
                    transforms=NO_INSTANCES, bounds=NO_BOUNDS, layout=PROCEDURAL_LAYOUT,
                    textures=textures, uniforms=uniforms, vertex_count=3)


@dataclass(frozen=True)
class TargetDesc:
    """A render target by description; the executor's pool reuses targets with equal descriptions.

    ``color`` is the colour format (``rgba32f``, ``rgba16f``, ``rgba8``) or None for a
    depth-only target; ``depth`` is ``depth24``, ``depth32f`` or None; ``sampled_depth`` makes
    the depth a texture later passes can read (shadow maps: compare mode ``<=`` and linear
    filtering, for ``sampler2DShadow``), else a renderbuffer. ``kind``
    ``cube`` has six faces (a pass picks one with ``Pass.face``).
    """

    width: int
    height: int
    color: Literal["rgba32f", "rgba16f", "rgba8"] | None = "rgba32f"
    depth: Literal["depth24", "depth32f"] | None = "depth24"
    samples: int = 1
    kind: Literal["2d", "cube"] = "2d"
    sampled_depth: bool = False
    mipmaps: bool = False            # colour mipmaps built after each pass that writes it (trilinear sampling)

    def bytes(self) -> int:
        """GPU memory estimate (for budgets and stats)."""
        per = {"rgba32f": 16, "rgba16f": 8, "rgba8": 4, None: 0}[self.color] + (4 if self.depth else 0)
        size = self.width * self.height * max(1, self.samples) * per * (6 if self.kind == "cube" else 1)
        return size * 4 // 3 if self.mipmaps else size


@dataclass(frozen=True)
class Target:
    name: str
    desc: TargetDesc


@dataclass(frozen=True, eq=False)
class Pass:
    """Draws ``items`` into ``target`` (a cube target's ``face`` 0..5: +X -X +Y -Y +Z -Z).

    ``reads`` names the targets whose attachments its items sample; they must be written by
    an earlier pass. ``clear_color`` (RGB or RGBA) and ``clear_depth`` clear first when set.
    ``viewport`` (x, y, width, height, GL convention: from the bottom-left) defaults to the
    whole target; ``clear_rect`` (same convention) limits the clear to a rectangle (an inset's
    border), else the clear covers the whole target.
    """

    name: str
    target: str
    items: tuple[DrawItem, ...]
    data: PassData | None = None
    reads: tuple[str, ...] = ()
    clear_color: tuple[float, ...] | None = None
    clear_depth: float | None = None
    face: int | None = None
    viewport: tuple[int, int, int, int] | None = None
    clear_rect: tuple[int, int, int, int] | None = None

    @property
    def camera(self) -> CameraData:
        if self.data is None:
            raise AttributeError(f"pass {self.name!r} has no camera")
        return self.data.camera

    @property
    def lights(self) -> LightSet:
        if self.data is None:
            raise AttributeError(f"pass {self.name!r} has no lights")
        return self.data.lights


@dataclass(frozen=True)
class CulledObject:
    name: str
    reason: str = "outside the view frustum"


@dataclass(frozen=True)
class OverlayImage:
    """An overlay sprite (``composition/overlay.py`` draws it on the read-back 8-bit frame):
    the image ``key`` (the asset library's) with its top-left pixel at ``position`` (x, y in
    output pixels from the top-left), resampled by ``scale`` unless 1, times ``opacity``."""

    key: str
    position: tuple[int, int]
    scale: float = 1.0
    opacity: float = 1.0


@dataclass(frozen=True)
class OverlayText:
    """An overlay text: ``template`` with ``{frame}``, ``{time}``, ``{shot}`` filled per frame,
    the top-left of its box at ``position``, ``size`` pixels high (em size), in ``color`` (8-bit,
    already encoded for the output's colour space), from ``font`` (a font file's key,
    ``path@mtime_ns:size``; None: Pillow's bundled font)."""

    template: str
    position: tuple[int, int]
    size: int
    color: tuple[int, int, int]
    opacity: float = 1.0
    font: str | None = None


OverlayLayer = OverlayImage | OverlayText


def overlay_image_keys(layers: tuple[OverlayLayer, ...]) -> tuple[str, ...]:
    """The image keys of a frame's overlay sprites."""
    return tuple(layer.key for layer in layers if isinstance(layer, OverlayImage))


@dataclass(frozen=True, eq=False)
class RenderList:
    width: int
    height: int
    samples: int
    color_space: str                 # srgb | linear
    passes: tuple[Pass, ...]
    targets: tuple[Target, ...] = ()
    output: str = "output"           # the target read back as the frame (8-bit RGB colour)
    culled: tuple[CulledObject, ...] = ()
    time: float = 0.0
    frame: int = 0
    meshes: tuple[str, ...] = field(default=())      # every mesh key used, for prefetch/release
    textures: tuple[str, ...] = field(default=())
    overlay: tuple[OverlayLayer, ...] = ()           # 2D layers drawn on the read-back frame, in order
    aovs: tuple[tuple[str, str], ...] = ()           # extra outputs (compile/aov.py): AOV name -> target,
                                                     # read back as float32 (Frame.aovs)
    aov_ids: tuple[tuple[str, str], ...] = ()        # the id AOV's colours ("#rrggbb") -> object names

    def target(self, name: str) -> TargetDesc:
        for t in self.targets:
            if t.name == name:
                return t.desc
        raise KeyError(name)

    def pass_named(self, name: str) -> Pass:
        for p in self.passes:
            if p.name == name:
                return p
        raise KeyError(name)

    def drawn_names(self) -> set[str]:
        return {n for p in self.passes if p.data is not None for it in p.items for n in it.names}

    @property
    def draw_count(self) -> int:
        return sum(len(p.items) for p in self.passes if p.data is not None)


def plain_texture_refs(rl: RenderList) -> list[TextureRef]:
    """The image textures (:class:`TextureRef`) a frame samples, each once, in key order."""
    refs = {b.source for p in rl.passes for it in p.items for b in it.textures if isinstance(b.source, TextureRef)}
    return sorted(refs, key=lambda r: (r.key, repr(r)))


def plain_image_keys(rl: RenderList) -> list[str]:
    """The image keys a frame samples as plain textures (:class:`TextureRef`: materials,
    sprites), not as a sky's or an environment's images."""
    return sorted({b.source.key for p in rl.passes for it in p.items for b in it.textures
                   if isinstance(b.source, TextureRef)})


def graph_problems(rl: RenderList) -> list[str]:
    """What is wrong with the pass graph (empty when it can run): every target a pass writes
    or reads is declared, reads come from earlier passes and never from the pass's own target,
    a cube target's passes name a face, and the output target is written."""
    problems: list[str] = []
    declared: dict[str, TargetDesc] = {}
    for t in rl.targets:
        if t.name in declared:
            problems.append(f"target {t.name!r} declared twice")
        declared[t.name] = t.desc
    written: set[str] = set()
    for p in rl.passes:
        desc = declared.get(p.target)
        if desc is None:
            problems.append(f"pass {p.name!r} writes undeclared target {p.target!r}")
        elif desc.kind == "cube" and (p.face is None or not 0 <= p.face < 6):
            problems.append(f"pass {p.name!r} writes cube target {p.target!r} without a face 0..5")
        elif desc.kind != "cube" and p.face is not None:
            problems.append(f"pass {p.name!r} names a face of 2D target {p.target!r}")
        sampled = {b.source.target for it in p.items for b in it.textures if isinstance(b.source, TargetRef)}
        for name in sorted(sampled - set(p.reads)):
            problems.append(f"pass {p.name!r} samples target {name!r} without listing it in reads")
        for name in p.reads:
            if name == p.target:
                problems.append(f"pass {p.name!r} reads the target it writes ({name!r})")
            elif name not in declared:
                problems.append(f"pass {p.name!r} reads undeclared target {name!r}")
            elif name not in written:
                problems.append(f"pass {p.name!r} reads target {name!r} before any pass writes it")
        written.add(p.target)
    if rl.output not in written:
        problems.append(f"no pass writes the output target {rl.output!r}")
    return problems
