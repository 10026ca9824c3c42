"""Which loader reads which file: mesh and image formats registered by file extension.

``load_mesh_file`` is the one entry point the asset library uses for mesh files: it picks the
format by suffix (an unknown suffix is an AssetError listing the supported ones) and goes
through the disk cache unless told not to. The extension lists themselves live in
:mod:`.registry_names` so schema validation can use them without importing loaders, and
the :class:`~.meshformat.MeshFormat` record in :mod:`.meshformat`, which the disk cache
shares without importing this module.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import AssetError, Warnings
from . import obj as _obj
from . import ply as _ply
from . import stl as _stl
from .diskcache import MeshDiskCache
from .meshdata import MeshData
from .meshformat import MeshFormat
from .registry_names import IMAGE_EXTENSIONS, MESH_EXTENSIONS

if TYPE_CHECKING:                    # Pillow (30 ms of imports) only when an image is read
    from .images import ImageData

SUPPORTED_IMAGE_EXTENSIONS: tuple[str, ...] = IMAGE_EXTENSIONS


def _obj_dependencies(path: Path, data: bytes) -> list[Path]:
    from .mtl import mtllib_dependencies
    deps: list[Path] = []
    for _, rest in _obj.scan_mtllibs(data):
        deps.extend(mtllib_dependencies(path.parent, rest))
    return deps


OBJ_FORMAT = MeshFormat(
    name="Wavefront OBJ",
    extensions=(".obj",),
    read=_obj.read_obj_bytes,
    parse=_obj.parse_obj_geometry,
    finish=_obj.attach_materials,
    dependencies=_obj_dependencies,
    parser_version=lambda: _obj.PARSER_VERSION,
)

PLY_FORMAT = MeshFormat(
    name="PLY",
    extensions=(".ply",),
    read=_ply.read_ply_bytes,
    parse=_ply.parse_ply,
    finish=_ply.finish_mesh,
    dependencies=lambda path, data: [],
    parser_version=lambda: _ply.PARSER_VERSION,
)

STL_FORMAT = MeshFormat(
    name="STL",
    extensions=(".stl",),
    read=_stl.read_stl_bytes,
    parse=_stl.parse_stl,
    finish=_ply.finish_mesh,
    dependencies=lambda path, data: [],
    parser_version=lambda: _stl.PARSER_VERSION,
)

_MESH_FORMATS: dict[str, MeshFormat] = {}


def register_mesh_format(fmt: MeshFormat) -> None:
    for ext in fmt.extensions:
        _MESH_FORMATS[ext.lower()] = fmt


register_mesh_format(OBJ_FORMAT)
register_mesh_format(PLY_FORMAT)
register_mesh_format(STL_FORMAT)
assert set(_MESH_FORMATS) == set(MESH_EXTENSIONS), "registry_names.MESH_EXTENSIONS is stale"


def supported_mesh_extensions() -> tuple[str, ...]:
    return tuple(sorted(_MESH_FORMATS))


def mesh_format_for(path: str | Path) -> MeshFormat:
    p = Path(path)
    fmt = _MESH_FORMATS.get(p.suffix.lower())
    if fmt is None:
        what = f"'{p.suffix}'" if p.suffix else "no extension"
        raise AssetError.at(p, f"unsupported mesh format ({what}); supported: "
                               + " ".join(supported_mesh_extensions()))
    return fmt


def load_mesh_file(path: str | Path, warnings: Warnings, use_cache: bool = True,
                   disk_cache: MeshDiskCache | None = None) -> MeshData:
    """Load a mesh file by its extension, through the disk cache when ``use_cache``.

    ``disk_cache`` defaults to a :class:`MeshDiskCache` at the user cache folder.
    """
    p = Path(path)
    fmt = mesh_format_for(p)
    if not use_cache:
        mesh, links = fmt.parse(p, fmt.read(p), warnings)
        return fmt.finish(p, mesh, links, warnings)
    cache = disk_cache if disk_cache is not None else MeshDiskCache()
    return cache.load(p, fmt, warnings)


def load_image_file(path: str | Path, max_size: int | None = None) -> ImageData:
    """Load a texture; an unsupported extension is an AssetError listing the supported ones."""
    p = Path(path)
    if p.suffix.lower() not in SUPPORTED_IMAGE_EXTENSIONS:
        what = f"'{p.suffix}'" if p.suffix else "no extension"
        raise AssetError.at(p, f"unsupported image format ({what}); supported: "
                               + " ".join(SUPPORTED_IMAGE_EXTENSIONS))
    from .images import load_image
    return load_image(p) if max_size is None else load_image(p, max_size)
