"""Pydantic v2 models of every key of the scene file (see CONTRACT.md). Pure data, no GPU.

Unknown keys are forbidden everywhere. Colours accept linear ``[r, g, b]`` floats or sRGB
``"#rrggbb"`` strings and are normalised to linear tuples. Numbers must be finite.

Unions carry metadata for the error messages (:class:`UnionHint`, :class:`Tagged`); it does
not change validation or the JSON schema.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Any, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    field_validator,
    model_validator,
)

SCENE_FORMAT_VERSION = 1
MAX_LIGHTS = 32            # non-ambient lights per scene (ambient lights are summed)
MAX_SHADOWS = 4            # lights with a shadow map per scene (renderlist.MAX_SHADOWS)
MAX_DIMENSION = 16384
BUILTIN_MESHES = ("cube", "sphere", "plane", "cylinder", "cone", "torus", "quad", "lowpoly_sphere")


@dataclass(frozen=True)
class UnionHint:
    """``Annotated`` metadata of a smart union: report any error in its value as one message,
    "should be <text> (got ...)", at the value."""

    text: str


@dataclass(frozen=True)
class Tagged:
    """``Annotated`` metadata of a discriminated union: what one of its members is called in the
    messages about an unknown or missing tag ("unknown light type 'x'", "a light needs a 'type'")."""

    noun: str


def _srgb_to_linear(c: float) -> float:
    return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4


def _parse_color(value: Any) -> Any:
    if isinstance(value, str):
        s = value.strip()
        if len(s) == 7 and s[0] == "#":
            try:
                rgb = [int(s[i:i + 2], 16) / 255.0 for i in (1, 3, 5)]
            except ValueError:
                raise ValueError(f"'{value}' is not a hex colour like \"#rrggbb\"") from None
            return [_srgb_to_linear(c) for c in rgb]
        raise ValueError(f"'{value}' is not a colour: use [r, g, b] floats in 0..1 or \"#rrggbb\"")
    return value


def _check_unit(v: tuple[float, float, float]) -> tuple[float, float, float]:
    for c in v:
        if c < 0:
            raise ValueError("colour components must not be negative")
    return v


Finite = Annotated[float, Field(allow_inf_nan=False)]
Vec3 = tuple[Finite, Finite, Finite]
Color = Annotated[Vec3, BeforeValidator(_parse_color), AfterValidator(_check_unit),
                  Field(json_schema_extra={"description": "linear RGB floats [r, g, b] or sRGB \"#rrggbb\""})]
PosFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNeg = Annotated[float, Field(ge=0, allow_inf_nan=False)]


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Output(Strict):
    width: int = Field(640, ge=1, le=MAX_DIMENSION)
    height: int = Field(480, ge=1, le=MAX_DIMENSION)
    samples: Literal[1, 2, 4, 8, 16] = 4
    background: Color = (0.0, 0.0, 0.0)
    color_space: Literal["srgb", "linear"] = "srgb"
    tone_mapping: Literal["none", "pbr_neutral", "aces", "agx"] = Field("none", description=(
        "after MSAA resolve, before encoding: none (clamp), pbr_neutral (Khronos PBR Neutral), "
        "aces (Stephen Hill's fit), agx (Blender's AgX as three.js implements it)"))
    exposure: float = Field(0.0, ge=-24, le=24, allow_inf_nan=False, description=(
        "stops: the linear colour is multiplied by 2^exposure before tone mapping"))


class OrbitRig(Strict):
    """Turntable: the camera circles ``target`` at ``radius`` (horizontal distance) and
    ``height`` above it, ``turns`` full turns over the clip (right-handed about +Y: seen from
    above, counter-clockwise for positive turns), starting at ``start`` degrees (0: on +Z of
    the target, looking down -Z)."""

    type: Literal["orbit"]
    target: Vec3 = (0.0, 0.0, 0.0)
    radius: PosFloat = 6.0
    height: Finite = 2.0
    turns: Finite = 1.0
    start: Finite = Field(0.0, description="degrees about +Y at frame 0; 0 is on the target's +Z side")


class PathRig(Strict):
    """Through ``points`` at constant speed over the clip (an open path reaches its last point
    on the last frame; a closed one returns to the first point after the last frame), looking
    ahead along the path, or at ``target`` when given."""

    type: Literal["path"]
    points: list[Vec3] = Field(min_length=2)
    closed: bool = False
    target: Vec3 | None = Field(None, description="look at this point; default: look ahead along the path")


class FollowRig(Strict):
    """Third person: the camera sits at ``offset`` in the object's frame (its position and
    rotation, not its scale) and looks at the object's origin (plus ``look_offset``)."""

    type: Literal["follow"]
    object: str
    offset: Vec3 = (0.0, 2.0, -6.0)
    look_offset: Vec3 = Field((0.0, 0.0, 0.0), description="added to the object's origin, in its frame")


class FirstPersonRig(Strict):
    """First person: at ``position``, looking along ``yaw`` (degrees about +Y, right-handed;
    0 looks down -Z, 90 down -X) and ``pitch`` (degrees up from the horizon, -89..89); animate
    them with tracks on ``camera.rig.position``, ``camera.rig.yaw``, ``camera.rig.pitch``."""

    type: Literal["first_person"]
    position: Vec3 = (0.0, 1.7, 0.0)
    yaw: Finite = 0.0
    pitch: float = Field(0.0, ge=-89, le=89, allow_inf_nan=False)


Rig = Annotated[OrbitRig | PathRig | FollowRig | FirstPersonRig, Field(discriminator="type"), Tagged("camera rig")]
RIG_TYPES = ("orbit", "path", "follow", "first_person")


class Camera(Strict):
    type: Literal["perspective", "orthographic"] = "perspective"
    position: Vec3 | None = Field(None, description="required unless a rig or frame places the camera")
    target: Vec3 = (0.0, 0.0, 0.0)
    up: Vec3 = (0.0, 1.0, 0.0)
    fov: float = Field(50.0, gt=0, lt=180, allow_inf_nan=False)
    ortho_height: PosFloat = 10.0
    near: PosFloat = 0.1
    far: PosFloat = 1000.0
    rig: Rig | None = Field(None, description="orbit | path | follow | first_person: the camera moves over the clip")
    frame: Literal["all"] | list[str] | None = Field(None, description=(
        "all, or object names: move the camera along its view direction until their bounding "
        "sphere fills the view (and aim at its centre)"))
    frame_margin: float = Field(1.1, ge=1.0, le=100.0, allow_inf_nan=False, description=(
        "frame: the bounding sphere's radius is scaled by this (1: touching the view's edges)"))
    use: str | None = Field(None, description=(
        "be a named camera: one of cameras:, or a glTF object's camera <object>/<camera name or index>"))

    @model_validator(mode="after")
    def _check(self) -> Camera:
        if self.far <= self.near:
            raise ValueError(f"far ({self.far}) must be greater than near ({self.near})")
        if self.position is None:
            if self.rig is None and self.frame is None and self.use is None:
                raise ValueError("camera.position is required (unless a rig or frame places the camera)")
            return self
        d = [a - b for a, b in zip(self.target, self.position)]
        if math.sqrt(sum(x * x for x in d)) < 1e-9:
            raise ValueError("position and target must differ")
        cross = (d[1] * self.up[2] - d[2] * self.up[1], d[2] * self.up[0] - d[0] * self.up[2],
                 d[0] * self.up[1] - d[1] * self.up[0])
        if math.sqrt(sum(x * x for x in cross)) < 1e-9:
            raise ValueError("up must not be parallel to the view direction")
        return self


class Attenuation(Strict):
    constant: NonNeg = 1.0
    linear: NonNeg = 0.0
    quadratic: NonNeg = 0.0

    @model_validator(mode="after")
    def _check(self) -> Attenuation:
        if self.constant == 0 and self.linear == 0 and self.quadratic == 0:
            raise ValueError("at least one attenuation coefficient must be positive")
        return self


Unit = Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)]


def _nonzero(v: Vec3) -> Vec3:
    if math.sqrt(sum(c * c for c in v)) < 1e-12:
        raise ValueError("direction must not be the zero vector")
    return v


Direction = Annotated[Vec3, AfterValidator(_nonzero)]


class _LightBase(Strict):
    name: str | None = Field(None, description="unique; animation tracks name lights by it")
    color: Color = (1.0, 1.0, 1.0)
    intensity: NonNeg = 1.0


class ShadowSettings(Strict):
    """A light's shadow map (CONTRACT.md, "Shadows")."""

    resolution: int | None = Field(None, ge=16, le=8192, description=(
        "edge of the shadow map in texels (a point light's: of each cube face); "
        "default 2048, point lights 1024"))
    bias: NonNeg = Field(1.0, description=(
        "scale of the automatic slope-scaled and normal-offset bias; 0 turns it off"))
    softness: NonNeg = Field(1.0, description="filter radius in shadow-map texels (0: hard edges)")


Shadow = bool | ShadowSettings


class AmbientLight(_LightBase):
    type: Literal["ambient"]


class DirectionalLight(_LightBase):
    type: Literal["directional"]
    direction: Direction = (0.0, -1.0, 0.0)
    ambient: Color = (0.0, 0.0, 0.0)
    shadow: Shadow = False


class PointLight(_LightBase):
    type: Literal["point"]
    position: Vec3
    ambient: Color = (0.0, 0.0, 0.0)
    shadow: Shadow = False
    attenuation: Attenuation = Attenuation()


class SpotLight(_LightBase):
    type: Literal["spot"]
    position: Vec3
    direction: Direction = (0.0, -1.0, 0.0)
    ambient: Color = (0.0, 0.0, 0.0)
    shadow: Shadow = False
    attenuation: Attenuation = Attenuation()
    inner_cone: float = Field(30.0, ge=0, lt=180, allow_inf_nan=False)
    outer_cone: float = Field(45.0, gt=0, lt=180, allow_inf_nan=False)
    exponent: NonNeg = 1.0

    @model_validator(mode="after")
    def _check(self) -> SpotLight:
        if self.inner_cone >= self.outer_cone:
            raise ValueError(f"inner_cone ({self.inner_cone}) must be smaller than outer_cone ({self.outer_cone})")
        return self


Light = Annotated[AmbientLight | DirectionalLight | PointLight | SpotLight,
                  Field(discriminator="type"), Tagged("light")]
LIGHT_TYPES = ("ambient", "directional", "point", "spot")


class Material(Strict):
    ambient: Color | None = None      # default: the diffuse value
    diffuse: Color = (0.8, 0.8, 0.8)
    specular: Color = (0.0, 0.0, 0.0)
    shininess: float = Field(32.0, ge=0, le=10000, allow_inf_nan=False)
    texture: str | None = None
    emissive: Color = (0.0, 0.0, 0.0)
    opacity: float = Field(1.0, ge=0, le=1, allow_inf_nan=False, description=(
        "0..1; below 1 (or a texture with alpha below 1) makes the material transparent"))
    alpha_cutoff: float | None = Field(None, ge=0, le=1, allow_inf_nan=False, description=(
        "discard fragments whose alpha is below this and draw the rest as opaque"))
    # CONTRACT.md "Physically based shading": read by `shading: pbr` surfaces
    base_color: Color | None = Field(None, description="linear base colour of pbr shading; default: diffuse")
    metallic: float = Field(0.0, ge=0, le=1, allow_inf_nan=False, description="0..1: dielectric to metal")
    roughness: float = Field(0.5, ge=0, le=1, allow_inf_nan=False, description=(
        "0..1, perceptual (alpha = roughness^2), clamped to at least 0.045"))
    metallic_roughness_texture: str | None = Field(None, description=(
        "linear image: G multiplies roughness, B multiplies metallic"))
    normal_texture: str | None = Field(None, description="tangent-space normal map (linear)")
    normal_scale: float = Field(1.0, ge=-100, le=100, allow_inf_nan=False, description=(
        "scales the normal map's x and y"))
    occlusion_texture: str | None = Field(None, description="ambient occlusion in the R channel (linear)")
    occlusion_strength: float = Field(1.0, ge=0, le=1, allow_inf_nan=False, description=(
        "occlusion = 1 + strength * (ao - 1)"))
    emissive_texture: str | None = Field(None, description="sRGB image multiplying emissive")
    emissive_strength: float = Field(1.0, ge=0, le=1e6, allow_inf_nan=False, description=(
        "multiplies emissive (values above 1 are allowed)"))

    @property
    def ambient_color(self) -> tuple[float, float, float]:
        return self.ambient if self.ambient is not None else self.diffuse

    @property
    def base(self) -> tuple[float, float, float]:
        """The pbr base colour: ``base_color``, else ``diffuse``."""
        return self.base_color if self.base_color is not None else self.diffuse



Shading = Literal["blinn", "phong", "blinn_vertex", "phong_vertex", "unlit", "pbr"]
SHADINGS = ("blinn", "phong", "blinn_vertex", "phong_vertex", "unlit", "pbr")


class Ground(Strict):
    size: PosFloat = 20.0
    material: str | None = None
    texture_repeat: PosFloat = 1.0
    shading: Shading = "blinn"


class Fit(Strict):
    """Scale an object uniformly so its mesh's largest bounding-box extent is ``size``; with
    ``align: center`` the box's centre sits at the object's position, with ``bottom`` the
    centre of its bottom face does (position y = 0 stands it on the ground), with ``none``
    the mesh's own origin does."""

    size: PosFloat = 1.0
    align: Literal["center", "bottom", "none"] = "center"


class SceneObject(Strict):
    name: str | None = None
    mesh: str = "cube"
    material: str | None = None
    shading: Shading = "blinn"
    position: Vec3 = (0.0, 0.0, 0.0)
    rotation: Vec3 = (0.0, 0.0, 0.0)
    scale: Annotated[PosFloat | tuple[PosFloat, PosFloat, PosFloat],
                     UnionHint("a positive number or a list [x, y, z] of positive numbers")] = 1.0
    cast_shadows: bool = True
    receive_shadows: bool = True
    fit: Fit | None = Field(None, description="scale (and place) the mesh to a size: {size, align}")
    gltf_scene: Annotated[int, Field(ge=0)] | None = Field(
        None, description="glTF: which of the file's scenes (default: the file's default scene)")
    clip: str | Annotated[int, Field(ge=0)] | None = Field(
        None, description="glTF: the animation to play, by name or index (none: no animation plays)")
    clip_speed: Finite = Field(1.0, description="glTF: clip time = clip_start + clip_speed * scene time")
    clip_start: Finite = Field(0.0, description="glTF: seconds into the clip at scene time 0")
    clip_loop: bool = Field(True, description="glTF: wrap at the clip's end (false: hold the last pose)")
    point_size: Annotated[float, Field(gt=0, le=256, allow_inf_nan=False)] = Field(
        2.0, description="points (point clouds, glTF points): their diameter in pixels")
    smooth: bool = Field(True, description="STL: smooth normals where triangles share vertices (false: flat facets)")
    children: list[SceneObject] = []

    @field_validator("mesh")
    @classmethod
    def _mesh(cls, v: str) -> str:
        if not v.strip():
            raise ValueError("mesh must not be empty")
        return v

    @model_validator(mode="after")
    def _gltf_shading(self) -> SceneObject:
        """glTF objects are pbr unless the scene says otherwise."""
        if "shading" not in self.model_fields_set and self.mesh.lower().endswith((".gltf", ".glb")):
            object.__setattr__(self, "shading", "pbr")     # frozen: set while validating
        return self


def iter_objects(objects: list[SceneObject], loc: tuple = ("objects",)):
    """Every object of a tree in pre-order with its location in the scene (``("objects", 0,
    "children", 1)``)."""
    for i, obj in enumerate(objects):
        here = loc + (i,)
        yield obj, here
        yield from iter_objects(obj.children, here + ("children",))


#: Skybox face names: the canonical six and their aliases (CONTRACT.md, "Skybox").
SKYBOX_FACES = ("px", "nx", "py", "ny", "pz", "nz")
SKYBOX_ALIASES = {"right": "px", "left": "nx", "top": "py", "bottom": "ny", "back": "pz", "front": "nz"}
SKYBOX_FORMS = ("faces", "cross", "strip", "equirect")


class Skybox(Strict):
    faces: dict[str, str] | None = Field(None, description=(
        "six images: px nx py ny pz nz, or right left top bottom back front"))
    cross: str | None = Field(None, description="one 4:3 horizontal or 3:4 vertical cross image")
    strip: str | None = Field(None, description="one 6:1 or 1:6 image, tiles in the order px, nx, py, ny, pz, nz")
    equirect: str | None = Field(None, description="one 2:1 latitude-longitude image")
    rotation: Finite = Field(0.0, description="degrees about +Y, right-handed")

    @field_validator("faces")
    @classmethod
    def _faces(cls, v: dict[str, str] | None) -> dict[str, str] | None:
        if v is None:
            return v
        seen: dict[str, str] = {}
        for key, path in v.items():
            face = SKYBOX_ALIASES.get(key, key)
            if face not in SKYBOX_FACES:
                names = ", ".join(SKYBOX_FACES + tuple(SKYBOX_ALIASES))
                raise ValueError(f"unknown skybox face '{key}': use {names}")
            if face in seen:
                raise ValueError(f"skybox face {face} given twice ('{seen[face]}' and '{key}')")
            if not isinstance(path, str) or not path.strip():
                raise ValueError(f"skybox face '{key}' needs an image path")
            seen[face] = key
        missing = [f for f in SKYBOX_FACES if f not in seen]
        if missing:
            raise ValueError("a six-face skybox needs all six faces; missing " + ", ".join(missing))
        return {SKYBOX_ALIASES.get(k, k): p for k, p in v.items()}

    @model_validator(mode="after")
    def _one_form(self) -> Skybox:
        given = [f for f in SKYBOX_FORMS if getattr(self, f) is not None]
        if len(given) != 1:
            raise ValueError("a skybox needs exactly one of faces, cross, strip or equirect"
                             + (f" (got {', '.join(given)})" if given else ""))
        return self

    @property
    def form(self) -> str:
        return next(f for f in SKYBOX_FORMS if getattr(self, f) is not None)


class Environment(Strict):
    """Light from all around (CONTRACT.md "Physically based shading"): the scene's skybox or an
    equirectangular image (.hdr / .exr linear radiance, .png / .jpg sRGB)."""

    source: str = Field("skybox", description="skybox (the scene's sky, any form) or an image path")
    intensity: NonNeg = Field(1.0, description="multiplies the environment's radiance")
    rotation: Finite = Field(0.0, description=(
        "degrees about +Y (with source: skybox, the sky's own rotation is used)"))
    background: bool = Field(False, description="also draw the image as the sky where there is no skybox")

    @field_validator("source")
    @classmethod
    def _source(cls, v: str) -> str:
        if not v.strip():
            raise ValueError("source must be 'skybox' or an image path")
        return v

    @property
    def from_skybox(self) -> bool:
        return self.source == "skybox"


class Fog(Strict):
    mode: Literal["linear", "exp", "exp2", "power"] = "linear"
    color: Color = (0.7, 0.7, 0.7)
    start: Finite = Field(0.0, description="linear: distance where fog begins")
    end: Finite = Field(100.0, description="linear: distance of full fog; greater than start")
    density: NonNeg = Field(0.05, description="exp, exp2")
    mul: NonNeg = Field(0.05, description="power: distance scale")
    power: PosFloat = Field(1.0, description="power: exponent (the amount is (d * mul)^(2 * power))")
    min: Unit = Field(0.2, description="power: the fog amount is at least this ...")
    max: Unit = Field(1.0, description="power: ... and at most this")
    sky: bool = Field(False, description="fog the skybox and background as if at distance `far`")

    @field_validator("end")
    @classmethod
    def _end(cls, v: float, info) -> float:
        start = info.data.get("start")
        if start is not None and v <= start:
            raise ValueError(f"end ({v}) must be greater than start ({start})")
        return v

    @field_validator("max")
    @classmethod
    def _max(cls, v: float, info) -> float:
        lo = info.data.get("min")
        if lo is not None and v < lo:
            raise ValueError(f"max ({v}) must not be smaller than min ({lo})")
        return v


#: Most particles one system may keep alive (``count``), and all systems of a scene together.
MAX_PARTICLES = 10_000_000
PARTICLE_PRESETS = ("fireflies", "vortex")


class PointShape(Strict):
    type: Literal["point"]


class BoxShape(Strict):
    type: Literal["box"]
    size: tuple[NonNeg, NonNeg, NonNeg] = Field((1.0, 1.0, 1.0), description="edge lengths, centred on position")


class SphereShape(Strict):
    type: Literal["sphere"]
    radius: NonNeg = Field(0.5, description="particles start anywhere inside the ball")


class RingShape(Strict):
    type: Literal["ring"]
    radius: NonNeg = Field(1.0, description="particles start on this circle about +Y through position")
    arms: int = Field(0, ge=0, le=1000, description=(
        "0: anywhere on the circle; N: at N evenly spaced points (particle k at point k mod N)"))


EmitterShape = Annotated[PointShape | BoxShape | SphereShape | RingShape,
                         Field(discriminator="type"), Tagged("emitter shape")]
SpeedRange = Annotated[NonNeg | tuple[NonNeg, NonNeg],
                       UnionHint("a number or a list [min, max] of numbers 0 or more")]
Gravity = Annotated[Finite | Vec3, UnionHint("a number (pulls down along -Y) or an acceleration [x, y, z]")]


class Particles(Strict):
    """One particle system (CONTRACT.md, "Particles"). The emitter keys (``rate`` onwards)
    default to ``None``: the preset's value, else the plain emitter's (``particles/presets.py``)."""

    name: str | None = None
    preset: Literal["fireflies", "vortex"] | None = None
    count: int = Field(200, ge=1, le=MAX_PARTICLES, description="at most this many alive at once")
    seed: int = Field(0, ge=0, lt=2 ** 64, description="same seed, same frame -> same image")
    position: Vec3 = (0.0, 0.0, 0.0)
    rate: PosFloat | None = Field(None, description="particles born per second; default count / lifetime")
    lifetime: PosFloat | None = Field(None, description="seconds each particle lives")
    speed: SpeedRange | None = Field(None, description="start speed, units per second: a number or [min, max]")
    spread: float | None = Field(None, ge=0, le=180, allow_inf_nan=False, description=(
        "half-angle in degrees of the cone of start directions about direction; 180: every way"))
    direction: Direction | None = Field(None, description="axis of the cone of start directions")
    gravity: Gravity | None = Field(None, description="acceleration: a number pulls down along -Y")
    shape: EmitterShape | None = Field(None, description=(
        "where particles start: point, box, sphere or ring (a name alone: its defaults)"))
    swirl: Finite | None = Field(None, description=(
        "degrees per second each particle turns about the +Y axis through position (right-handed)"))
    jitter: NonNeg | None = Field(None, description="amplitude of a smooth sideways (X, Z) wobble, units")
    jitter_frequency: PosFloat | None = Field(None, description="wobbles per second")
    size: NonNeg | None = Field(None, description="edge of the camera-facing square at birth, units")
    size_end: NonNeg | None = Field(None, description="its edge at the end of life (default: size)")
    color: Color | None = None
    color_end: Color | None = Field(None, description="colour at the end of life (default: color)")
    opacity: Unit | None = None
    fade_in: Unit | None = Field(None, description="fraction of the lifetime over which opacity ramps up from 0")
    fade_out: Unit | None = Field(None, description="fraction of the lifetime over which it ramps down to 0")
    blend: Literal["additive", "alpha"] | None = Field(None, description=(
        "additive: light adds up, no sorting; alpha: sorted far to near, blended over what is behind"))
    texture: str | None = Field(None, description="sprite image (its alpha is used); default a soft round dot")
    prewarm: NonNeg | Literal["steady"] | None = Field(None, description=(
        "seconds the system has run at time 0; steady: long enough to be in its steady state"))

    @field_validator("shape", mode="before")
    @classmethod
    def _shape_shorthand(cls, v: Any) -> Any:
        return {"type": v} if isinstance(v, str) else v     # shape: sphere = {type: sphere}

    @field_validator("speed")
    @classmethod
    def _speed(cls, v):
        if isinstance(v, tuple) and v[0] > v[1]:
            raise ValueError(f"speed [min, max]: min ({v[0]}) must not be greater than max ({v[1]})")
        return v

    @field_validator("texture")
    @classmethod
    def _texture(cls, v: str | None) -> str | None:
        if v is not None and not v.strip():
            raise ValueError("texture must not be empty")
        return v


#: Most frames a clip may have.
MAX_FRAMES = 1_000_000
INTERPOLATIONS = ("step", "linear", "smooth", "slerp")


class Track(Strict):
    """Keyframes on one value: ``target`` ``objects.<name>.<key>`` | ``camera.<key>`` |
    ``camera.rig.<key>`` | ``lights.<name>.<key>`` | ``materials.<name>.<key>`` |
    ``particles.<name>.<key>``; ``keys`` ``[time in seconds, value]`` in time order."""

    target: str
    keys: list[tuple[Finite, Any]] = Field(min_length=1)
    interpolation: Literal["step", "linear", "smooth", "slerp"] = "linear"


class Animation(Strict):
    fps: PosFloat = 24.0
    frames: int | None = Field(None, ge=1, le=MAX_FRAMES, description="clip length in frames")
    duration: PosFloat | None = Field(None, description="clip length in seconds (instead of frames)")
    tracks: list[Track] = []

    @model_validator(mode="after")
    def _length(self) -> Animation:
        if self.frames is not None and self.duration is not None:
            raise ValueError("give frames or duration, not both")
        if self.duration is not None and not 1 <= round(self.duration * self.fps) <= MAX_FRAMES:
            raise ValueError(f"duration * fps must be 1 to {MAX_FRAMES:,} frames "
                             f"(got {self.duration * self.fps:g})")
        return self

    @property
    def frame_count(self) -> int:
        """Frames in the clip: ``frames``, else ``round(duration * fps)``, else the last key's
        frame + 1 (1 without tracks)."""
        if self.frames is not None:
            return self.frames
        if self.duration is not None:
            return max(1, round(self.duration * self.fps))
        last = max((k[0] for tr in self.tracks for k in tr.keys), default=0.0)
        return min(MAX_FRAMES, math.floor(last * self.fps + 1e-9) + 1)

    @property
    def clip_seconds(self) -> float:
        """The clip's length: frame_count / fps (the last frame is at (frame_count - 1) / fps)."""
        return self.frame_count / self.fps


class TestSettings(Strict):
    """Per-scene golden comparison rule used by ``ggl test`` (see ggl_cli.golden.compare)."""

    pixel_threshold: int = Field(5, ge=0, le=255, description=(
        "a pixel fails when a channel differs by more than this (out of 255)"))
    max_failed_fraction: float = Field(0.001, ge=0, le=1, description=(
        "the image fails when more than this fraction of its pixels fail"))
    blob_threshold: int = Field(32, ge=0, le=255, description=(
        "compactness test: pixels differing by more than this (out of 255) must not hold a "
        "whole blob_erode x blob_erode square; 0 turns the test off"))
    blob_erode: int = Field(3, ge=0, le=64, description=(
        "compactness test: edge in pixels of the erosion square (1: any pixel over "
        "blob_threshold fails); 0 turns the test off"))
    frames: list[Annotated[int, Field(ge=0)]] | None = Field(None, min_length=1, description=(
        "frames of an animated scene compared with goldens (<name>.frame_0012.png); default [0]"))


MAX_TARGET_DIMENSION = 8192      # an offscreen target's width and height
MAX_TARGETS = 16                 # offscreen targets per scene
MAX_INSETS = 16
TARGET_PREFIX = "target:"        # a material texture "target:<name>" samples an offscreen target


class RenderTarget(Strict):
    """An offscreen image rendered from ``camera`` (a name in ``cameras``) before the passes
    that sample it (``texture: "target:<name>"``); linear colour, mipmapped."""

    camera: str
    width: int = Field(256, ge=1, le=MAX_TARGET_DIMENSION)
    height: int = Field(256, ge=1, le=MAX_TARGET_DIMENSION)
    samples: Literal[1, 2, 4, 8, 16] | None = Field(None, description="MSAA samples; default output.samples")
    background: Color | None = Field(None, description="default: output.background")


class InsetBorder(Strict):
    width: int = Field(2, ge=1, le=256, description="pixels, drawn around the outside of the rect")
    color: Color = (1.0, 1.0, 1.0)


class Inset(Strict):
    """Picture-in-picture: ``camera``'s view drawn into ``rect`` (x, y, width, height in output
    pixels from the top-left), at the rect's aspect ratio, after the main view."""

    camera: str
    rect: tuple[Annotated[int, Field(ge=0)], Annotated[int, Field(ge=0)],
                Annotated[int, Field(ge=1)], Annotated[int, Field(ge=1)]]
    background: Color | None = Field(None, description="default: output.background")
    border: InsetBorder | None = None


class Shot(Strict):
    """One shot of a sequence: ``camera`` (a name in the shot's scene's ``cameras``, or an inline
    camera mapping; default: that scene's ``camera``), ``duration`` seconds or ``frames``, and
    optionally another ``scene`` file (rendered at this scene's output size and fps)."""

    name: str | None = None
    camera: Annotated[str | Camera, UnionHint("a camera name (a key of cameras) or a camera mapping")] | None = None
    scene: str | None = None
    duration: PosFloat | None = Field(None, description="seconds (or frames)")
    frames: int | None = Field(None, ge=1, le=MAX_FRAMES)

    @model_validator(mode="after")
    def _length(self) -> Shot:
        if (self.frames is None) == (self.duration is None):
            raise ValueError("a shot needs its length: duration (seconds) or frames, one of them")
        return self


MAX_OVERLAY_LAYERS = 256
MAX_TEXT_SIZE = 1024             # an overlay text's font size, pixels
#: The placeholders an overlay text may use: ``{frame}``, ``{time}``, ``{shot}``.
OVERLAY_PLACEHOLDERS = ("frame", "time", "shot")
Pixel2 = tuple[int, int]


class OverlayImage(Strict):
    """A sprite: the image's pixels (as stored, with their alpha) with its top-left pixel at
    ``position`` (output pixels from the top-left; partly or wholly outside is clipped).
    ``scale`` 1 copies pixels exactly; other scales resample with Pillow's Lanczos filter."""

    image: str
    position: Pixel2 = Field((0, 0), description="the image's top-left pixel, from the output's top-left")
    scale: float = Field(1.0, gt=0, le=1000, allow_inf_nan=False)
    opacity: Unit = 1.0

    @field_validator("image")
    @classmethod
    def _image(cls, v: str) -> str:
        if not v.strip():
            raise ValueError("image must not be empty")
        return v


class OverlayText(Strict):
    """A line (or lines, split at "\\n") of text with the top-left of its box at ``position``;
    ``size`` is the font's pixel height (its em size); placeholders ``{frame}``, ``{time}``
    (seconds, 2 decimals) and ``{shot}`` are filled per frame, with Python format specs
    (``{frame:04d}``, ``{time:.1f}``); ``{{`` and ``}}`` are literal braces."""

    text: str
    position: Pixel2 = Field((0, 0), description="the top-left of the text box, from the output's top-left")
    size: int = Field(16, ge=1, le=MAX_TEXT_SIZE, description="font pixel height (em size)")
    color: Color = (1.0, 1.0, 1.0)
    opacity: Unit = 1.0
    font: str | None = Field(None, description="a TrueType/OpenType file; default: the font bundled with Pillow")

    @field_validator("text")
    @classmethod
    def _text(cls, v: str) -> str:
        from ..composition.templates import template_problem
        problem = template_problem(v)
        if problem:
            raise ValueError(problem)
        return v

    @field_validator("font")
    @classmethod
    def _font(cls, v: str | None) -> str | None:
        if v is not None and not v.strip():
            raise ValueError("font must not be empty")
        return v


def _overlay_kind(v: Any) -> str | None:
    if isinstance(v, dict):
        return "image" if "image" in v else "text"
    return "image" if isinstance(v, OverlayImage) else "text" if isinstance(v, OverlayText) else None


def _one_overlay_kind(v: Any) -> Any:
    if isinstance(v, dict):
        if "image" in v and "text" in v:
            raise ValueError("an overlay layer has 'image' or 'text', not both (use two layers)")
        if "image" not in v and "text" not in v:
            raise ValueError("an overlay layer needs 'image' (a sprite file) or 'text'")
    elif not isinstance(v, (OverlayImage, OverlayText)):
        raise ValueError("an overlay layer is a mapping with 'image' (a sprite file) or 'text'")
    return v


OverlayLayer = Annotated[Annotated[OverlayImage, Tag("image")] | Annotated[OverlayText, Tag("text")],
                         Discriminator(_overlay_kind), BeforeValidator(_one_overlay_kind), Tagged("overlay layer")]


class Scene(Strict):
    ggl: Literal[1] = Field(description="scene format version")
    output: Output = Output()
    camera: Camera
    lights: list[Light] = []
    materials: dict[str, Material] = {}
    ground: Ground | None = None
    skybox: Skybox | None = None
    fog: Fog | None = None
    environment: Environment | None = None
    objects: list[SceneObject] = []
    particles: list[Particles] | None = None
    animation: Animation | None = None
    test: TestSettings | None = None
    # CONTRACT.md "Composition"
    cameras: dict[str, Camera] = Field({}, description="named extra cameras (targets, insets, shots)")
    targets: dict[str, RenderTarget] = Field({}, description=(
        "offscreen images rendered from a named camera, sampled as texture: \"target:<name>\""))
    insets: list[Inset] = Field([], description="picture-in-picture views drawn over the main view")
    overlay: list[OverlayLayer] = Field([], max_length=MAX_OVERLAY_LAYERS, description=(
        "2D layers drawn over everything (image sprites, text), in output pixels from the top-left"))
    shots: list[Shot] | None = Field(None, min_length=1, description=(
        "shots played one after another in one sequence; each its own camera, length and scene"))

    model_config = ConfigDict(extra="forbid", frozen=True, title="ggl scene")

    def to_yaml(self) -> str:
        """The scene as a YAML scene file: the keys that were given (defaults left out), so
        ``Scene.model_validate(yaml.safe_load(scene.to_yaml()))`` equals ``scene``.

        Colours and vectors are written as the lists ggl normalised them to (linear floats)."""
        import yaml
        data = self.model_dump(mode="json", exclude_unset=True)
        dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)          # libyaml's when there
        return yaml.dump(data, Dumper=dumper, sort_keys=False, default_flow_style=None, allow_unicode=True,
                         width=100)


NOT_SUPPORTED_YET: tuple[str, ...] = ()
