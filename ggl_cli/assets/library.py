"""The CPU asset library: meshes and images by key, loaded once and kept while in use.

Keys carry the file's identity and version (``path@mtime_ns:size``), so an edited file gets
a new key: the GPU caches upload the new version and release the old one when no frame uses
it any more. Built-in meshes are keyed ``builtin:<name>``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import AssetError, Warnings
from .meshdata import MeshData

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


@dataclass
class LibraryStats:
    mesh_loads: int = 0
    mesh_hits: int = 0
    image_loads: int = 0
    image_hits: int = 0


@dataclass
class AssetLibrary:
    """Loads meshes and images for the compiler and the executor (one CPU copy per key)."""

    warnings: Warnings = field(default_factory=Warnings)
    use_disk_cache: bool = True
    stats: LibraryStats = field(default_factory=LibraryStats)
    _meshes: dict[str, MeshData] = field(default_factory=dict)
    _images: dict[str, object] = field(default_factory=dict)
    _mesh_warnings: dict[str, list] = field(default_factory=dict)
    _mesh_deps: dict[str, list] = field(default_factory=dict)
    disk_cache: MeshDiskCache | None = None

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
            self.stats.mesh_hits += 1
            for d in self._mesh_warnings.get(key, ()):   # a cached mesh still warns
                if d not in self.warnings.items:
                    self.warnings.items.append(d)
            return hit
        first = len(self.warnings.items)
        if key.startswith("builtin:"):
            from .primitives import builtin_mesh
            data = builtin_mesh(key[len("builtin:"):])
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
        return data

    def loaded_mesh(self, key: str) -> MeshData | None:
        """The mesh under ``key`` if it is loaded (no loading, no stats)."""
        return self._meshes.get(key)

    def add_mesh(self, key: str, data: MeshData) -> None:
        """Provide a mesh directly (API use: generated geometry under a ``builtin:`` or own key)."""
        self._meshes[key] = data

    def image_key(self, path: Path) -> str:
        return file_key(path.resolve())

    def image(self, key: str):
        hit = self._images.get(key)
        if hit is not None:
            self.stats.image_hits += 1
            return hit
        from .images import load_image
        data = load_image(key_path(key))
        self.stats.image_loads += 1
        self._images[key] = data
        return data

    def retain_only(self, mesh_keys: set[str], image_keys: set[str]) -> None:
        """Forget CPU copies no longer referenced (after a scene edit)."""
        for k in [k for k in self._meshes if k not in mesh_keys and not k.startswith("builtin:")]:
            del self._meshes[k]
            self._mesh_deps.pop(k, None)
            self._mesh_warnings.pop(k, None)
        for k in [k for k in self._images if k not in image_keys]:
            del self._images[k]
