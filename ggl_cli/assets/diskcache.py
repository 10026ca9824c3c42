"""On-disk cache of parsed meshes, so a big OBJ is parsed once, not on every render.

Owns the cache folder (``$XDG_CACHE_HOME/ggl/meshes``, else ``~/.cache/ggl/meshes``), the
entry format and the rules for trusting an entry:

- An entry's key is the sha256 of the parser version, the mesh file's bytes and, for each
  file it depends on (its MTL files), that file's name and bytes (or "missing"). An edited
  OBJ or MTL, a newly created MTL, or a new parser version all give a new key.
- Each entry is one uncompressed ``.npz`` (arrays plus a JSON ``meta`` member holding groups,
  mtllib records and the warnings the parse produced), written to a temporary file and moved
  into place with ``os.replace``, so readers never see half an entry. Warnings are re-emitted
  on every hit.
- To avoid re-hashing a 100 MB file on every hit, a small index file remembers, per absolute
  path, the key last computed together with the ``stat`` signature (size, mtime_ns,
  ctime_ns, inode, device) of the mesh and of each dependency. When all signatures still
  match, the key is reused without reading the file (the same trust ``git`` and ``make``
  place in ``stat``); any change falls back to hashing.
- An entry that can't be read or fails validation is counted in ``stats.corrupt``, deleted
  and rebuilt. Failing to write the cache (read-only disk...) never fails a load.

Nothing here is global: pass a :class:`CacheStats` into :class:`MeshDiskCache` to observe it.
Materials are not cached: MTL files are small and are re-read on every load, so texture
files appearing or disappearing are always noticed.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..errors import Warnings
from ..writers.atomic import atomic_file, write_bytes_atomic
from .meshdata import MeshData, MeshGroup
from .meshformat import MeshFormat

CACHE_FORMAT = 1          # layout of the entry files themselves


@dataclass
class CacheStats:
    """Counters for one :class:`MeshDiskCache` (or several sharing this object)."""

    hits: int = 0
    misses: int = 0
    writes: int = 0
    corrupt: int = 0          # entries that were unreadable or invalid, and got rebuilt
    write_errors: int = 0     # entries that could not be written (the load still succeeded)


def default_cache_root() -> Path:
    """``$XDG_CACHE_HOME/ggl/meshes`` (an absolute XDG_CACHE_HOME only), else ``~/.cache``."""
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    base = Path(xdg) if xdg and os.path.isabs(xdg) else Path.home() / ".cache"
    return base / "ggl" / "meshes"


def _sig(path: Path) -> list[int] | None:
    try:
        st = os.stat(path)
    except OSError:
        return None
    return [st.st_size, st.st_mtime_ns, st.st_ctime_ns, st.st_ino, st.st_dev]


class MeshDiskCache:
    """Parsed meshes on disk, keyed by content. ``root`` defaults to :func:`default_cache_root`."""

    def __init__(self, root: str | Path | None = None, stats: CacheStats | None = None):
        self.root = Path(root) if root is not None else default_cache_root()
        self.stats = stats if stats is not None else CacheStats()

    # ------------------------------------------------------------------ keys

    @staticmethod
    def content_key(parser_version: int, data: bytes, deps: list[Path]) -> str:
        h = hashlib.sha256()
        h.update(f"ggl-mesh:{CACHE_FORMAT}:{parser_version}\0".encode())
        h.update(len(data).to_bytes(8, "little"))
        h.update(data)
        for d in deps:
            h.update(b"\0dep\0" + os.fsencode(str(d)) + b"\0")
            try:
                h.update(Path(d).read_bytes())
            except OSError:
                h.update(b"\0missing\0")
        return h.hexdigest()

    def entry_path(self, key: str) -> Path:
        return self.root / key[:2] / f"{key}.npz"

    def _index_path(self, abspath: str) -> Path:
        return self.root / "index" / (hashlib.sha256(abspath.encode()).hexdigest()[:40] + ".json")

    # ------------------------------------------------------------------ loading

    def load(self, path: str | Path, fmt: MeshFormat, warnings: Warnings) -> MeshData:
        """Load ``path`` with ``fmt``, from the cache when a valid entry exists."""
        p = Path(path)
        abspath = os.path.abspath(p)
        version = fmt.parser_version()
        sig = _sig(p)
        key = self._key_from_index(abspath, sig, version) if sig is not None else None
        data = None
        index_record = None
        if key is None:
            data = fmt.read(p)                      # raises the proper AssetError if unreadable
            deps = fmt.dependencies(p, data)
            dep_sigs = [[os.path.abspath(d), _sig(d)] for d in deps]
            key = self.content_key(version, data, deps)
            index_record = {"path": abspath, "sig": sig, "deps": dep_sigs, "key": key,
                            "version": version}
        entry = self._read_entry(key)
        if entry is None:
            self.stats.misses += 1
            if data is None:
                data = fmt.read(p)
            rec = Warnings()
            mesh, links = fmt.parse(p, data, rec)
            items = [(d.file, d.line, d.message) for d in rec.items]
            self._write_entry(key, mesh, links, items, str(p))
        else:
            self.stats.hits += 1
            mesh, links, items, stored_source = entry
            items = [(str(p) if f == stored_source else f, line, msg) for f, line, msg in items]
        if index_record is not None:
            self._write_json(self._index_path(abspath), index_record)
        for f, line, msg in items:
            warnings.warn(f, msg, line)
        return fmt.finish(p, replace(mesh, source=str(p)), links, warnings)

    def _key_from_index(self, abspath: str, sig: list[int], version: int) -> str | None:
        try:
            rec = json.loads(self._index_path(abspath).read_text("utf-8"))
            if (rec.get("path") != abspath or rec.get("sig") != sig
                    or rec.get("version") != version):
                return None
            for dep, dsig in rec.get("deps", []):
                if _sig(Path(dep)) != dsig:
                    return None
            key = rec["key"]
            return key if isinstance(key, str) and len(key) == 64 else None
        except (OSError, ValueError, KeyError, TypeError):
            return None

    # ------------------------------------------------------------------ entries

    def _read_entry(self, key: str):
        path = self.entry_path(key)
        if not path.is_file():
            return None
        try:
            with np.load(path, allow_pickle=False) as z:
                meta = json.loads(bytes(z["meta"]).decode("utf-8"))
                arrays = {k: z[k] for k in ("positions", "normals", "uvs", "indices")}
                colors = z["colors"] if "colors" in z.files else None
            mesh, links, items, source = self._validate(meta, arrays, colors, key)
            return mesh, links, items, source
        except Exception:          # any damage at all: forget the entry, parse again
            self.stats.corrupt += 1
            try:
                path.unlink()
            except OSError:
                pass
            return None

    @staticmethod
    def _validate(meta: dict, a: dict, colors, key: str):
        if meta.get("format") != CACHE_FORMAT or meta.get("key") != key:
            raise ValueError("entry does not match its key")
        pos, nrm, uv, idx = a["positions"], a["normals"], a["uvs"], a["indices"]
        n = pos.shape[0]
        ok = (pos.dtype == np.float32 and pos.shape == (n, 3) and nrm.dtype == np.float32
              and nrm.shape == (n, 3) and uv.dtype == np.float32 and uv.shape == (n, 2)
              and idx.dtype == np.uint32 and idx.ndim == 2 and idx.shape[1] == 3)
        if colors is not None:
            ok = ok and colors.dtype == np.float32 and colors.shape == (n, 3)
        if not ok:
            raise ValueError("bad array shapes")
        if idx.size and int(idx.max()) >= n:
            raise ValueError("index out of range")
        groups = tuple(MeshGroup(g[0], int(g[1]), int(g[2])) for g in meta["groups"])
        covered = 0
        for g in groups:
            if g.start != covered or g.count < 0 or not (g.material is None
                                                         or isinstance(g.material, str)):
                raise ValueError("bad groups")
            covered += g.count
        if covered != idx.shape[0]:
            raise ValueError("groups do not cover the triangles")
        mesh = MeshData(positions=pos, normals=nrm, uvs=uv, indices=idx, colors=colors,
                        groups=groups, materials={}, source=meta["source"],
                        source_positions=int(meta["source_positions"]))
        links = [(int(line), str(text)) for line, text in meta["links"]]
        items = [(str(f), int(line), str(msg)) for f, line, msg in meta["warnings"]]
        return mesh, links, items, meta["source"]

    def _write_entry(self, key: str, mesh: MeshData, links, items, source: str) -> None:
        meta = {
            "format": CACHE_FORMAT, "key": key, "source": source,
            "source_positions": mesh.source_positions,
            "groups": [[g.material, g.start, g.count] for g in mesh.groups],
            "links": [list(x) for x in links], "warnings": [list(x) for x in items],
        }
        arrays: dict[str, np.ndarray] = {
            "positions": np.ascontiguousarray(mesh.positions, np.float32),
            "normals": np.ascontiguousarray(mesh.normals, np.float32),
            "uvs": np.ascontiguousarray(mesh.uvs, np.float32),
            "indices": np.ascontiguousarray(mesh.indices, np.uint32),
            "meta": np.frombuffer(json.dumps(meta).encode("utf-8"), np.uint8),
        }
        if mesh.colors is not None:
            arrays["colors"] = np.ascontiguousarray(mesh.colors, np.float32)
        try:
            with atomic_file(self.entry_path(key), make_parents=True) as f:
                np.savez(f, allow_pickle=True, **arrays)   # the default, named: else mypy matches **arrays to it
            self.stats.writes += 1
        except OSError:                      # a read-only or full cache never fails a render
            self.stats.write_errors += 1

    def _write_json(self, path: Path, obj: dict) -> None:
        try:
            write_bytes_atomic(path, json.dumps(obj).encode("utf-8"), make_parents=True)
        except OSError:
            self.stats.write_errors += 1

