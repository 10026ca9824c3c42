"""Materials and surface programs: a scene material, an OBJ's MTL material or the default,
resolved to :class:`MaterialParams` once per compile; the ``lit`` program key for a shading
mode; and a material's per-draw uniforms and texture slots.

Transparency (CONTRACT.md "Transparency"): alpha = ``opacity`` (scene ``opacity``, MTL ``d`` or
``1 - Tr``) * the diffuse texture's alpha * the MTL ``map_d`` value. ``map_d`` is read as its
alpha channel when its image has one, else as the Rec. 709 luma of its stored (not
sRGB-decoded) values, which is the grey level of the usual greyscale mask. A material whose
alpha is 1 everywhere (opacity 1, every texel's alpha 255) is opaque and its program is the
one it always was; else ``alpha_cutoff`` makes it a cut-out (``ALPHA_CUTOFF``: discard below,
opaque above) and without one it is ``TRANSPARENT`` (blended; ``batching.py`` orders it). Each
image is scanned once per file version (its library key).
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Literal

import numpy as np

from ..assets.library import AssetLibrary
from ..errors import AssetError, Diagnostic, SceneError
from ..renderlist import (
    MAX_LIGHTS,
    BrdfLutRef,
    EnvironmentRef,
    MaterialParams,
    ProgramKey,
    TargetRef,
    TextureBinding,
    TextureRef,
    UniformValue,
)
from ..schema import models as m
from ..schema.validate import ParsedScene

DEFAULT_MATERIAL = m.Material()


def target_name(name: str) -> str:
    """The render target holding offscreen view ``name`` (``targets:``), as materials sample it."""
    return f"target:{name}"
#: Texture units of a surface draw: the diffuse (base colour) texture, the MTL map_d alpha
#: texture; for pbr the metallic-roughness, normal, occlusion and emissive maps, the
#: environment's specular and irradiance cubes and the BRDF LUT (shadow maps use 4..7).
TEXTURE_SLOT, ALPHA_MAP_SLOT, MR_SLOT, NORMAL_SLOT = 0, 1, 2, 3
OCCLUSION_SLOT, EMISSIVE_SLOT, ENV_SPECULAR_SLOT, ENV_IRRADIANCE_SLOT, BRDF_LUT_SLOT = 8, 9, 10, 11, 12
ROUGHNESS_SLOT, METALLIC_SLOT = 13, 14          # MTL map_Pr, map_Pm
#: the define that makes a pbr map read the other uv set (``MaterialParams.other_uv_maps``)
OTHER_UV_DEFINES = {"metallic_roughness_texture": "UV2_MR", "normal_texture": "UV2_NORMAL",
                    "occlusion_texture": "UV2_OCCLUSION", "emissive_texture": "UV2_EMISSIVE"}
#: a pbr map's own texture transform (``MaterialParams.map_transforms``): its define and uniform
MAP_TRANSFORMS = {"metallic_roughness_texture": ("XFORM_MR", "u_xform_mr"),
                  "normal_texture": ("XFORM_NORMAL", "u_xform_normal"),
                  "occlusion_texture": ("XFORM_OCCLUSION", "u_xform_occlusion"),
                  "emissive_texture": ("XFORM_EMISSIVE", "u_xform_emissive")}
#: ``u_alpha_weights`` by ``MaterialParams.alpha_channel``: alpha = dot(texel, weights).
ALPHA_WEIGHTS = {"a": (0.0, 0.0, 0.0, 1.0), "luma": (0.2126, 0.7152, 0.0722, 0.0)}
AlphaChannel = Literal["a", "luma"]
Blend = Literal["opaque", "cutoff", "transparent"]
#: The contract's roughness clamp (alpha = roughness^2 never below 0.045^2).
MIN_ROUGHNESS = 0.045
#: pbr maps: (MaterialParams field, define, sampler uniform, texture unit).
PBR_MAPS = (("metallic_roughness_texture", "HAS_MR_MAP", "u_mr_map", MR_SLOT),
            ("normal_texture", "HAS_NORMAL_MAP", "u_normal_map", NORMAL_SLOT),
            ("occlusion_texture", "HAS_OCCLUSION_MAP", "u_occlusion_map", OCCLUSION_SLOT),
            ("emissive_texture", "HAS_EMISSIVE_MAP", "u_emissive_map", EMISSIVE_SLOT),
            ("roughness_texture", "HAS_ROUGHNESS_MAP", "u_roughness_map", ROUGHNESS_SLOT),
            ("metallic_texture", "HAS_METALLIC_MAP", "u_metallic_map", METALLIC_SLOT))


@dataclass(frozen=True)
class EnvironmentParams:
    """The scene's environment light as surface draws sample it (``compile/environment.py``)."""

    specular: EnvironmentRef
    irradiance: EnvironmentRef
    intensity: float
    rotation: bytes                 # mat3, world -> the environment image's frame, column-major float32
    levels: int                     # mip levels of the specular cube (roughness i / (levels - 1))


def needs_tangents(shading: str, material: MaterialParams) -> bool:
    """A pbr surface with a normal map draws with per-vertex tangents (``in_tangent``)."""
    return shading == "pbr" and material.normal_texture is not None


def surface_program(shading: str, textured: bool, vertex_colors: bool,
                    material: MaterialParams | None = None,
                    shadows: tuple[tuple[int, int], ...] = (), environment: bool = False) -> ProgramKey:
    """``shaders/lit.*`` with the defines of a shading mode (and of ``material``'s alpha
    handling: none for opaque materials, so their programs never change). ``shadows``: (kind
    code, filter taps) of each shadow map the surface receives (``RECEIVE_SHADOWS`` = their
    number, ``SHADOW_KIND_<j>``, ``SHADOW_TAPS_<j>``; unlit receives none). ``environment``:
    the scene has an ``environment`` (pbr: ``ENVIRONMENT``, image-based light; blinn and
    phong: ``ENV_DIFFUSE``, its diffuse term); pbr maps add ``HAS_*_MAP``."""
    defines: dict[str, str] = {"MAX_LIGHTS": str(MAX_LIGHTS)}
    if shading == "unlit":
        defines["UNLIT"] = "1"
    elif shading == "pbr":
        defines["PBR"] = "1"
        if environment:
            defines["ENVIRONMENT"] = "1"
        if material is not None:
            for field_name, define, _, _ in PBR_MAPS:
                if getattr(material, field_name) is not None:
                    defines[define] = "1"
    else:
        defines["SPECULAR_" + ("PHONG" if shading.startswith("phong") else "BLINN")] = "1"
        if shading.endswith("_vertex"):
            defines["PER_VERTEX"] = "1"
        if environment:
            defines["ENV_DIFFUSE"] = "1"
    if textured:
        defines["HAS_TEXTURE"] = "1"
    if vertex_colors:
        defines["HAS_VERTEX_COLOR"] = "1"
    if shadows and shading != "unlit":
        defines["RECEIVE_SHADOWS"] = str(len(shadows))
        for j, (kind, taps) in enumerate(shadows):
            defines[f"SHADOW_KIND_{j}"] = str(kind)
            defines[f"SHADOW_TAPS_{j}"] = str(taps)
    if material is not None and material.uv_matrix is not None:
        defines["UV_TRANSFORM"] = "1"
    if material is not None and material.uv_set == 1:
        defines["UV_SET_1"] = "1"
    if material is not None and material.other_uv_maps:
        defines["UV_OTHER"] = "1"
        for field_name in material.other_uv_maps:
            defines[OTHER_UV_DEFINES[field_name]] = "1"
    if material is not None and material.map_transforms:
        for field_name, _ in material.map_transforms:
            defines[MAP_TRANSFORMS[field_name][0]] = "1"
            if field_name not in material.other_uv_maps:
                defines["UV_RAW"] = "1"
    if material is not None and material.blend != "opaque":
        defines["TRANSPARENT" if material.transparent else "ALPHA_CUTOFF"] = "1"
        if material.alpha_texture is not None:
            defines["HAS_ALPHA_MAP"] = "1"
    return ProgramKey("lit", tuple(sorted(defines.items())))


def _environment_uniforms(env: EnvironmentParams | None,
                          defines: dict[str, str]) -> tuple[tuple[str, UniformValue], ...]:
    if env is None or not ("ENVIRONMENT" in defines or "ENV_DIFFUSE" in defines):
        return ()
    out: tuple[tuple[str, UniformValue], ...] = (("u_env_intensity", env.intensity),
                                                  ("u_env_rotation", env.rotation))
    if "ENVIRONMENT" in defines:
        out += (("u_env_lod", float(env.levels - 1)),)
    return out


def surface_uniforms(mat: MaterialParams, program: ProgramKey,
                     env: EnvironmentParams | None = None) -> tuple[tuple[str, UniformValue], ...]:
    """The per-draw uniforms of ``shaders/lit.*`` (an unlit program has no specular terms)."""
    defines = program.define_dict()
    base: tuple[tuple[str, UniformValue], ...] = (("u_mat_ambient", mat.ambient), ("u_mat_diffuse", mat.diffuse))
    if "UV_TRANSFORM" in defines and mat.uv_matrix is not None:
        base += (("u_uv_matrix", np.asarray(mat.uv_matrix, np.float32).tobytes()),)
    else:
        base += (("u_uv_scale", mat.uv_scale), ("u_uv_offset", mat.uv_offset))
    if "TRANSPARENT" in defines or "ALPHA_CUTOFF" in defines:
        base += (("u_opacity", mat.opacity),)
        if "ALPHA_CUTOFF" in defines:
            base += (("u_alpha_cutoff", float(mat.alpha_cutoff or 0.0)),)
        if "HAS_ALPHA_MAP" in defines:
            base += (("u_alpha_weights", ALPHA_WEIGHTS[mat.alpha_channel]),)
    if ("UNLIT", "1") in program.defines:
        return base
    if "PBR" in defines:
        emissive = tuple(float(c) * mat.emissive_strength for c in mat.emissive)
        base += (("u_base_color", mat.base), ("u_metallic", float(mat.metallic)),
                 ("u_roughness", float(max(MIN_ROUGHNESS, mat.roughness))), ("u_mat_emissive", emissive))
        if "HAS_NORMAL_MAP" in defines:
            base += (("u_normal_scale", float(mat.normal_scale)),)
        if "HAS_OCCLUSION_MAP" in defines:
            base += (("u_occlusion_strength", float(mat.occlusion_strength)),)
        for field_name, matrix in mat.map_transforms:
            define, uniform = MAP_TRANSFORMS[field_name]
            if define in defines:
                base += ((uniform, np.asarray(matrix, np.float32).tobytes()),)
        return base + _environment_uniforms(env, defines)
    return base + (("u_mat_specular", mat.specular), ("u_mat_shininess", mat.shininess),
                   ("u_mat_emissive", mat.emissive)) + _environment_uniforms(env, defines)


def surface_textures(mat: MaterialParams, program: ProgramKey | None = None,
                     env: EnvironmentParams | None = None) -> tuple[TextureBinding, ...]:
    out = []
    if mat.texture is not None:
        out.append(TextureBinding(TEXTURE_SLOT, "u_texture", mat.texture))
    if mat.alpha_texture is not None and mat.blend != "opaque":
        out.append(TextureBinding(ALPHA_MAP_SLOT, "u_alpha_map", mat.alpha_texture))
    defines = program.define_dict() if program is not None else {}
    if "PBR" in defines:
        for field_name, define, uniform, slot in PBR_MAPS:
            ref = getattr(mat, field_name)
            if ref is not None and define in defines:
                out.append(TextureBinding(slot, uniform, ref))
        out.append(TextureBinding(BRDF_LUT_SLOT, "u_brdf_lut", BrdfLutRef()))
    if env is not None and "ENVIRONMENT" in defines:
        out.append(TextureBinding(ENV_SPECULAR_SLOT, "u_env_specular", env.specular))
    if env is not None and ("ENVIRONMENT" in defines or "ENV_DIFFUSE" in defines):
        out.append(TextureBinding(ENV_IRRADIANCE_SLOT, "u_env_irradiance", env.irradiance))
    return tuple(out)


#: (image key, channel) -> the lowest value of that channel in 0..255 (``has_alpha``: 1 or 0);
#: a bounded LRU.
_IMAGE_ALPHA: OrderedDict[tuple[str, str], float] = OrderedDict()
_IMAGE_ALPHA_MAX = 4096


def _lowest(library: AssetLibrary, key: str, channel: Literal["a", "luma", "has_alpha"]) -> float:
    """The lowest alpha (``a``; 255 for an image without alpha) or luma of an image, or
    whether it has an alpha channel; computed once per file version."""
    hit = _IMAGE_ALPHA.get((key, channel))
    if hit is not None:
        _IMAGE_ALPHA.move_to_end((key, channel))
        return hit
    img = library.image(key)
    if channel == "has_alpha":
        low = 1.0 if img.has_alpha else 0.0
    elif channel == "a":
        low = float(img.pixels[..., 3].min()) if img.has_alpha else 255.0
    else:
        low = float((img.pixels[..., :3].astype(np.float32) @ np.array(ALPHA_WEIGHTS["luma"][:3], np.float32)).min())
    _IMAGE_ALPHA[(key, channel)] = low
    while len(_IMAGE_ALPHA) > _IMAGE_ALPHA_MAX:
        _IMAGE_ALPHA.popitem(last=False)
    return low


def _with_alpha(params: MaterialParams, library: AssetLibrary, opacity: float, cutoff: float | None,
                alpha_path: str | None) -> MaterialParams:
    """``params`` with its alpha fields: opacity, cutoff, the map_d texture and the blend mode."""
    below = opacity < 1.0
    if isinstance(params.texture, TextureRef) and _lowest(library, params.texture.key, "a") < 255.0:
        below = True
    alpha_tex: TextureRef | None = None
    channel: AlphaChannel = "a"
    if alpha_path is not None:
        key = library.image_key(Path(alpha_path))
        channel = "a" if _lowest(library, key, "has_alpha") else "luma"
        # luma of a white texel is 255 * (sum of the weights), a hair under 255: below 254.5 is below 1
        if _lowest(library, key, channel) < (255.0 if channel == "a" else 254.5):
            below = True
            clamp = params.texture.clamp if isinstance(params.texture, TextureRef) else False
            alpha_tex = TextureRef(key=key, srgb=False, clamp=clamp)
    blend: Blend = "opaque" if not below else ("cutoff" if cutoff is not None else "transparent")
    return replace(params, opacity=float(opacity), alpha_cutoff=cutoff, alpha_texture=alpha_tex,
                   alpha_channel=channel, blend=blend)


def _map_ref(library: AssetLibrary, path: Path | None, srgb: bool) -> TextureRef | None:
    """A pbr map's texture (linear unless ``srgb``), or None without a file."""
    return None if path is None else TextureRef(key=library.image_key(path), srgb=srgb)


def _params_from_scene(mat: m.Material, parsed: ParsedScene, library: AssetLibrary,
                       uv_scale: tuple[float, float] = (1.0, 1.0)) -> MaterialParams:
    tex: TextureRef | TargetRef | None = None
    if mat.texture is not None and mat.texture.startswith(m.TARGET_PREFIX):     # an offscreen view, opaque
        tex = TargetRef(target_name(mat.texture[len(m.TARGET_PREFIX):]))
    elif mat.texture is not None:
        tex = TextureRef(key=library.image_key(parsed.resolve(mat.texture)))
    def linear(path: str | None, srgb: bool = False) -> TextureRef | None:
        return _map_ref(library, None if path is None else parsed.resolve(path), srgb)
    params = MaterialParams(ambient=mat.ambient_color, diffuse=mat.diffuse, specular=mat.specular,
                            shininess=float(mat.shininess), emissive=mat.emissive, texture=tex, uv_scale=uv_scale,
                            base=mat.base, metallic=float(mat.metallic), roughness=float(mat.roughness),
                            metallic_roughness_texture=linear(mat.metallic_roughness_texture),
                            normal_texture=linear(mat.normal_texture), normal_scale=float(mat.normal_scale),
                            occlusion_texture=linear(mat.occlusion_texture),
                            occlusion_strength=float(mat.occlusion_strength),
                            emissive_texture=linear(mat.emissive_texture, srgb=True),
                            emissive_strength=float(mat.emissive_strength))
    return _with_alpha(params, library, float(mat.opacity), mat.alpha_cutoff, None)


def _params_from_mtl(mtl, library: AssetLibrary) -> MaterialParams:
    tex = None
    if mtl.texture:
        tex = TextureRef(key=library.image_key(Path(mtl.texture)), clamp=bool(mtl.texture_clamp))

    def linear(path: str | None, srgb: bool = False) -> TextureRef | None:
        return _map_ref(library, Path(path) if path else None, srgb)
    params = MaterialParams(ambient=tuple(mtl.ambient if mtl.ambient is not None else mtl.diffuse),
                            diffuse=tuple(mtl.diffuse), specular=tuple(mtl.specular),
                            shininess=float(mtl.shininess), emissive=tuple(mtl.emissive), texture=tex,
                            uv_scale=tuple(mtl.texture_scale), uv_offset=tuple(mtl.texture_offset),
                            base=tuple(mtl.diffuse),
                            metallic=float(mtl.metallic if mtl.metallic is not None else 0.0),
                            roughness=float(mtl.roughness if mtl.roughness is not None else 0.5),
                            roughness_texture=linear(mtl.roughness_texture),
                            metallic_texture=linear(mtl.metallic_texture),
                            normal_texture=linear(mtl.normal_texture),
                            emissive_texture=linear(mtl.emissive_texture, srgb=True))
    return _with_alpha(params, library, float(mtl.opacity), None, mtl.alpha_texture)


class Materials:
    """MaterialParams per (scene material name | MTL material | default), built once per compile."""

    def __init__(self, parsed: ParsedScene, library: AssetLibrary, materials: Mapping[str, m.Material]):
        self.parsed = parsed
        self.library = library
        self.materials = materials
        self._cache: dict = {}

    def scene(self, name: str | None, uv_scale: tuple[float, float] = (1.0, 1.0)) -> MaterialParams:
        key = ("scene", name, uv_scale)
        hit = self._cache.get(key)
        if hit is None:
            mat = self.materials[name] if name is not None else DEFAULT_MATERIAL
            hit = self._cache[key] = _params_from_scene(mat, self.parsed, self.library, uv_scale)
            if name is not None:
                self._check_maps(name, hit)
        return hit

    def _check_maps(self, name: str, params: MaterialParams) -> None:
        """Decode the pbr maps now: a bad one is reported at its scene key (file:line), the
        image's own message after it."""
        for field_name, *_ in PBR_MAPS:
            ref = getattr(params, field_name)
            if ref is None:
                continue
            try:
                self.library.image(ref.key)
            except AssetError as exc:
                line, col = self.parsed.marks.find(("materials", name, field_name))
                raise SceneError(Diagnostic(str(self.parsed.path), line, col, f"materials.{name}.{field_name}",
                                            exc.diagnostics[0].format())) from None

    def mtl(self, mesh_key: str, mtl) -> MaterialParams:
        key = ("mtl", mesh_key, mtl.name)
        hit = self._cache.get(key)
        if hit is None:
            hit = self._cache[key] = _params_from_mtl(mtl, self.library)
        return hit
