"""ggl's Python API: render scenes from Python, get the pixels as numpy arrays.

```python
import ggl_cli as ggl

pixels = ggl.render("scenes/showcase.yaml")            # uint8 (height, width, 3), row 0 at the top
scene = ggl.Scene.model_validate({"ggl": 1, "camera": {"position": [0, 1, 4]},
                                  "objects": [{"mesh": "cube"}]})
with ggl.Renderer() as r:                              # one warm OpenGL context and its caches
    for result in r.frames("scenes/turntable.yaml"):
        result.save(f"frame_{result.frame:04d}.png")
```

A scene is a path to a scene file (or a model file: ``.glb .gltf .obj .ply .stl``), a mapping
with the scene file's keys, or a [`Scene`][ggl_cli.Scene]. The pixels are the bytes
``ggl render`` writes for the same scene. Bad input raises [`SceneError`][ggl_cli.SceneError]
or [`AssetError`][ggl_cli.AssetError] (both [`GglError`][ggl_cli.GglError]) with the command
line's message: ``file:line:col: objects[2].mesh: ...`` for a file, ``objects[2].mesh: ...``
for a scene given as data. The API never prints, never exits and leaves the process's signal
handlers alone; asset warnings are collected on each [`Result`][ggl_cli.Result].
"""

from __future__ import annotations

import os
import sys
import weakref
from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Union, overload

import numpy as np

from .errors import Diagnostic, GglError, OptionError
from .pipeline import PixelSize
from .schema.models import Scene, Strict
from .schema.validate import DATA_SCENE, ParsedScene, parse_scene_data, parse_scene_file
from .writers.aov import AOV_NAMES  # the extra outputs a render can read back (aovs=): ggl render --aov

if TYPE_CHECKING:
    from PIL import Image

    from . import pipeline

#: What the API takes as a scene: a path to a scene or model file, a mapping with the scene
#: file's keys, or a [`Scene`][ggl_cli.Scene].
SceneLike = Union[str, "os.PathLike[str]", Mapping[str, Any], Scene]


# Where a Scene returned by load() came from: id(scene) -> (weak reference, path, marks, text),
# so that rendering it resolves its paths against its file and points errors at its lines.
_SOURCES: dict[int, tuple[weakref.ref, Path, Any, str]] = {}


def load(path: str | os.PathLike[str]) -> Scene:
    """Read and validate a scene file (or a model file, as ``ggl render MODEL`` sees it).

    Rendering the returned scene resolves its relative paths against the file's folder and
    reports problems at the file's lines. A copy made with ``model_copy`` is a scene built in
    code: give ``base_dir=`` when you render it.

    Raises:
        SceneError: the file is missing, is not valid YAML or is not a valid scene (every
            problem, each with its ``file:line:col``).
    """
    parsed = parse_scene_file(os.fspath(path))
    _remember(parsed)
    return parsed.scene


def _remember(parsed: ParsedScene) -> None:
    key = id(parsed.scene)

    def forget(_ref: weakref.ref, key: int = key) -> None:
        _SOURCES.pop(key, None)
    ref = weakref.ref(parsed.scene, forget)
    _SOURCES[key] = (ref, parsed.path, parsed.marks, parsed.text)


def _source_of(scene: Scene) -> ParsedScene | None:
    entry = _SOURCES.get(id(scene))
    if entry is None or entry[0]() is not scene:
        return None
    _, path, marks, text = entry
    return ParsedScene(scene=scene, path=path, marks=marks, text=text)


def _plain(value: Any) -> Any:
    """A mapping given as a scene, as the plain values a YAML file gives: tuples and numpy
    arrays as lists, numpy scalars as numbers, paths as strings; models (a Camera...) as
    their fields. Anything else is left for the validator to report."""
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, Strict):                    # any of the scene's models (a Camera, a Light...)
        return value.model_dump(mode="json", exclude_unset=True)
    return value


def _parse(scene: SceneLike, base_dir: str | os.PathLike[str] | None) -> ParsedScene:
    """The scene as the pipeline takes it, validated (the same checks as ``ggl check`` makes
    before loading assets)."""
    if isinstance(scene, (str, os.PathLike)):
        if base_dir is not None:
            raise TypeError("base_dir applies to a scene given as a dict or a Scene; the paths of a scene "
                            "file are relative to its own folder")
        return parse_scene_file(os.fspath(scene))
    folder = Path.cwd() if base_dir is None else Path(base_dir)
    if isinstance(scene, Scene):
        source = _source_of(scene) if base_dir is None else None
        return source if source is not None else parse_scene_data(scene, folder)
    if isinstance(scene, Mapping):
        return parse_scene_data(_plain(scene), folder)
    raise TypeError(f"a scene is a path, a dict with the scene file's keys or a ggl.Scene, not {type(scene).__name__}")


def _is_data_file(file: str) -> bool:
    return Path(file).name == DATA_SCENE


@contextmanager
def _errors() -> Iterator[None]:
    """Errors as the API raises them: a scene given as data has no file, so its diagnostics
    read ``path: message`` (the stand-in file name ``<scene>`` is dropped)."""
    try:
        yield
    except GglError as exc:
        if not any(_is_data_file(d.file) or DATA_SCENE in d.message for d in exc.diagnostics):
            raise
        diags = []
        for d in exc.diagnostics:
            message = d.message
            if DATA_SCENE in message:            # "<base>/<scene>: ..." inside a message
                head, _, tail = message.partition(f"{DATA_SCENE}: ")
                if tail and (not head or head.endswith(os.sep)):
                    message = tail
            file = "" if _is_data_file(d.file) or (d.file == "ggl" and message != d.message) else d.file
            diags.append(replace(d, file=file, line=d.line if file else 0, col=d.col if file else 0,
                                 message=message))
        raise type(exc)(diags) from None


def _check_aovs(aovs: Iterable[str]) -> tuple[str, ...]:
    if isinstance(aovs, str):
        aovs = (aovs,)
    names = tuple(aovs)
    for n in names:
        if n not in AOV_NAMES:
            from .schema.error_map import suggest
            raise ValueError(f"unknown AOV {n!r}{suggest(n, AOV_NAMES)}: use {', '.join(AOV_NAMES)}")
    return tuple(n for n in AOV_NAMES if n in names)


def _clip_frames(parsed: ParsedScene) -> int | None:
    from .sequence.plan import clip_of
    clip = clip_of(parsed.scene)
    return None if clip is None else clip.frames


def _check_frame(frame: int, total: int | None) -> int:
    if isinstance(frame, bool) or not isinstance(frame, (int, np.integer)):
        raise TypeError(f"frame must be a whole number, not {type(frame).__name__}")
    frame = int(frame)
    if frame < 0:
        raise OptionError(Diagnostic("", message=f"frame {frame}: frame numbers start at 0"))
    if total is not None and frame >= total:
        raise OptionError(Diagnostic("", message=f"frame {frame}: the clip has {total:,} frames (0 to {total - 1})"))
    return frame


@dataclass(eq=False)
class Result(PixelSize):
    """One rendered frame: its pixels, its extra outputs and what the render noticed.

    ``width`` and ``height`` are the image's size in pixels."""

    #: The image: uint8 ``(height, width, 3)``, row 0 at the top; the bytes ``ggl render`` writes.
    pixels: np.ndarray
    #: The frame's number (0 for a still).
    frame: int
    #: The extra outputs asked for with ``aovs=``: ``depth`` (H, W) float32 in [0, 1],
    #: ``normal`` and ``id`` (H, W, 3) float32; see ``ggl render --aov``.
    aovs: dict[str, np.ndarray] = field(default_factory=dict)
    #: Asset warnings (a missing MTL, an unknown OBJ record...), one formatted line each.
    warnings: list[str] = field(default_factory=list)
    #: Seconds the render took (compile, draw, read back).
    seconds: float = 0.0
    #: A scene with shots: which shot this frame belongs to (0-based); None otherwise.
    shot: int | None = None
    _meta: dict[str, str] = field(default_factory=dict, repr=False)
    _aov_ids: dict[str, str] = field(default_factory=dict, repr=False)
    _animated: bool = field(default=False, repr=False)

    def image(self) -> Image.Image:
        """The pixels as a Pillow image (mode ``RGB``)."""
        from PIL import Image
        return Image.fromarray(self.pixels, "RGB")

    def png(self) -> bytes:
        """The PNG file ``ggl render -o OUT.png`` writes for this frame, as bytes."""
        return self._encode(".png")

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the image (``.png`` or ``.jpg``) as ``ggl render -o PATH`` does: the same bytes,
        written atomically, and the extra outputs beside it (``OUT.depth.png``...) when the
        render asked for them. Returns the path.

        Raises:
            GglError: the folder does not exist, or the file type is not an image.
        """
        from .writers.aov import aov_files, write_with_aovs
        from .writers.image import check_output_path
        target = Path(path)
        check_output_path(target)
        data = self._encode(target.suffix)
        write_with_aovs(target, data, aov_files(self.aovs, self._aov_ids) if self.aovs else {})
        return target

    def _encode(self, suffix: str) -> bytes:
        from .sequence.folder import encode_still
        return encode_still(self.pixels, self._meta, suffix, self.frame, self._animated)

    def _repr_png_(self) -> bytes:
        """Jupyter shows a result as its image."""
        from .writers.image import encode_png
        return encode_png(self.pixels, level=1)

    def __array__(self, dtype: Any = None, copy: bool | None = None) -> np.ndarray:
        """``np.asarray(result)`` is the pixels."""
        return self.pixels if dtype is None else self.pixels.astype(dtype)

    def __repr__(self) -> str:
        extra = f", aovs {', '.join(self.aovs)}" if self.aovs else ""
        return f"<ggl.Result {self.width}x{self.height} frame {self.frame}{extra}, {self.seconds * 1000:.0f} ms>"


class Renderer:
    """Renders many scenes or frames with one warm OpenGL context and its caches.

    Shader programs, meshes, textures and render targets stay on the GPU between renders,
    decoded meshes and images in memory (what the current scene does not use, up to
    ``gpu_cache_mb`` / ``asset_cache_mb``), so the second frame costs only the drawing.
    Use it as a context manager (or call [`close`][ggl_cli.Renderer.close]); the context is
    created on the first render.

    Args:
        strict: asset warnings (a missing MTL...) are errors ([`AssetError`][ggl_cli.AssetError]).
        cache: use the on-disk cache of decoded meshes, textures and environments
            (``ggl render --no-cache`` is ``cache=False``).
        gpu_cache_mb: GPU memory kept for what the current scene does not use (None:
            ``GGL_GPU_CACHE_MB`` or 512).
        asset_cache_mb: memory kept for decoded meshes and images the current scene does not
            use (None: ``GGL_ASSET_CACHE_MB`` or 256).
    """

    def __init__(self, *, strict: bool = False, cache: bool = True, gpu_cache_mb: float | None = None,
                 asset_cache_mb: float | None = None):
        from .pipeline import Renderer as _PipelineRenderer
        with _errors():
            self._renderer: pipeline.Renderer | None = _PipelineRenderer(
                strict=strict, use_cache=cache, gpu_cache_mb=gpu_cache_mb, asset_cache_mb=asset_cache_mb)
        self._last: tuple[weakref.ref, str | None, ParsedScene] | None = None

    def _core(self) -> pipeline.Renderer:
        if self._renderer is None:
            raise RuntimeError("this ggl.Renderer is closed")
        return self._renderer

    def _parsed(self, scene: SceneLike, base_dir: str | os.PathLike[str] | None) -> ParsedScene:
        """A Scene object rendered again (frame after frame) is validated once."""
        if not isinstance(scene, Scene):
            return _parse(scene, base_dir)
        key = None if base_dir is None else os.fspath(base_dir)
        last = self._last
        if last is not None and last[0]() is scene and last[1] == key:
            return last[2]
        parsed = _parse(scene, base_dir)
        self._last = (weakref.ref(scene), key, parsed)
        return parsed

    def render(self, scene: SceneLike, frame: int = 0, *, base_dir: str | os.PathLike[str] | None = None,
               aovs: Sequence[str] = ()) -> Result:
        """Render one frame of a scene.

        Args:
            scene: a path to a scene or model file, a dict with the scene file's keys, or a
                [`Scene`][ggl_cli.Scene].
            frame: the frame of an animated scene (0 to its frame count - 1).
            base_dir: what relative paths in a dict or a Scene built in code are relative to
                (default: the current folder). A scene file's are relative to the file.
            aovs: extra outputs to read back: any of ``"depth"``, ``"normal"``, ``"id"``.

        Raises:
            SceneError: the scene is not valid (each problem at its path, and line for a file).
            AssetError: a model, image or material file it uses is missing or broken.
            GglError: no usable OpenGL, or ``frame`` outside the clip.
        """
        names = _check_aovs(aovs)
        with _errors():
            parsed = self._parsed(scene, base_dir)
            total = _clip_frames(parsed)
            return self._render(parsed, _check_frame(frame, total), names, animated=total is not None)

    def frames(self, scene: SceneLike, frames: Iterable[int] | None = None, *,
               base_dir: str | os.PathLike[str] | None = None, aovs: Sequence[str] = ()) -> Iterator[Result]:
        """Render the frames of a scene one after another, validating the scene once.

        Args:
            scene: as for [`render`][ggl_cli.Renderer.render].
            frames: the frame numbers (e.g. ``range(0, 48, 2)``); None: every frame of the
                clip (frame 0 of a still scene).
            base_dir: as for [`render`][ggl_cli.Renderer.render].
            aovs: as for [`render`][ggl_cli.Renderer.render].

        Yields:
            One [`Result`][ggl_cli.Result] per frame, rendered when it is asked for.
        """
        names = _check_aovs(aovs)
        with _errors():
            parsed = _parse(scene, base_dir)
            total = _clip_frames(parsed)
            todo = range(total or 1) if frames is None else [_check_frame(f, total) for f in frames]
        for f in todo:
            with _errors():
                result = self._render(parsed, f, names, animated=total is not None)
            yield result

    def _render(self, parsed: ParsedScene, frame: int, aovs: tuple[str, ...], animated: bool) -> Result:
        core = self._core()
        out = core.render(parsed, frame=frame, aovs=aovs)
        from .pipeline import output_metadata
        return Result(pixels=out.pixels, frame=frame, aovs=dict(out.aovs),
                      warnings=[_warning_text(d) for d in out.warnings], seconds=out.seconds, shot=out.shot,
                      _meta=output_metadata(core, parsed.path), _aov_ids=dict(out.renderlist.aov_ids),
                      _animated=animated)

    def gl_info(self) -> dict[str, str]:
        """The OpenGL this renderer draws with (creates the context if it is not there yet):
        ``renderer`` (e.g. ``llvmpipe (LLVM 19.1.7, 256 bits)``), ``version``, ``vendor``,
        ``backend``. Goldens recorded on one renderer may differ slightly on another."""
        with _errors():
            info = self._core().gpu_info()
        return {"renderer": info.renderer, "version": info.version, "vendor": info.vendor, "backend": info.backend}

    def close(self) -> None:
        """Free the OpenGL context and everything on the GPU. The renderer cannot render after."""
        if self._renderer is not None:
            self._renderer.release()
            self._renderer = None
        self._last = None

    def __enter__(self) -> Renderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self, _finalizing: Any = sys.is_finalizing) -> None:
        """A renderer dropped without ``close()`` frees its context when collected, but not
        while the interpreter shuts down (the process frees everything then)."""
        if _finalizing():
            return
        try:
            self.close()
        except Exception:
            pass


def _warning_text(d: Diagnostic) -> str:
    return (replace(d, file="") if _is_data_file(d.file) else d).format()


PathLike = Union[str, "os.PathLike[str]"]
#: What ``render(..., aovs=[...])`` returns: the pixels and the extra outputs by name.
PixelsAndAovs = tuple[np.ndarray, dict[str, np.ndarray]]


@overload
def render(scene: SceneLike, frame: int = 0, base_dir: PathLike | None = None,
           aovs: tuple[()] = (), *, strict: bool = False) -> np.ndarray: ...
@overload
def render(scene: SceneLike, frame: int = 0, base_dir: PathLike | None = None,
           aovs: Sequence[str] = (), *, strict: bool = False) -> np.ndarray | PixelsAndAovs: ...


def render(scene: SceneLike, frame: int = 0, base_dir: PathLike | None = None,
           aovs: Sequence[str] = (), *, strict: bool = False) -> np.ndarray | PixelsAndAovs:
    """Render one frame of a scene and return its pixels.

    Creates an OpenGL context for this call; for many renders use a [`Renderer`][ggl_cli.Renderer].

    Args:
        scene: a path to a scene or model file, a dict with the scene file's keys, or a
            [`Scene`][ggl_cli.Scene].
        frame: the frame of an animated scene.
        base_dir: what relative paths in a dict or a Scene built in code are relative to
            (default: the current folder).
        aovs: extra outputs (``"depth"``, ``"normal"``, ``"id"``); when given, the return
            value is ``(pixels, {name: array})``.
        strict: asset warnings are errors.

    Returns:
        uint8 ``(height, width, 3)``, row 0 at the top: the pixels ``ggl render`` writes.

    Raises:
        SceneError: the scene is not valid.
        AssetError: a file it uses is missing or broken.
        GglError: no usable OpenGL, or ``frame`` outside the clip.
    """
    with Renderer(strict=strict) as r:
        result = r.render(scene, frame, base_dir=base_dir, aovs=aovs)
    return (result.pixels, result.aovs) if aovs else result.pixels


def check(scene: SceneLike, base_dir: str | os.PathLike[str] | None = None, *, strict: bool = False) -> list[str]:
    """Validate a scene and load every asset it uses on the CPU, as ``ggl check``; no OpenGL.

    Returns:
        The asset warnings, one formatted line each (empty: all is well).

    Raises:
        SceneError: the scene is not valid.
        AssetError: a file it uses is missing or broken.
    """
    from .pipeline import check_parsed
    with _errors():
        return [_warning_text(d) for d in check_parsed(_parse(scene, base_dir), strict=strict)]


__all__ = ["AOV_NAMES", "Renderer", "Result", "SceneLike", "check", "load", "render"]
