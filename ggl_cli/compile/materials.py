"""Materials and surface programs: a scene material, an OBJ's MTL material or the default,
resolved to :class:`MaterialParams` once per compile; the ``lit`` program key for a shading
mode; and a material's per-draw uniforms and texture slots."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from ..assets.library import AssetLibrary
from ..renderlist import MAX_LIGHTS, MaterialParams, ProgramKey, TextureBinding, TextureRef, UniformValue
from ..schema import models as m
from ..schema.validate import ParsedScene

DEFAULT_MATERIAL = m.Material()


def surface_program(shading: str, textured: bool, vertex_colors: bool) -> ProgramKey:
    """``shaders/lit.*`` with the defines of a shading mode."""
    defines: dict[str, str] = {"MAX_LIGHTS": str(MAX_LIGHTS)}
    if shading == "unlit":
        defines["UNLIT"] = "1"
    else:
        defines["SPECULAR_" + ("PHONG" if shading.startswith("phong") else "BLINN")] = "1"
        if shading.endswith("_vertex"):
            defines["PER_VERTEX"] = "1"
    if textured:
        defines["HAS_TEXTURE"] = "1"
    if vertex_colors:
        defines["HAS_VERTEX_COLOR"] = "1"
    return ProgramKey("lit", tuple(sorted(defines.items())))


def surface_uniforms(mat: MaterialParams, program: ProgramKey) -> tuple[tuple[str, UniformValue], ...]:
    """The per-draw uniforms of ``shaders/lit.*`` (an unlit program has no specular terms)."""
    base = (("u_mat_ambient", mat.ambient), ("u_mat_diffuse", mat.diffuse),
            ("u_uv_scale", mat.uv_scale), ("u_uv_offset", mat.uv_offset))
    if ("UNLIT", "1") in program.defines:
        return base
    return base + (("u_mat_specular", mat.specular), ("u_mat_shininess", mat.shininess),
                   ("u_mat_emissive", mat.emissive))


def surface_textures(mat: MaterialParams) -> tuple[TextureBinding, ...]:
    return (TextureBinding(0, "u_texture", mat.texture),) if mat.texture is not None else ()


def _params_from_scene(mat: m.Material, parsed: ParsedScene, library: AssetLibrary,
                       uv_scale: tuple[float, float] = (1.0, 1.0)) -> MaterialParams:
    tex = None
    if mat.texture is not None:
        tex = TextureRef(key=library.image_key(parsed.resolve(mat.texture)))
    return MaterialParams(ambient=mat.ambient_color, diffuse=mat.diffuse, specular=mat.specular,
                          shininess=float(mat.shininess), emissive=mat.emissive, texture=tex, uv_scale=uv_scale)


def _params_from_mtl(mtl, library: AssetLibrary) -> MaterialParams:
    tex = None
    if mtl.texture:
        tex = TextureRef(key=library.image_key(Path(mtl.texture)), clamp=bool(mtl.texture_clamp))
    return MaterialParams(ambient=tuple(mtl.ambient if mtl.ambient is not None else mtl.diffuse),
                          diffuse=tuple(mtl.diffuse), specular=tuple(mtl.specular),
                          shininess=float(mtl.shininess), emissive=tuple(mtl.emissive), texture=tex,
                          uv_scale=tuple(mtl.texture_scale), uv_offset=tuple(mtl.texture_offset))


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
        return hit

    def mtl(self, mesh_key: str, mtl) -> MaterialParams:
        key = ("mtl", mesh_key, mtl.name)
        hit = self._cache.get(key)
        if hit is None:
            hit = self._cache[key] = _params_from_mtl(mtl, self.library)
        return hit
