"""The pipeline: load -> validate -> compile -> execute -> write.

:class:`Renderer` keeps the GPU executor and the asset library warm between renders (for
batches, ``ggl watch`` and tests): programs, meshes, textures and render targets that the
current scene does not use stay resident up to ``gpu_cache_mb`` (``GGL_GPU_CACHE_MB``, 512 MB),
decoded meshes and images up to ``asset_cache_mb`` (``GGL_ASSET_CACHE_MB``, 256 MB), least
recently used evicted first. Everything GPU-related is imported lazily, so loading and
validating a scene (``ggl check``) never touches OpenGL.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .assets.library import AssetLibrary
from .errors import Diagnostic, OptionError, SceneError, Warnings
from .renderlist import RenderList, overlay_image_keys, plain_texture_refs
from .schema.validate import ParsedScene, parse_scene_file

if TYPE_CHECKING:
    from .gpu.executor import Executor


class PixelSize:
    """``width`` and ``height`` of a result holding ``pixels`` (H, W, 3)."""

    pixels: np.ndarray

    @property
    def width(self) -> int:
        return int(self.pixels.shape[1])

    @property
    def height(self) -> int:
        return int(self.pixels.shape[0])


@dataclass(eq=False)
class RenderResult(PixelSize):
    pixels: np.ndarray               # uint8 (height, width, 3), row 0 at the top
    renderlist: RenderList
    stats: object                    # gpu.executor.FrameStats
    warnings: list[Diagnostic]
    seconds: float
    scene: ParsedScene
    asset_files: list[Path] = field(default_factory=list)
    aovs: dict[str, np.ndarray] = field(default_factory=dict)   # --aov arrays (writers/aov.py), by name
    shot: int | None = None          # a scene with shots: the frame's shot (0-based; composition/shots.py)
    released: dict[str, int] | None = None   # what was freed before it, when it starts another shot


def asset_files(parsed: ParsedScene, library: AssetLibrary, rl: RenderList | None = None) -> list[Path]:
    """Every file the scene reads (:func:`ggl_cli.io.scene_files.scene_files`)."""
    from .io.scene_files import scene_files
    return scene_files(parsed.scene, parsed.base_dir, library, rl.textures if rl is not None else ())


def load_scene(path: str | Path) -> ParsedScene:
    return parse_scene_file(path)


def compile_scene(parsed: ParsedScene, library: AssetLibrary, frame: int = 0,
                  aovs: tuple[str, ...] = ()) -> RenderList:
    from .compile import compile_frame
    return compile_frame(parsed, library, frame=frame, aovs=aovs)


def check_scene(path: str | Path, strict: bool = False, use_cache: bool = True) -> tuple[ParsedScene, list[Diagnostic]]:
    """Validate the scene and load every asset it references on the CPU; no GPU needed."""
    parsed = load_scene(path)
    return parsed, check_parsed(parsed, strict=strict, use_cache=use_cache)


def check_parsed(parsed: ParsedScene, strict: bool = False, use_cache: bool = True) -> list[Diagnostic]:
    """:func:`check_scene` of a scene already validated (a file's or one given as data): the
    asset warnings."""
    library = AssetLibrary(warnings=Warnings(strict=strict), use_disk_cache=use_cache)
    if parsed.scene.shots:               # every shot's scene and assets
        from .composition.shots import check_shots
        check_shots(parsed, library)
    rl = compile_scene(parsed, library)
    for key in rl.textures:              # every image, skies and environments too (even when cached)
        library.any_image(key)
    return list(library.warnings.items)


class Renderer:
    """Renders scenes with one warm GL context and shared caches.

    ``gpu_cache_mb`` / ``asset_cache_mb``: how much of what the current scene does not use
    stays resident on the GPU / in memory (None: ``GGL_GPU_CACHE_MB`` / ``GGL_ASSET_CACHE_MB``
    or the defaults; 0: free it at once)."""

    def __init__(self, strict: bool = False, use_cache: bool = True, backend: str | None = None,
                 gpu_cache_mb: float | None = None, asset_cache_mb: float | None = None):
        self.warnings = Warnings(strict=strict)
        self.library = AssetLibrary(warnings=self.warnings, use_disk_cache=use_cache, budget_mb=asset_cache_mb)
        self.backend = backend
        from .gpu.refcache import budget_bytes  # no OpenGL: a bad GGL_GPU_CACHE_MB fails here
        self.gpu_cache_mb = budget_bytes(gpu_cache_mb) / 2 ** 20     # resolved once
        self._executor: Executor | None = None
        self._shot: tuple | None = None   # ((scene path, text), shot index) of the last shot rendered

    @property
    def executor(self) -> Executor:
        if self._executor is None:
            from .gpu.executor import Executor
            self._executor = Executor(self.library, backend=self.backend, cache_mb=self.gpu_cache_mb)
        return self._executor

    def gpu_info(self):
        return self.executor.info

    def render(self, scene: str | Path | ParsedScene, frame: int = 0,
               overlay_values: Mapping[str, object] | None = None, aovs: tuple[str, ...] = ()) -> RenderResult:
        """Render one frame. ``overlay_values`` override the values that fill the overlay texts'
        placeholders (``frame``: ``frame``, ``time``: the frame's time, ``shot``: empty). ``aovs``: extra outputs
        (``writers.aov.AOV_NAMES``) read back into ``RenderResult.aovs``."""
        t0 = time.perf_counter()
        self.warnings.items.clear()
        parsed = scene if isinstance(scene, ParsedScene) else load_scene(scene)
        if parsed.scene.shots:            # the shot's own scene at the shot's frame
            from .composition.shots import render_shot
            return render_shot(self, parsed, frame, aovs=aovs, overlay_values=overlay_values)
        rl = compile_scene(parsed, self.library, frame=frame, aovs=aovs)
        from .gpu.executor import texture_cached_on_disk
        for ref in plain_texture_refs(rl):  # decode images before touching the GPU (errors first; skies and
            if not texture_cached_on_disk(self.library, ref):   # environments: their producers check them;
                self.library.image(ref.key)                     # a texture on disk was decoded before)
        from .gpu.context import check_output_limits
        check_output_limits(parsed, self.executor.info)
        try:
            out = self.executor.execute(rl)
        except OptionError as exc:        # the GL refused the target: point at output.*
            line, col = parsed.marks.find(("output", "width"))
            raise SceneError(Diagnostic(str(parsed.path), line, col, "output",
                                        exc.diagnostics[0].message)) from None
        files = asset_files(parsed, self.library, rl)
        pixels = out.pixels
        if rl.overlay:                    # 2D layers over everything (CONTRACT.md "Composition")
            from .composition.overlay import composite
            pixels = composite(pixels, rl.overlay, self.library,
                               {"frame": frame, "time": rl.time, "shot": "", **(overlay_values or {})})
        self.library.retain_only(set(rl.meshes), set(rl.textures) | set(overlay_image_keys(rl.overlay)))
        return RenderResult(pixels=pixels, renderlist=rl, stats=out.stats,
                            warnings=list(self.warnings.items), seconds=time.perf_counter() - t0,
                            scene=parsed, asset_files=files, aovs=out.aovs)

    def trim(self) -> int:
        """Free what the last render did not use: idle GPU objects and CPU copies. Returns how
        many GPU objects were freed."""
        self.library.trim()
        return self._executor.trim() if self._executor is not None else 0

    def release(self) -> None:
        if self._executor is not None:
            self._executor.release()
            self._executor = None

    def __enter__(self) -> Renderer:
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def output_metadata(renderer: Renderer, scene_path: Path) -> dict[str, str]:
    from ._version import __version__
    info = renderer.gpu_info()
    return {"Software": f"ggl {__version__}", "ggl_version": __version__, "renderer": info.renderer,
            "gl_version": info.version, "scene": scene_path.name}
