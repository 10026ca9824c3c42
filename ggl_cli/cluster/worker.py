"""What runs on a Dask worker: :func:`render_task`, one frame (or still) of one scene.

Per worker process, kept across tasks and runs:

* one warm :class:`~ggl_cli.pipeline.Renderer` (GL context, GPU and asset caches), living in
  one dedicated thread: a GL context belongs to the thread that made it current, and a worker
  started with ``--nthreads`` > 1 runs tasks in several threads (they then wait for that one:
  one render at a time per process, as llvmpipe already uses every core);
* a content-addressed store of files (``<worker dir>/ggl/files/<sha256>``): a hash is written
  once, whatever number of scenes, frames or runs use it;
* the scene trees rebuilt from the store (``<worker dir>/ggl/trees/<bundle key>/``: hard links
  into the store, the client's symlinks on the way to the files, symlinks to ``--shared``
  folders), each built once, so the scene's paths resolve as on the client; the parsed scenes
  of the last few trees.

Messages (errors, warnings) name the client's paths, not the worker's: the worker's tree
prefix is mapped back to the client's spelling of the scene's folder (:func:`path_map`), so a
broken OBJ reads ``scenes/../assets/x.obj:3: ...`` exactly as a local render says it.

A task returns a dict (never raises for a scene's problem): ``ok``, then either ``data`` (the
encoded image: a frame's PNG from :func:`ggl_cli.sequence.folder.encode_frame`, or a still's
bytes as ``ggl render -o x.png`` writes them), ``aov`` (suffix -> bytes, ``writers/aov.py``),
``warnings`` and ``stats`` (lines), or ``code`` and ``diagnostics`` (or ``internal``, the
text of an unexpected exception).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
import threading
from collections import Counter, OrderedDict
from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path, PurePosixPath
from typing import Any

from ..errors import Diagnostic, GglError, RenderFailure
from .bundle import Bundle

#: Parsed scenes kept per worker (by tree path).
PARSED_KEPT = 16

#: What this worker process did, for tests and ``--debug``: hashes written into the store
#: (each once), trees built, frames rendered.
STATS: dict[str, Any] = {"stored": Counter(), "trees": 0, "renders": 0}

_LOCK = threading.Lock()
_STATE: dict[str, Any] = {"renderer": None, "key": None, "parsed": OrderedDict()}
_GL: list[ThreadPoolExecutor] = []


@dataclass(frozen=True)
class TaskSpec:
    """What every task of one scene shares (small: the manifest, not the bytes)."""

    bundle: Bundle
    strict: bool = False
    use_cache: bool = True
    output: str = "frame"                 # "frame" (a sequence's PNG), or a still's suffix: ".png", ".jpg"
    aovs: tuple[str, ...] = ()
    stats: bool = False


def _gl() -> ThreadPoolExecutor:
    with _LOCK:
        if not _GL:
            _GL.append(ThreadPoolExecutor(max_workers=1, thread_name_prefix="ggl-gl"))
        return _GL[0]


def _base_dir() -> Path:
    """This worker's folder for ggl's files (inside Dask's worker directory, removed with it)."""
    try:
        from distributed import get_worker
        d = Path(get_worker().local_directory)
    except Exception:                     # not in a Dask task (tests, a plain call)
        d = Path(tempfile.gettempdir()) / f"ggl-cluster-{os.getpid()}"
    return d / "ggl"


def _worker_address() -> str:
    try:
        from distributed import get_worker
        return str(get_worker().address)
    except Exception:
        return f"pid {os.getpid()}"


def store_files(base: Path, files: Mapping[str, bytes]) -> Path:
    """Put ``files`` (sha -> bytes) in the store (each hash once, checked); returns the store."""
    store = base / "files"
    store.mkdir(parents=True, exist_ok=True)
    for sha, data in files.items():
        path = store / sha
        if path.exists():
            continue
        if hashlib.sha256(data).hexdigest() != sha:
            raise RenderFailure(f"a file sent to worker {_worker_address()} arrived damaged (sha256 {sha[:12]}...)")
        fd, tmp = tempfile.mkstemp(dir=store, prefix=f".{sha[:16]}.", suffix=".tmp")
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
        STATS["stored"][sha] += 1
    return store


def _safe_rel(rel: str) -> PurePosixPath:
    p = PurePosixPath(rel)
    if p.is_absolute() or ".." in p.parts or not p.parts:
        raise RenderFailure(f"a bundle names the file {rel!r} outside its tree")
    return p


def build_tree(base: Path, bundle: Bundle, store: Path) -> tuple[Path, Path, Path]:
    """(tree, view, scene) of ``bundle`` on this worker: the tree (built once, atomically: a
    temp folder renamed into place; for a bundle read in place, the client's folder itself),
    a symlink to it (the *view*, ``<worker dir>/ggl/views/<key>``) and the scene's path
    through the view. Paths a render joins onto the scene's folder then start with the view,
    resolved ones with the tree, as a local run spells the first as the scene path is
    written and the second absolute (:func:`path_map`)."""
    if bundle.in_place:
        tree = Path(bundle.root)
    else:
        trees = base / "trees"
        tree = trees / bundle.key
        if not tree.is_dir():
            trees.mkdir(parents=True, exist_ok=True)
            tmp = Path(tempfile.mkdtemp(dir=trees, prefix=f".{bundle.key}.", suffix=".tmp"))
            try:
                for f in bundle.files:
                    dest = tmp / _safe_rel(f.rel)
                    dest.parent.mkdir(parents=True, exist_ok=True)
                    try:
                        os.link(store / f.sha, dest)
                    except OSError:
                        shutil.copyfile(store / f.sha, dest)
                for rel, target in bundle.links:      # outermost first
                    dest = tmp / _safe_rel(rel)
                    dest.parent.mkdir(parents=True, exist_ok=True)
                    if target.startswith("tree:"):      # into the tree (absolute: the tree is renamed below)
                        target = str(tree / _safe_rel(target[len("tree:"):]))
                    os.symlink(target, dest)
                os.replace(tmp, tree)
            except BaseException:
                shutil.rmtree(tmp, ignore_errors=True)
                raise
            STATS["trees"] += 1
    views = base / "views"
    view = views / bundle.key
    if not os.path.islink(view):
        views.mkdir(parents=True, exist_ok=True)
        tmp_link = views / f".{bundle.key}.{os.getpid()}.tmp"
        if os.path.lexists(tmp_link):
            os.unlink(tmp_link)
        os.symlink(tree, tmp_link)
        os.replace(tmp_link, view)
    return tree, view, view / bundle.scene_rel


def path_map(tree: Path, view: Path, scene: Path, bundle: Bundle) -> list[tuple[str, str]]:
    """(worker prefix, client prefix) pairs, in the order to apply them: the scene's folder
    through the view as the client spells the scene's folder (paths joined onto it), then the
    view and the tree (its path and its real path) as the client's absolute root (paths made
    absolute or resolved)."""
    wb = str(scene.parent)
    cb = str(Path(bundle.client_scene).parent)
    r = bundle.root.rstrip(os.sep)
    pairs = [(wb + os.sep, "" if cb == "." else cb.rstrip(os.sep) + os.sep), (wb, cb)]
    for w in dict.fromkeys([str(view), str(tree), os.path.realpath(tree)]):
        if w != bundle.root:
            pairs += [(w + os.sep, r + os.sep), (w, bundle.root)]
    return pairs


def translate(text: str, pairs: list[tuple[str, str]]) -> str:
    for w, c in pairs:
        if w in text:
            text = text.replace(w, c)
    return text


def _diag(d: Diagnostic, pairs) -> Diagnostic:
    return replace(d, file=translate(d.file, pairs), message=translate(d.message, pairs))


def _renderer(strict: bool, use_cache: bool):
    key = (strict, use_cache)
    if _STATE["key"] != key:
        old = _STATE["renderer"]
        if old is not None:
            old.release()
        from ..pipeline import Renderer
        _STATE["renderer"] = Renderer(strict=strict, use_cache=use_cache)
        _STATE["key"] = key
    return _STATE["renderer"]


def _parsed(scene: Path):
    cache: OrderedDict = _STATE["parsed"]
    hit = cache.get(scene)
    if hit is None:
        from ..pipeline import load_scene
        hit = cache[scene] = load_scene(scene)
        while len(cache) > PARSED_KEPT:
            cache.popitem(last=False)
    else:
        cache.move_to_end(scene)
    return hit


def _encode(result, meta: Mapping[str, str], spec: TaskSpec, frame: int) -> bytes:
    """The image's bytes, exactly as a local run writes them (render_one.render_to for a
    still, sequence.folder for a frame)."""
    from ..sequence.folder import encode_frame
    if spec.output == "frame":
        return encode_frame(result.pixels, meta, frame)
    from ..sequence.plan import clip_of
    if clip_of(result.scene.scene) is not None and spec.output == ".png":
        return encode_frame(result.pixels, meta, frame)
    from ..writers.image import encode_image
    return encode_image(result.pixels, spec.output, dict(meta))


def _stats_lines(result) -> list[str]:
    import contextlib
    import io

    from ..cli.render_one import print_stats
    buf = io.StringIO()
    with contextlib.redirect_stderr(buf):
        print_stats(result)
    return buf.getvalue().splitlines()


def _failed(exc: BaseException, pairs) -> dict[str, Any]:
    if isinstance(exc, GglError):
        return {"ok": False, "code": exc.exit_code, "diagnostics": [_diag(d, pairs) for d in exc.diagnostics]}
    return {"ok": False, "code": 3, "diagnostics": [], "internal": translate(f"{type(exc).__name__}: {exc}", pairs)}


def _render(base: Path, spec: TaskSpec, files: Mapping[str, bytes], frame: int) -> dict[str, Any]:
    """In the GL thread: rebuild the scene's tree (once), render; the encoding is left to the
    task's thread (:func:`render_task`)."""
    pairs: list[tuple[str, str]] = []
    try:
        store = store_files(base, files)
        tree, view, scene = build_tree(base, spec.bundle, store)
        pairs = path_map(tree, view, scene, spec.bundle)
        parsed = _parsed(scene)
        renderer = _renderer(spec.strict, spec.use_cache)
        result = (renderer.render(parsed, frame=frame, aovs=spec.aovs) if spec.aovs
                  else renderer.render(parsed, frame=frame))
        STATS["renders"] += 1
        from ..pipeline import output_metadata
        return {"ok": True, "result": result, "meta": output_metadata(renderer, result.scene.path), "pairs": pairs,
                "warnings": [translate(w.format(), pairs) for w in result.warnings],
                "stats": [translate(s, pairs) for s in _stats_lines(result)] if spec.stats else None}
    except Exception as exc:
        return _failed(exc, pairs)


def _secede() -> None:
    """Leave Dask's thread pool for the rest of the task, so the worker's next task starts
    rendering (in the GL thread) while this one encodes."""
    try:
        from distributed import secede
        secede()
    except Exception:                     # not in a Dask task
        pass


def render_task(spec: TaskSpec, files: Mapping[str, bytes], frame: int) -> dict[str, Any]:
    """A Dask task: frame ``frame`` of ``spec``'s scene. ``files``: sha -> bytes of the files
    the bundle sends (Dask fetches each once per worker). Renders in the GL thread, then
    encodes here, out of the worker's thread pool."""
    base = _base_dir()
    addr = _worker_address()
    out = _gl().submit(_render, base, spec, files, frame).result()
    out["worker"] = addr
    if not out["ok"]:
        return out
    result, pairs = out.pop("result"), out.pop("pairs")
    _secede()
    try:
        out["data"] = _encode(result, out.pop("meta"), spec, frame)
        out["aov"] = {}
        if spec.aovs:
            from ..writers.aov import result_aov_files
            out["aov"] = result_aov_files(result)
    except Exception as exc:
        return {**_failed(exc, pairs), "worker": addr}
    return out


def _warm(strict: bool, use_cache: bool) -> None:
    try:
        _renderer(strict, use_cache).gpu_info()       # the GL context
        from ..compile import compile_frame  # noqa: F401
        from ..sequence.folder import encode_frame  # noqa: F401
    except Exception:
        pass                                          # the first task reports it


def warm_up(strict: bool = False, use_cache: bool = True) -> None:
    """Start this worker's renderer in its GL thread and return at once (``client.run``)."""
    _gl().submit(_warm, strict, use_cache)


def worker_info(dask_worker=None) -> dict[str, Any]:
    """This worker's ggl and what it did (``client.run``: checks and tests): hashes written
    into its store, trees built, frames rendered, and how often Dask brought it each file from
    another worker (``fetched``: sha -> transfers, from Dask's recent transfer log)."""
    from .._version import __version__
    fetched: Counter = Counter()
    for entry in getattr(dask_worker, "transfer_incoming_log", ()):
        for key in entry.get("keys", ()):
            if isinstance(key, str) and key.startswith("ggl-file-"):
                fetched[key[len("ggl-file-"):]] += 1
    return {"ggl": __version__, "pid": os.getpid(), "stored": dict(STATS["stored"]), "trees": STATS["trees"],
            "renders": STATS["renders"], "fetched": dict(fetched)}


__all__ = ["STATS", "TaskSpec", "build_tree", "path_map", "render_task", "store_files", "translate", "warm_up",
           "worker_info"]
