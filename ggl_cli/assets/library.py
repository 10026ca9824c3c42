"""The CPU asset library: meshes and images by key, loaded once and kept across scenes.

Keys carry the file's identity and version (``path@mtime_ns:size``), so an edited file gets
a new key: the new version is loaded (and uploaded by the GPU caches) and the old one is
dropped. Built-in meshes are keyed ``builtin:<name>`` and always kept.

After each render :meth:`AssetLibrary.retain_only` keeps what the scene used; decoded meshes
and images it did not use stay *idle* up to a budget (``budget_mb``, default the
``GGL_ASSET_CACHE_MB`` environment variable or 256 MB; 0 drops them at once), least recently
used dropped first, so switching between scenes does not decode files again.
"""

from __future__ import annotations

import os
from collections.abc import Collection
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..budget import budget_bytes as parse_budget
from ..errors import AssetError, Warnings
from .meshdata import MeshData
from .models import GLTF_IMAGE_PREFIX, GLTF_MESH_PREFIX

if TYPE_CHECKING:
    from .diskcache import MeshDiskCache


def file_key(path: Path) -> str:
    try:
        st = os.stat(path)
    except OSError:
        return f"{path}@missing"
    return f"{path}@{st.st_mtime_ns}:{st.st_size}"


def key_path(key: str) -> Path:
    return Path(key.rsplit("@", 1)[0])


#: ``TANGENTS_PREFIX + mesh key``: that mesh with tangents (``MeshData.tangents``) in its vertex array.
TANGENTS_PREFIX = "tangents:"
#: ``FLAT_PREFIX + mesh key``: that mesh with every triangle flat (its own vertices, its face normal).
FLAT_PREFIX = "flat:"
BUDGET_ENV = "GGL_ASSET_CACHE_MB"
DEFAULT_BUDGET_MB = 256.0


def budget_bytes(mb: float | None = None) -> int:
    """``mb`` (or ``GGL_ASSET_CACHE_MB``, or the default) in bytes."""
    return parse_budget(mb, BUDGET_ENV, DEFAULT_BUDGET_MB, "asset cache budget", "drop at once")


def _nbytes(data) -> int:
    """The memory of a decoded mesh's or image's arrays (views of one array counted once)."""
    if hasattr(data, "nodes") and hasattr(data, "meshes"):      # a glTF Document
        from .models import document_bytes
        return document_bytes(data)
    roots: dict[int, int] = {}
    arrays = [getattr(data, name, None) for name in ("positions", "normals", "uvs", "colors", "indices", "pixels",
                                                "tangents", "uvs1", "color_alpha", "joints", "weights")]
    memo = getattr(data, "vertex_memo", None)          # a mesh's interleaved vertex array, once built
    if isinstance(memo, tuple) and len(memo) == 2:
        arrays.append(memo[1])
    for arr in arrays:
        if not isinstance(arr, np.ndarray):
            continue
        while isinstance(arr.base, np.ndarray):
            arr = arr.base
        roots[id(arr)] = int(arr.nbytes)
    return sum(roots.values())


@dataclass
class LibraryStats:
    mesh_loads: int = 0
    mesh_hits: int = 0
    image_loads: int = 0
    image_hits: int = 0
    evictions: int = 0      # idle CPU copies dropped by the budget (stale versions not counted)


@dataclass
class AssetLibrary:
    """Loads meshes and images for the compiler and the executor (one CPU copy per key)."""

    warnings: Warnings = field(default_factory=Warnings)
    use_disk_cache: bool = True
    stats: LibraryStats = field(default_factory=LibraryStats)
    _meshes: dict[str, MeshData] = field(default_factory=dict)
    _images: dict[str, object] = field(default_factory=dict)
    _models: dict[str, object] = field(default_factory=dict)    # glTF Documents by file key
    _mesh_warnings: dict[str, list] = field(default_factory=dict)
    _mesh_deps: dict[str, list] = field(default_factory=dict)
    disk_cache: MeshDiskCache | None = None
    budget_mb: float | None = None        # idle CPU copies kept (None: GGL_ASSET_CACHE_MB or 256)
    _used: dict[tuple[str, str], int] = field(default_factory=dict)   # (kind, key) -> last use
    _in_use: tuple[set[str], set[str]] = field(default_factory=lambda: (set(), set()))  # the last render's
    _tick: int = 0

    def __post_init__(self) -> None:
        self.budget = budget_bytes(self.budget_mb)

    def _touch(self, kind: str, key: str) -> None:
        self._tick += 1
        self._used[(kind, key)] = self._tick

    def mesh_key(self, mesh: str, base_dir: Path) -> str:
        from ..schema.models import BUILTIN_MESHES
        if mesh in BUILTIN_MESHES:
            return f"builtin:{mesh}"
        from ..io.paths import resolve_relative
        p = resolve_relative(base_dir, mesh)
        return "file:" + file_key(p.resolve())

    def mesh(self, key: str) -> MeshData:
        hit = self._meshes.get(key)
        if hit is not None and any(file_key(Path(d)) != k for d, k in self._mesh_deps.get(key, ())):
            hit = None                    # an MTL beside it changed: read the materials again
        if hit is not None:
            self._touch("mesh", key)
            self.stats.mesh_hits += 1
            for d in self._mesh_warnings.get(key, ()):   # a cached mesh still warns
                if d not in self.warnings.items:
                    self.warnings.items.append(d)
            return hit
        first = len(self.warnings.items)
        if key.startswith("builtin:"):
            from .primitives import builtin_mesh
            data = builtin_mesh(key[len("builtin:"):])
        elif key.startswith(TANGENTS_PREFIX):       # a mesh with per-vertex tangents (normal maps)
            from dataclasses import replace

            from .tangents import vertex_tangents
            base = self.mesh(key[len(TANGENTS_PREFIX):])
            tangents = self._file_tangents(key[len(TANGENTS_PREFIX):], base)
            if tangents is None:
                tangents = vertex_tangents(base.positions, base.normals, base.uvs, base.indices)
            data = replace(base, tangents=tangents, vertex_memo=None)
        elif key.startswith(FLAT_PREFIX):           # smooth: false
            from .facets import flat_shaded
            data = flat_shaded(self.mesh(key[len(FLAT_PREFIX):]))
        elif key.startswith(GLTF_MESH_PREFIX):       # one primitive of a glTF file
            data = self._gltf_primitive(key)
        elif key.startswith("file:"):
            from .registry import load_mesh_file
            path = key_path(key[len("file:"):])
            if self.use_disk_cache and self.disk_cache is None:
                from .diskcache import MeshDiskCache
                self.disk_cache = MeshDiskCache()     # one per library: its stats feed --stats
            data = load_mesh_file(path, self.warnings, use_cache=self.use_disk_cache,
                                  disk_cache=self.disk_cache)
        else:
            raise AssetError.at(key, "unknown mesh key")
        self.stats.mesh_loads += 1
        self._meshes[key] = data
        self._mesh_warnings[key] = list(self.warnings.items[first:])
        self._mesh_deps[key] = [(d, file_key(Path(d))) for d in data.dependencies]
        self._touch("mesh", key)
        return data

    def gltf(self, key: str):
        """The glTF 2.0 / GLB file under file key ``key``: a :class:`~ggl_cli.assets.gltf.document.Document`."""
        hit = self._models.get(key)
        if hit is not None and any(file_key(Path(d)) != k for d, k in self._mesh_deps.get(key, ())):
            hit = None                    # an external buffer or image changed
        if hit is not None:
            self._touch("model", key)
            self.stats.mesh_hits += 1
            return hit
        from .gltf import load_gltf
        first = len(self.warnings.items)
        doc = load_gltf(key_path(key[len("file:"):]), self.warnings)
        self.stats.mesh_loads += 1
        self._models[key] = doc
        self._mesh_warnings[key] = list(self.warnings.items[first:])
        self._mesh_deps[key] = [(d, file_key(Path(d))) for d in doc.dependencies]
        self._touch("model", key)
        return doc

    def _gltf_primitive(self, key: str) -> MeshData:
        """One primitive as a MeshData: through the disk cache (its triangulation, flat normals
        and interleaved vertices stored per primitive) unless morphed by a frame's weights."""
        from .gltf.primitives import morphed, primitive_mesh
        from .models import parse_primitive_key
        fkey, mi, pi, weights = parse_primitive_key(key)
        source = str(key_path(fkey[len("file:"):]))

        def make() -> MeshData:
            prim = self.gltf(fkey).meshes[mi].primitives[pi]
            material = None if prim.material is None else str(prim.material)
            if weights:
                pos, nrm = morphed(prim, np.asarray(weights, np.float32))
                return primitive_mesh(prim, source, material, pos, nrm)
            return primitive_mesh(prim, source, material)
        if weights or not self.use_disk_cache:
            return make()
        if self.disk_cache is None:
            from .diskcache import MeshDiskCache
            self.disk_cache = MeshDiskCache()
        from .gltf import GLTF_PARSER_VERSION, gltf_dependencies
        from .meshformat import MeshFormat
        from .models import PRIMITIVE_VERSION
        fmt = MeshFormat(name="glTF primitive", extensions=(".gltf", ".glb"), read=_read_model_bytes,
                         parse=lambda p, data, w: (make(), []), finish=lambda p, mesh, links, w: mesh,
                         dependencies=lambda p, data: list(gltf_dependencies(p)),
                         parser_version=lambda: GLTF_PARSER_VERSION * 1000 + PRIMITIVE_VERSION)
        return self.disk_cache.load(Path(source), fmt, self.warnings, part=f"{mi}/{pi}")

    def _file_tangents(self, key: str, mesh: MeshData):
        """A glTF primitive's own TANGENT attribute, when it has one that fits ``mesh``."""
        if not key.startswith(GLTF_MESH_PREFIX):
            return None
        from .gltf.primitives import file_tangents
        from .models import parse_primitive_key
        fkey, mi, pi, weights = parse_primitive_key(key)
        if weights:
            return None
        return file_tangents(self.gltf(fkey).meshes[mi].primitives[pi], mesh)

    def loaded_model(self, key: str):
        """The glTF Document under file key ``key`` if it is loaded (no loading, no stats)."""
        return self._models.get(key)

    def loaded_mesh(self, key: str) -> MeshData | None:
        """The mesh under ``key`` if it is loaded (no loading, no stats)."""
        return self._meshes.get(key)

    def add_mesh(self, key: str, data: MeshData) -> None:
        """Provide a mesh directly (API use: generated geometry under a ``builtin:`` or own key)."""
        self._meshes[key] = data

    def image_key(self, path: Path) -> str:
        return file_key(path.resolve())

    def image(self, key: str):
        """An 8-bit texture image: :class:`~ggl_cli.assets.images.ImageData`."""
        from .images import load_image
        if key.startswith(GLTF_IMAGE_PREFIX):          # an image inside a glTF file
            return self._decoded(key, lambda _p: self._gltf_image(key))
        return self._decoded(key, load_image)

    def _gltf_image(self, key: str):
        from .images import load_image
        from .models import parse_image_key
        fkey, index = parse_image_key(key)
        doc = self.gltf(fkey)
        img = doc.images[index]
        where = f"{doc.path}: images[{index}]"
        if img.path is not None:                   # a WebP file beside the model (EXT_texture_webp)
            from .files import stat_asset_file
            stat_asset_file(Path(img.path), missing="image file not found", unreadable="cannot read image",
                            directory="is a directory, not an image")
            return load_image(img.path, data=Path(img.path).read_bytes())
        return load_image(where, data=img.data or b"")

    def hdr_image(self, key: str):
        """A linear high-dynamic-range image (``.hdr``, ``.exr``): :class:`~ggl_cli.assets.hdr.HdrImage`."""
        from .hdr import load_hdr
        return self._decoded(key, load_hdr)

    def _decoded(self, key: str, load):
        hit = self._images.get(key)
        if hit is not None:
            self._touch("image", key)
            self.stats.image_hits += 1
            return hit
        data = load(key_path(key))
        self.stats.image_loads += 1
        self._images[key] = data
        self._touch("image", key)
        return data

    def any_image(self, key: str):
        """:meth:`hdr_image` for an HDR file, else :meth:`image` (skyboxes and environments take both)."""
        from .registry_names import HDR_EXTENSIONS
        if key_path(key).suffix.lower() in HDR_EXTENSIONS:
            return self.hdr_image(key)
        return self.image(key)

    def retain_only(self, mesh_keys: set[str], image_keys: set[str]) -> None:
        """After a render: keep what it used (``mesh_keys``, ``image_keys``); drop older
        versions of edited files; keep the rest idle within the budget, least recently used
        dropped first."""
        self._in_use = (set(mesh_keys), set(image_keys))
        self._drop_stale()
        idle = sorted((self._used.get((kind, k), 0), kind, k, _nbytes(v))
                      for kind, k, v in self._idle(*self._in_use))
        total = sum(n for *_, n in idle)
        for _, kind, k, n in idle:
            if total <= self.budget:
                break
            total -= n
            self._forget(kind, k)
            self.stats.evictions += 1

    def trim(self) -> None:
        """Drop every idle CPU copy: keep only what the last :meth:`retain_only` was told is in
        use (and built-in meshes)."""
        for kind, k, _ in list(self._idle(*self._in_use)):
            self._forget(kind, k)

    def release_unused(self, mesh_keys: Collection[str], image_keys: Collection[str]) -> dict[str, int]:
        """Drop now every CPU copy outside the given keys (built-in meshes stay), in use by the
        last render or not: for a caller that knows what comes next (shots). Returns how many
        meshes and images were dropped."""
        gone = list(self._idle(mesh_keys, image_keys))
        for kind, k, _ in gone:
            self._forget(kind, k)
        self._in_use = (self._in_use[0] & set(mesh_keys), self._in_use[1] & set(image_keys))
        return {"meshes": sum(kind == "mesh" for kind, _, _ in gone),
                "images": sum(kind == "image" for kind, _, _ in gone)}

    def idle_bytes(self, mesh_keys: Collection[str] = (), image_keys: Collection[str] = ()) -> int:
        """Bytes of the decoded meshes and images outside the given keys (built-ins not counted)."""
        return sum(_nbytes(v) for _, _, v in self._idle(mesh_keys, image_keys))

    def _idle(self, mesh_keys: Collection[str], image_keys: Collection[str]):
        """(kind, key, data) of the decoded meshes and images outside the given keys (built-ins are
        never idle)."""
        for kind, store, keep in (("mesh", self._meshes, mesh_keys), ("image", self._images, image_keys),
                                  ("model", self._models, mesh_keys)):
            for k, v in store.items():
                if k not in keep and not k.startswith("builtin:"):
                    yield kind, k, v

    def _store(self, kind: str) -> dict:
        stores: dict[str, dict] = {"mesh": self._meshes, "image": self._images, "model": self._models}
        return stores[kind]

    def _forget(self, kind: str, key: str) -> None:
        del self._store(kind)[key]
        self._used.pop((kind, key), None)
        if kind in ("mesh", "model"):
            self._mesh_deps.pop(key, None)
            self._mesh_warnings.pop(key, None)

    def _drop_stale(self) -> None:
        """Of several versions of one file, keep the most recently used."""
        for kind in ("mesh", "image", "model"):
            newest: dict[str, tuple[int, str]] = {}
            stale: list[str] = []
            for k in self._store(kind):
                if k.startswith("builtin:") or "@" not in k:
                    continue
                path, used = k.rsplit("@", 1)[0], self._used.get((kind, k), 0)
                prev = newest.get(path)
                if prev is None:
                    newest[path] = (used, k)
                elif used > prev[0]:
                    stale.append(prev[1])
                    newest[path] = (used, k)
                else:
                    stale.append(k)
            for k in stale:
                self._forget(kind, k)


def _read_model_bytes(path: Path) -> bytes:
    """A glTF file's bytes (for its disk-cache key); the reader's own checks already passed."""
    from .files import read_mesh_bytes
    return read_mesh_bytes(path, "glTF")
