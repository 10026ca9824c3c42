"""What travels with a scene's tasks: every file it reads, content-hashed, laid out relative
to the files' common folder so that the scene's relative paths resolve on a worker as here.

The files are found as a render finds them, on the CPU (no GL): the scene compiled at its
first frame with a fresh asset library loads every mesh (so each OBJ's MTL files and their
textures are known) and lists every image; a scene with ``shots`` adds each shot's scene
file and that scene's assets. The list is :func:`ggl_cli.pipeline.asset_files`' (declared
meshes, textures, skybox images, sprites, overlay images and fonts, plus what the meshes
read). An error found on the way (a broken OBJ, ``--strict`` and a warning) is the error a
local render reports, with the same text.

Files under a ``--shared`` folder are not sent: a worker reads them at the same absolute
path (the worker's tree links the folder in, so relative paths into it resolve too). A file
the scene names by an absolute path is read at that path on the worker whatever happens, so
such files belong in a shared folder. Shipped data (the ggl package's own files) never travels.

A :class:`Bundle` is the manifest (relative path, sha256, size per file; the links to shared
folders); its :attr:`Bundle.key` names the worker's tree, so a worker builds each tree once.
The bytes travel separately, once per hash (:mod:`.client`).
"""

from __future__ import annotations

import hashlib
import os
import stat
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

from ..errors import OptionError

#: Bytes read at a time when hashing.
_CHUNK = 1 << 20


@dataclass(frozen=True)
class BundleFile:
    rel: str            # POSIX path relative to the bundle's root
    sha: str            # sha256 of the content, hex
    size: int


@dataclass(frozen=True)
class Bundle:
    """One scene's files as a worker rebuilds them (see the module's docstring)."""

    root: str                                   # the client's common folder of the files (absolute)
    scene_rel: str                              # the scene file, relative to root
    client_scene: str                           # the scene path as the client spells it (for messages)
    files: tuple[BundleFile, ...]               # sent (sorted by rel)
    #: symlinks in the tree: (rel, target), target "tree:<rel>" (into the tree) or an absolute
    #: path (a shared folder, read in place)
    links: tuple[tuple[str, str], ...] = ()
    key: str = field(default="", compare=False)

    @property
    def in_place(self) -> bool:
        """Nothing is sent: the worker reads the scene where it is (all of it is shared)."""
        return not self.files

    @property
    def nbytes(self) -> int:
        return sum(f.size for f in self.files)


def bundle_key(root: str, scene_rel: str, files: Iterable[BundleFile], links: Iterable[tuple[str, str]]) -> str:
    h = hashlib.sha256()
    h.update(f"{root}\0{scene_rel}\0".encode())
    for f in files:
        h.update(f"f\0{f.rel}\0{f.sha}\0".encode())
    for rel, target in links:
        h.update(f"l\0{rel}\0{target}\0".encode())
    return h.hexdigest()[:32]


def file_sha(path: Path) -> tuple[str, int]:
    """(sha256 hex, size) of a file's content."""
    h = hashlib.sha256()
    size = 0
    with open(path, "rb") as fh:
        while True:
            block = fh.read(_CHUNK)
            if not block:
                break
            h.update(block)
            size += len(block)
    return h.hexdigest(), size


def check_shared(shared: Sequence[Path]) -> tuple[Path, ...]:
    """``--shared`` folders, absolute; each must be an existing folder."""
    out = []
    for d in shared:
        if not Path(d).is_dir():
            raise OptionError(f"--shared {d}: not a folder (a folder every worker sees at the same path)")
        out.append(Path(os.path.abspath(d)))
    return tuple(out)


def _shipped() -> tuple[Path, ...]:
    """Folders of ggl's own files (never sent: every worker has its installation)."""
    from ..resources_path import _PKG, data_dir
    return (_PKG, Path(os.path.abspath(_PKG)), data_dir("shaders"), data_dir("schemas"))


def _under(path: Path, folder: Path) -> bool:
    return path == folder or folder in path.parents


def _holder(path: Path, shared: Sequence[Path]) -> Path | None:
    """The outermost shared folder holding ``path`` (as written: a symlink into a shared
    folder from outside it is sent, since the scene reaches the file through the link)."""
    best = None
    for d in shared:
        if _under(path, d) and (best is None or _under(best, d)):
            best = d
    return best


def needed_files(parsed, strict: bool = False, use_cache: bool = True, frame: int = 0) -> list[Path]:
    """Every file a render of ``parsed`` reads (absolute, not resolved: symlinks keep their
    names), the scene file first. Raises what a local render would for a broken asset."""
    from dataclasses import replace

    from ..assets.library import AssetLibrary
    from ..errors import Warnings
    from ..pipeline import asset_files, compile_scene
    library = AssetLibrary(warnings=Warnings(strict=strict), use_disk_cache=use_cache)
    # absolute paths throughout (scene_files finds a mesh's MTL files by the mesh's key, which
    # a scene path relative to the current folder would spell differently); its own memo
    parsed = replace(parsed, path=Path(os.path.abspath(parsed.path)), memo={})
    files: set[Path] = set()
    shots = parsed.scene.shots
    if shots:
        from ..composition.shots import shot_files, shot_scene
        files.update(shot_files(parsed))
        for k in range(len(shots)):
            sp = shot_scene(parsed, k)
            files.update(asset_files(sp, library, compile_scene(sp, library, frame=0)))
    else:
        files.update(asset_files(parsed, library, compile_scene(parsed, library, frame=frame)))
    scene = Path(os.path.abspath(parsed.path))
    files.discard(scene)
    return [scene, *sorted(Path(os.path.abspath(p)) for p in files)]


def _links_on_the_way(p: Path) -> list[Path]:
    """The symlinks among ``p`` and its folders (absolute, as written), outermost first."""
    out = []
    for a in [*reversed(p.parents), p]:
        if a != a.parent and os.path.islink(a):
            out.append(a)
    return out


def _physical(a: Path) -> Path:
    """Where a symlink ``a`` itself lives once the folders above it are resolved."""
    return Path(os.path.realpath(a.parent)) / a.name


def make_bundle(parsed, shared: Sequence[Path] = (), strict: bool = False, use_cache: bool = True,
                frame: int = 0, sources: dict[str, Path] | None = None) -> Bundle:
    """The bundle of ``parsed`` (see the module's docstring). ``shared``: absolute folders
    (:func:`check_shared`). ``sources`` (filled in): sha -> the file to read its bytes from.

    Symlinks are mirrored: each file is sent at its real path, and each symlink on the way to
    a needed file becomes a symlink in the worker's tree (into the tree, or to the shared
    folder it leads into), so a path resolves on the worker whether a loader spells it as the
    scene writes it or resolved (an OBJ's MTL is looked up beside the OBJ's real path)."""
    shipped = _shipped()
    shared_real = [Path(os.path.realpath(d)) for d in shared]

    def in_shared(real: Path) -> bool:
        return any(_under(real, d) for d in shared_real)

    sent: dict[Path, Path] = {}              # real path -> a path to read it from
    holders: set[Path] = set()               # shared folders a needed file is in (as written)
    links: dict[Path, Path] = {}             # symlink (as written) -> its real target
    lexical: list[Path] = []
    for p in needed_files(parsed, strict, use_cache, frame):
        try:
            st = os.stat(p)
        except OSError:
            continue                         # not there (a render reports it where it matters)
        if not stat.S_ISREG(st.st_mode):
            continue                         # a FIFO, a device: the loaders refuse it unread
        real = Path(os.path.realpath(p))
        if any(_under(p, s) or _under(real, s) for s in shipped):
            continue
        d = _holder(p, shared)
        if d is not None:
            holders.add(d)
            continue
        lexical.append(p)
        for a in _links_on_the_way(p):
            links[a] = Path(os.path.realpath(a))
        if not in_shared(real):
            sent[real] = p
    scene = Path(os.path.abspath(parsed.path))
    if not sent:                             # everything shared: the worker reads it in place
        return Bundle(str(scene.parent), scene.name, str(parsed.path), (), (),
                      key=bundle_key(str(scene.parent), scene.name, (), ()))
    outer = sorted(d for d in holders if not any(o != d and _under(d, o) for o in holders))
    anchors = [scene, *lexical, *sent, *(_physical(a) for a in links), *(_physical(d) for d in outer)]
    anchors += [t for t in links.values() if not in_shared(t)]
    root = Path(os.path.commonpath([str(a) for a in anchors]))
    if root in sent or root == scene:
        root = root.parent

    def rel(path: Path) -> str:
        return PurePosixPath(path.relative_to(root)).as_posix()
    files = []
    for real, path in sent.items():
        sha, size = file_sha(path)
        files.append(BundleFile(rel(real), sha, size))
        if sources is not None:
            sources[sha] = path
    files.sort(key=lambda f: f.rel)
    tree_links = [(rel(_physical(a)), str(t) if in_shared(t) else "tree:" + rel(t)) for a, t in links.items()]
    tree_links += [(rel(_physical(d)), str(d)) for d in outer]
    tree_links.sort(key=lambda lt: (lt[0].count("/"), lt[0]))
    scene_rel = rel(scene)
    return Bundle(str(root), scene_rel, str(parsed.path), tuple(files), tuple(tree_links),
                  key=bundle_key(str(root), scene_rel, files, tree_links))


__all__ = ["Bundle", "BundleFile", "check_shared", "file_sha", "make_bundle", "needed_files"]
