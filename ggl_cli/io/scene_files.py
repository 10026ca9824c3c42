"""Every file a scene reads, in one place: used by validation (``ggl check``: each named file
must exist), ``Renderer.render`` (``RenderResult.asset_files``, ``--stats``), the watcher
(which files to watch, also for a scene that failed to validate) and the disk cache's
dependency tracking (through each mesh's ``dependencies``).

:func:`declared_files` lists what the scene text names (meshes, material textures, skybox images, particle
sprites, overlay images and fonts) with where it is named; it reads a validated scene or the raw YAML data
alike, so a scene that failed validation still has its files watched. :func:`scene_files` adds what the loaded
assets read in turn: each OBJ's MTL files and their textures.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .paths import resolve_relative

Loc = tuple
#: Material keys naming image files (CONTRACT.md): the base colour texture and the pbr maps.
MATERIAL_TEXTURE_KEYS = ("texture", "metallic_roughness_texture", "normal_texture", "occlusion_texture",
                         "emissive_texture")


@dataclass(frozen=True)
class SceneFile:
    path: Path          # resolved against the scene's folder (not made absolute)
    kind: str           # "mesh" | "texture" | "skybox" | "environment" | "image" (an overlay sprite) | "font"
    loc: Loc            # where the scene names it, e.g. ("objects", 2, "mesh")
    written: str        # the value as the scene writes it


def is_mesh_path(mesh: str) -> bool:
    """A ``mesh:`` value that names a file rather than a built-in mesh."""
    return "." in Path(mesh).name or "/" in mesh or "\\" in mesh


def _get(node: Any, key: str) -> Any:
    if isinstance(node, dict):
        return node.get(key)
    return getattr(node, key, None)


def _objects(objs: Any, loc: Loc) -> Iterator[tuple[Any, Loc]]:
    if not isinstance(objs, (list, tuple)):
        return
    for i, obj in enumerate(objs):
        here = loc + (i,)
        yield obj, here
        yield from _objects(_get(obj, "children"), here + ("children",))


def _skybox_files(sky: Any, base_dir: Path) -> list[SceneFile]:
    """A skybox's images: the faces (as the scene names them; a validated scene's are px nx py
    ny pz nz), or the one cross, strip or equirect image."""
    if sky is None:
        return []
    out: list[SceneFile] = []
    faces = _get(sky, "faces")
    if isinstance(faces, dict):
        for face, img in faces.items():
            if isinstance(img, str) and img.strip():
                out.append(SceneFile(resolve_relative(base_dir, img), "skybox", ("skybox", "faces", face), img))
    for form in ("cross", "strip", "equirect"):
        img = _get(sky, form)
        if isinstance(img, str) and img.strip():
            out.append(SceneFile(resolve_relative(base_dir, img), "skybox", ("skybox", form), img))
    return out


def declared_files(scene: Any, base_dir: Path) -> list[SceneFile]:
    """The files a scene (a validated ``Scene`` or its raw YAML mapping) names, in file order."""
    out: list[SceneFile] = []
    mats = _get(scene, "materials")
    if isinstance(mats, dict):
        for name, mat in mats.items():
            for key in MATERIAL_TEXTURE_KEYS:
                tex = _get(mat, key)
                if isinstance(tex, str) and tex.strip() and not (key == "texture" and tex.startswith("target:")):
                    out.append(SceneFile(resolve_relative(base_dir, tex), "texture", ("materials", name, key), tex))
    out.extend(_skybox_files(_get(scene, "skybox"), base_dir))
    env = _get(scene, "environment")
    source = _get(env, "source") if env is not None else None
    if isinstance(source, str) and source.strip() and source != "skybox":
        out.append(SceneFile(resolve_relative(base_dir, source), "environment", ("environment", "source"), source))
    for obj, loc in _objects(_get(scene, "objects"), ("objects",)):
        mesh = _get(obj, "mesh")
        if isinstance(mesh, str) and mesh.strip() and is_mesh_path(mesh):
            out.append(SceneFile(resolve_relative(base_dir, mesh), "mesh", loc + ("mesh",), mesh))
    systems = _get(scene, "particles")
    if isinstance(systems, (list, tuple)):
        for i, system in enumerate(systems):
            tex = _get(system, "texture")
            if isinstance(tex, str) and tex.strip():
                out.append(SceneFile(resolve_relative(base_dir, tex), "texture", ("particles", i, "texture"), tex))
    layers = _get(scene, "overlay")
    if isinstance(layers, (list, tuple)):          # overlay sprites and text fonts
        for i, layer in enumerate(layers):
            for key, kind in (("image", "image"), ("font", "font")):
                value = _get(layer, key)
                if isinstance(value, str) and value.strip():
                    out.append(SceneFile(resolve_relative(base_dir, value), kind, ("overlay", i, key), value))
    return out


def scene_files(scene: Any, base_dir: Path, library=None, texture_keys=()) -> list[Path]:
    """Every file the scene reads, absolute and sorted: the declared files, and with an
    :class:`~ggl_cli.assets.library.AssetLibrary` the MTL files and textures of the meshes it
    has loaded; ``texture_keys`` adds image keys a compiled frame used."""
    from ..assets.library import key_path
    files: set[Path] = set()
    for f in declared_files(scene, base_dir):
        files.add(Path(os.path.abspath(f.path)))
        if f.kind == "mesh" and library is not None:
            key = library.mesh_key(f.written, base_dir)
            doc = library.loaded_model(key)          # a glTF file: its buffers and image files
            if doc is not None:
                files.update(Path(os.path.abspath(p)) for p in doc.dependencies)
                continue
            data = library.loaded_mesh(key)
            if data is not None:
                files.update(Path(os.path.abspath(p)) for p in data.dependencies)
                files.update(Path(os.path.abspath(mt.texture)) for mt in data.materials.values() if mt.texture)
    from ..assets.models import GLTF_IMAGE_PREFIX
    files.update(Path(os.path.abspath(key_path(k))) for k in texture_keys
                 if not k.startswith(GLTF_IMAGE_PREFIX))     # images inside a glTF file: that file
    return sorted(files)
