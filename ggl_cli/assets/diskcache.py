"""On-disk cache of parsed meshes, so a big OBJ is parsed once, not on every render.

Owns the cache folder (``$XDG_CACHE_HOME/ggl/meshes``, else ``~/.cache/ggl/meshes``), the
entry format, the rules for trusting an entry, and the size cap:

- An entry's key is the sha256 of the entry format, the parser version, the mesh file's
  bytes and, for each file it depends on (its MTL files), that file's name and bytes (or
  "missing"). An edited OBJ or MTL, a newly created MTL, or a new parser version all give a
  new key.
- Each entry is one file ``<key[:2]>/<key>.gglmesh``: a JSON header (groups, mtllib records,
  the warnings the parse produced, the bounding sphere, where each array lies) followed by
  the raw little-endian arrays, each 64-byte aligned: the interleaved vertex array (position,
  normal, uv, then the mesh's other streams: the GPU layout, named in the header) and the
  indices (triangles, lines or points: the header's ``mode``). A hit on a big entry (from
  :data:`MMAP_MIN_BYTES`) memory-maps the file, so nothing is copied or decoded: the mesh's
  arrays are read-only views of the page cache (each map holds a file descriptor, so small
  entries are read instead).
  Entries are written to a temporary file and moved into place with ``os.replace``, so
  readers never see half an entry (and a mapped entry that is replaced or deleted stays
  intact for whoever has it mapped). Warnings are re-emitted on every hit.
- To avoid re-hashing a 100 MB file on every hit, a small index file remembers, per absolute
  path, the key last computed together with the ``stat`` signature (size, mtime_ns,
  ctime_ns, inode, device) of the mesh and of each dependency. When all signatures still
  match, the key is reused without reading the file (the same trust ``git`` and ``make``
  place in ``stat``); any change falls back to hashing.
- An entry that fails validation (damaged, truncated, not an entry) is counted in
  ``stats.corrupt``, deleted and rebuilt; one that can't be opened (an I/O error) is a plain
  miss and is left alone. Failing to write the cache (read-only disk...) never fails a load.
- **Size cap** (``GGL_CACHE_MAX_MB``, default :data:`DEFAULT_MAX_MB`): a hit sets the mtime
  of its entry and index file to now, so mtime is "last used". After a write that takes the
  folder over the cap, the least recently used files are deleted, oldest first, until it is
  at :data:`PRUNE_TO` of the cap. Only finished files are candidates: a temporary file
  another process is still writing is never touched (only ones left over for an hour by a
  killed process). One process prunes at a time (``flock`` on the folder; another waits
  for it, up to :data:`PRUNE_LOCK_WAIT_S`, then scans afresh, or skips its turn); deleting
  an entry another process is reading is safe, as the reader has it open or mapped. An
  entry larger than the whole cap is not stored.

Nothing here is global: pass a :class:`CacheStats` into :class:`MeshDiskCache` to observe it.
Materials are not cached: MTL files are small and are re-read on every load, so texture
files appearing or disappearing are always noticed. :func:`cache_info` and
:func:`clear_cache` are what ``ggl cache info`` / ``ggl cache clear`` print.
"""

from __future__ import annotations

import hashlib
import json
import math
import mmap
import os
import re
import time
from collections.abc import Collection, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..errors import Warnings
from ..writers.atomic import atomic_file, write_bytes_atomic
from .files import is_regular_file
from .meshdata import MODE_WIDTH, VERTEX_STREAMS, MeshData, MeshGroup
from .meshformat import MeshFormat

CACHE_FORMAT = 2          # layout of the entry files themselves (1: .npz)
ENTRY_SUFFIX = ".gglmesh"
#: Entries of this format: meshes and prefiltered environments (``envcache.py``).
ENTRY_SUFFIXES = (ENTRY_SUFFIX, ".gglenv")
MAGIC = b"GGLMESH\x00"
ALIGN = 64

ENV_MAX_MB = "GGL_CACHE_MAX_MB"
DEFAULT_MAX_MB = 2048     # the cap when GGL_CACHE_MAX_MB is not set
PRUNE_TO = 0.9            # pruning stops at this fraction of the cap
STALE_TEMP_S = 3600       # a temporary file this old belongs to a killed writer
PRUNE_LOCK_WAIT_S = 2.0   # how long a prune waits for another process's to finish
MMAP_MIN_BYTES = 1 << 20  # entries this big are memory-mapped; smaller ones are just read

_MB = 1024 * 1024
_ENTRY_RE = re.compile(r"[0-9a-f]{64}(\.gglmesh|\.gglenv|\.npz)")
_INDEX_RE = re.compile(r"[0-9a-f]{40}\.json")
_TEMP_RE = re.compile(r"\.([0-9a-f]{64}(\.gglmesh|\.gglenv|\.npz)|[0-9a-f]{40}\.json)\..+\.tmp")
_SHARD_RE = re.compile(r"[0-9a-f]{2}")
_DTYPES = {"<f4": np.float32, "<u4": np.uint32}


@dataclass
class CacheStats:
    """Counters for one :class:`MeshDiskCache` (or several sharing this object)."""

    hits: int = 0
    misses: int = 0
    writes: int = 0
    corrupt: int = 0          # entries that were unreadable or invalid, and got rebuilt
    write_errors: int = 0     # entries that could not be written (the load still succeeded)
    too_large: int = 0        # entries not stored because they alone exceed the cap
    pruned: int = 0           # files deleted to stay under the cap
    pruned_bytes: int = 0


def default_cache_root() -> Path:
    """``$XDG_CACHE_HOME/ggl/meshes`` (an absolute XDG_CACHE_HOME only), else ``~/.cache``."""
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    base = Path(xdg) if xdg and os.path.isabs(xdg) else Path.home() / ".cache"
    return base / "ggl" / "meshes"


def cache_limit() -> tuple[int, str | None]:
    """The cap in bytes from ``GGL_CACHE_MAX_MB`` (MB = MiB, decimals allowed; 0 stores
    nothing new), and a note when the variable is set but unusable (the default applies)."""
    raw = os.environ.get(ENV_MAX_MB, "").strip()
    if not raw:
        return DEFAULT_MAX_MB * _MB, None
    try:
        mb = float(raw)
    except ValueError:
        mb = math.nan
    if not math.isfinite(mb) or mb < 0:
        return DEFAULT_MAX_MB * _MB, (f"{ENV_MAX_MB}={raw!r} is not a size in MB; "
                                      f"using the default {DEFAULT_MAX_MB} MB")
    return int(mb * _MB), None


def _sig(path: Path) -> list[int] | None:
    try:
        st = os.stat(path)
    except OSError:
        return None
    return [st.st_size, st.st_mtime_ns, st.st_ctime_ns, st.st_ino, st.st_dev]


def _touch(path: Path) -> None:
    """Mark ``path`` as just used (mtime = now): what LRU pruning sorts by."""
    try:
        os.utime(path)
    except OSError:
        pass


class MeshDiskCache:
    """Parsed meshes on disk, keyed by content. ``root`` defaults to :func:`default_cache_root`,
    ``max_bytes`` to :func:`cache_limit` (``GGL_CACHE_MAX_MB``)."""

    def __init__(self, root: str | Path | None = None, stats: CacheStats | None = None,
                 max_bytes: int | None = None):
        self.root = Path(root) if root is not None else default_cache_root()
        self.stats = stats if stats is not None else CacheStats()
        self.max_bytes = max_bytes if max_bytes is not None else cache_limit()[0]

    # ------------------------------------------------------------------ keys

    @staticmethod
    def content_key(parser_version: int, data: bytes, deps: list[Path], part: str = "") -> str:
        h = hashlib.sha256()
        h.update(f"ggl-mesh:{CACHE_FORMAT}:{parser_version}\0".encode())
        if part:                                    # one mesh of a file of several (a glTF primitive)
            h.update(b"\0part\0" + part.encode("utf-8", "surrogateescape") + b"\0")
        h.update(len(data).to_bytes(8, "little"))
        h.update(data)
        for d in deps:
            h.update(b"\0dep\0" + os.fsencode(str(d)) + b"\0")
            try:
                if not is_regular_file(d):          # a FIFO would block, a device never ends
                    raise FileNotFoundError(d)
                h.update(Path(d).read_bytes())
            except OSError:
                h.update(b"\0missing\0")
        return h.hexdigest()

    def entry_path(self, key: str) -> Path:
        return self.root / key[:2] / f"{key}{ENTRY_SUFFIX}"

    def _index_path(self, abspath: str) -> Path:
        return self.root / "index" / (hashlib.sha256(abspath.encode("utf-8", "surrogateescape")).hexdigest()[:40]
                                      + ".json")

    # ------------------------------------------------------------------ loading

    def load(self, path: str | Path, fmt: MeshFormat, warnings: Warnings, part: str = "") -> MeshData:
        """Load ``path`` with ``fmt``, from the cache when a valid entry exists; ``part`` names one
        mesh of a file that holds several (a glTF primitive, ``"mesh/primitive"``)."""
        p = Path(path)
        abspath = os.path.abspath(p) + (f"#{part}" if part else "")
        version = fmt.parser_version()
        sig = _sig(p)
        key = self._key_from_index(abspath, sig, version) if sig is not None else None
        data = None
        index_record = None
        if key is None:
            data = fmt.read(p)                      # raises the proper AssetError if unreadable
            deps = fmt.dependencies(p, data)
            dep_sigs = [[os.path.abspath(d), _sig(d)] for d in deps]
            key = self.content_key(version, data, deps, part)
            index_record = {"path": abspath, "sig": sig, "deps": dep_sigs, "key": key,
                            "version": version, "format": CACHE_FORMAT}
        entry = self._read_entry(key)
        if entry is None:
            self.stats.misses += 1
            if data is None:
                data = fmt.read(p)
            rec = Warnings()
            mesh, links = fmt.parse(p, data, rec)
            mesh = gpu_layout(mesh)              # what a hit returns, so both behave alike
            items = [(d.file, d.line, d.message) for d in rec.items]
            self._write_entry(key, mesh, links, items, str(p))
        else:
            self.stats.hits += 1
            mesh, links, items, stored_source = entry
            items = [(str(p) if f == stored_source else f, line, msg) for f, line, msg in items]
            _touch(self.entry_path(key))
            if index_record is None:
                _touch(self._index_path(abspath))
        if index_record is not None:
            self._write_json(self._index_path(abspath), index_record)
        for f, line, msg in items:
            warnings.warn(f, msg, line)
        return fmt.finish(p, replace(mesh, source=str(p)), links, warnings)

    def _key_from_index(self, abspath: str, sig: list[int], version: int) -> str | None:
        try:
            rec = json.loads(self._index_path(abspath).read_text("utf-8"))
            if (rec.get("path") != abspath or rec.get("sig") != sig
                    or rec.get("version") != version or rec.get("format") != CACHE_FORMAT):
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
        try:
            try:
                with open(path, "rb") as f:
                    header, buf = _read_entry_file(f)
            except OSError:    # not there (just pruned?), or an I/O problem such as too many
                return None    # open files: a miss, and the entry is left as it is
            return self._validate(header, buf, key)
        except Exception:          # any damage at all: forget the entry, parse again
            self.stats.corrupt += 1
            try:
                path.unlink()
            except OSError:
                pass
            return None

    @staticmethod
    def _validate(header: dict, buf, key: str):
        if header.get("format") != CACHE_FORMAT or header.get("key") != key:
            raise ValueError("entry does not match its key")
        a = _arrays(header["arrays"], buf, header["size"])
        vtx, idx = a["vertices"], a["indices"]
        meta = header["meta"]
        streams = meta.get("streams")
        if streams is None:        # written before other streams existed: position normal uv [colour]
            streams = [["positions", 3], ["normals", 3], ["uvs", 2]] + ([["colors", 3]] if meta["colors"] else [])
        streams = [(str(name), int(width)) for name, width in streams]
        mode = meta.get("mode", "triangles")
        n = vtx.shape[0]
        ok = (vtx.dtype == np.float32 and vtx.ndim == 2 and vtx.shape[1] == sum(w for _, w in streams)
              and [name for name, _ in streams[:3]] == ["positions", "normals", "uvs"]
              and all(name in VERTEX_STREAMS for name, _ in streams)
              and mode in MODE_WIDTH and idx.dtype == np.uint32 and idx.ndim == 2
              and idx.shape[1] == MODE_WIDTH[mode])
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
        views = _stream_views(vtx, streams)
        pos = views["positions"]
        (cx, cy, cz), radius = meta["sphere"]
        centre = (float(cx), float(cy), float(cz))
        mesh = MeshData(**views, indices=idx, mode=mode,  # type: ignore[arg-type]
                        groups=groups, materials={}, source=meta["source"],
                        source_positions=int(meta["source_positions"]),
                        sphere_memo=(pos, centre, float(radius)),
                        vertex_memo=(tuple(views.get(name) for name in VERTEX_STREAMS), vtx))
        links = [(int(line), str(text)) for line, text in meta["links"]]
        items = [(str(f), int(line), str(msg)) for f, line, msg in meta["warnings"]]
        return mesh, links, items, meta["source"]

    def _write_entry(self, key: str, mesh: MeshData, links, items, source: str) -> None:
        centre, radius = mesh.bounding_sphere()
        meta = {
            "source": source, "source_positions": mesh.source_positions,
            "colors": mesh.colors is not None,
            "streams": [list(x) for x in mesh.streams()], "mode": mesh.mode,
            "groups": [[g.material, g.start, g.count] for g in mesh.groups],
            "links": [list(x) for x in links], "warnings": [list(x) for x in items],
            "sphere": [[float(c) for c in centre], float(radius)],
        }
        arrays = {"vertices": mesh.vertex_array(),
                  "indices": np.ascontiguousarray(mesh.indices, np.uint32)}
        head, layout, total = _layout({"format": CACHE_FORMAT, "key": key, "meta": meta}, arrays)
        if total > self.max_bytes:              # alone bigger than the cap: don't store it
            self.stats.too_large += 1
            return
        path = self.entry_path(key)
        try:
            write_entry_file(path, head, layout, arrays)
            self.stats.writes += 1
        except OSError:                      # a read-only or full cache never fails a render
            self.stats.write_errors += 1
            return
        report = prune_cache(self.root, self.max_bytes, keep={path})
        self.stats.pruned += report.files
        self.stats.pruned_bytes += report.bytes

    def _write_json(self, path: Path, obj: dict) -> None:
        try:
            write_bytes_atomic(path, json.dumps(obj).encode("utf-8"), make_parents=True)
        except OSError:
            self.stats.write_errors += 1


def gpu_layout(mesh: MeshData) -> MeshData:
    """``mesh`` with its vertex attributes moved into one interleaved array (see
    :meth:`MeshData.vertex_array`), the bounding sphere known: the layout of an entry, so a
    freshly parsed mesh holds no more memory than before and needs no copy for the GPU."""
    centre, radius = mesh.bounding_sphere()
    vtx = mesh.vertex_array()
    views = _stream_views(vtx, mesh.streams())
    pos = views["positions"]
    return replace(mesh, **views,  # type: ignore[arg-type]
                   sphere_memo=(pos, (float(centre[0]), float(centre[1]), float(centre[2])),
                                radius),
                   vertex_memo=(tuple(views.get(name) for name in VERTEX_STREAMS), vtx))


def _stream_views(vtx: np.ndarray, streams) -> dict[str, np.ndarray]:
    """Column views of the interleaved vertex array, one per (name, width) stream in order."""
    out, col = {}, 0
    for name, width in streams:
        out[name] = vtx[:, col:col + width]
        col += width
    return out


# ---------------------------------------------------------------------- entry file layout

def _layout(header: dict, arrays: dict[str, np.ndarray]) -> tuple[bytes, list[tuple[str, int]], int]:
    """The entry's first bytes (magic, header length, header JSON padded with spaces to the
    first array), each array's offset, and the file's size. The header records the offsets
    and the size, so room for those numbers is reserved before they are known."""
    def body(offsets: list[int], size: int) -> bytes:
        described = {name: {"dtype": a.dtype.newbyteorder("<").str, "shape": list(a.shape),
                            "offset": off} for (name, a), off in zip(arrays.items(), offsets)}
        return json.dumps({**header, "size": size, "arrays": described}).encode("utf-8")

    fixed = len(MAGIC) + 8
    rough = body([0] * len(arrays), 0)
    start = _align(fixed + len(rough) + 32 * (len(arrays) + 1))     # 20 digits fit each number
    offsets, pos = [], start
    for a in arrays.values():
        offsets.append(pos)
        pos = _align(pos + a.nbytes)
    size = offsets[-1] + list(arrays.values())[-1].nbytes
    text = body(offsets, size)
    assert fixed + len(text) <= start
    text += b" " * (start - fixed - len(text))
    return MAGIC + len(text).to_bytes(8, "little") + text, list(zip(arrays, offsets)), size


def write_entry_file(path: Path, head: bytes, layout: list[tuple[str, int]], arrays: dict[str, np.ndarray]) -> None:
    """Write an entry (``_layout``'s head, then each array at its offset) atomically."""
    with atomic_file(path, make_parents=True) as f:
        f.write(head)
        pos = len(head)
        for name, offset in layout:
            f.write(b"\0" * (offset - pos))
            f.write(arrays[name].data)
            pos = offset + arrays[name].nbytes


def _align(n: int) -> int:
    return -(-n // ALIGN) * ALIGN


def _read_entry_file(f) -> tuple[dict, mmap.mmap | bytes]:
    """(header, buffer holding the whole file): a read-only memory map where possible."""
    size = os.fstat(f.fileno()).st_size
    head = f.read(len(MAGIC) + 8)
    if len(head) != len(MAGIC) + 8 or not head.startswith(MAGIC):
        raise ValueError("not a ggl mesh cache entry")
    n = int.from_bytes(head[len(MAGIC):], "little")
    if n > min(size, 1 << 24):
        raise ValueError("bad header length")
    header = json.loads(f.read(n).decode("utf-8"))
    if not isinstance(header, dict) or header.get("size") != size:
        raise ValueError("entry is truncated or has trailing data")
    buf: mmap.mmap | bytes
    if os.name == "posix" and size >= MMAP_MIN_BYTES:
        buf = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
    else:      # small (a map holds a file descriptor), or Windows (a mapped file can't be replaced)
        f.seek(0)
        buf = f.read()
        if len(buf) != size:
            raise ValueError("entry changed while being read")
    return header, buf


def _arrays(described: dict, buf, size: int) -> dict[str, np.ndarray]:
    out = {}
    for name in ("vertices", "indices"):
        d = described[name]
        dtype = _DTYPES[d["dtype"]]
        shape = tuple(int(x) for x in d["shape"])
        offset = int(d["offset"])
        count = math.prod(shape)
        if any(x < 0 for x in shape) or offset % ALIGN or offset < 0 \
                or offset + count * 4 > size:
            raise ValueError(f"bad array {name}")
        out[name] = np.frombuffer(buf, dtype, count=count, offset=offset).reshape(shape)
    return out


# ---------------------------------------------------------------------- the folder

@dataclass(frozen=True)
class CacheFile:
    path: Path
    size: int
    mtime_ns: int
    kind: str          # "entry", "old" (an entry of an earlier format), "index", "temp"


def scan_cache(root: Path) -> list[CacheFile]:
    """Every file of the cache under ``root``: entries, index records, and temporary files
    left behind by killed writers (the ones still being written are not listed). Files
    that vanish while scanning (another process pruned them) are skipped."""
    out: list[CacheFile] = []
    stale = time.time_ns() - STALE_TEMP_S * 10 ** 9
    try:
        shards = list(os.scandir(root))
    except OSError:
        return out
    for shard in shards:
        if shard.name == "index":
            want: re.Pattern[str] = _INDEX_RE
        elif _SHARD_RE.fullmatch(shard.name):
            want = _ENTRY_RE
        else:
            continue
        try:
            if not shard.is_dir(follow_symlinks=False):
                continue
            files = list(os.scandir(shard.path))
        except OSError:
            continue
        for e in files:
            m = want.fullmatch(e.name)
            temp = m is None and _TEMP_RE.fullmatch(e.name) is not None
            if m is None and not temp:
                continue
            try:
                st = e.stat(follow_symlinks=False)
            except OSError:
                continue
            if temp:
                if st.st_mtime_ns > stale:
                    continue                        # being written right now: not ours
                kind = "temp"
            elif want is _INDEX_RE:
                kind = "index"
            else:
                kind = "entry" if e.name.endswith(ENTRY_SUFFIXES) else "old"
            out.append(CacheFile(Path(e.path), st.st_size, st.st_mtime_ns, kind))
    return out


@dataclass(frozen=True)
class PruneReport:
    files: int = 0
    bytes: int = 0
    skipped: bool = False       # another process was pruning


@contextmanager
def _prune_lock(root: Path, wait_s: float = PRUNE_LOCK_WAIT_S) -> Iterator[bool]:
    """``flock`` on the cache folder itself, waiting up to ``wait_s`` for another process's
    prune to finish: yields False when it is still held then. Where flock is unavailable,
    yields True (pruning is safe without it, only possibly done twice)."""
    try:
        import fcntl
    except ImportError:            # pragma: no cover (not POSIX)
        yield True
        return
    try:
        fd = os.open(root, os.O_RDONLY)
    except OSError:
        yield True
        return
    try:
        deadline = time.monotonic() + wait_s
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() >= deadline:
                    yield False
                    return
                time.sleep(0.01)
            except OSError:
                break              # a filesystem without locks: go on unlocked
        yield True
    finally:
        os.close(fd)               # releases the lock


def prune_cache(root: Path, max_bytes: int, keep: Collection[Path] = (),
                target: float = PRUNE_TO, wait_s: float = PRUNE_LOCK_WAIT_S) -> PruneReport:
    """When the files under ``root`` take more than ``max_bytes``, delete the least recently
    used ones (oldest mtime first; ``keep`` never) until they take ``target * max_bytes``."""
    files = scan_cache(root)
    total = sum(f.size for f in files)
    if total <= max_bytes:
        return PruneReport()
    with _prune_lock(root, wait_s) as mine:
        if not mine:
            return PruneReport(skipped=True)
        files = scan_cache(root)              # again, under the lock
        total = sum(f.size for f in files)
        goal = int(max_bytes * target)
        n = freed = 0
        for f in sorted(files, key=lambda f: (f.kind != "temp", f.mtime_ns)):
            if total <= goal:
                break
            if f.path in keep:
                continue
            try:
                f.path.unlink()
            except FileNotFoundError:         # someone else removed it: it is gone all the same
                pass
            except OSError:
                continue
            total -= f.size
            n += 1
            freed += f.size
        return PruneReport(n, freed)


def cache_info(root: Path | None = None) -> dict:
    """What ``ggl cache info`` prints: location, entries, sizes, the cap, oldest and newest use."""
    root = root if root is not None else default_cache_root()
    cap, note = cache_limit()
    files = scan_cache(root)
    entries = [f for f in files if f.kind in ("entry", "old")]
    used = [f.mtime_ns for f in entries]
    return {
        "location": str(root),
        "exists": root.is_dir(),
        "entries": len(entries),
        "entry_bytes": sum(f.size for f in entries),
        "old_format_entries": sum(f.kind == "old" for f in entries),
        "texture_entries": sum(f.path.suffix == ".gglenv" for f in entries),   # environments, skies, the LUT
        "index_records": sum(f.kind == "index" for f in files),
        "leftover_temp_files": sum(f.kind == "temp" for f in files),
        "total_bytes": sum(f.size for f in files),
        "max_bytes": cap,
        "max_from": ENV_MAX_MB if os.environ.get(ENV_MAX_MB, "").strip() and not note
        else "default",
        "note": note,
        "oldest_use": min(used) / 1e9 if used else None,
        "newest_use": max(used) / 1e9 if used else None,
    }


def clear_cache(root: Path | None = None) -> tuple[int, int, int]:
    """Delete every entry, index record and leftover temporary file under ``root``; returns
    (entries removed, other files removed, bytes freed). Files being written right now by
    another process are left alone (they become entries, or that process cleans them up)."""
    root = root if root is not None else default_cache_root()
    entries = others = freed = 0
    for f in scan_cache(root):
        try:
            f.path.unlink()
        except FileNotFoundError:
            continue
        except OSError:
            continue
        freed += f.size
        if f.kind in ("entry", "old"):
            entries += 1
        else:
            others += 1
    try:
        subdirs = list(os.scandir(root))
    except OSError:
        subdirs = []
    for d in subdirs:                    # empty shard folders; a non-empty one stays
        if d.name == "index" or _SHARD_RE.fullmatch(d.name):
            try:
                os.rmdir(d.path)
            except OSError:
                pass
    return entries, others, freed
