"""Run a RenderList on the GPU and read back the frame.

The executor owns the context and every GPU object (through :class:`ResourceManager` and
the :class:`TargetPool`). Per frame it checks the pass graph, acquires one target per
declared description, then walks the passes in order: bind the pass's target, clear, upload
the pass's :class:`~ggl_cli.renderlist.PassData` once into the ``PassData`` uniform block,
and draw each item with its program, vertex layout, texture slots, own uniforms and render
state. The target named ``output`` is read back. What the previous frame used but this one
does not (programs, meshes, textures, targets) becomes *idle* afterwards: it stays resident,
so the next scene that needs it reuses it without an upload, until the estimated GPU memory
of the idle objects exceeds the cache budget (``cache_mb``, default ``GGL_GPU_CACHE_MB`` or
512 MB; 0 frees what no frame uses at once); then the least recently used are freed first.
:meth:`Executor.trim` frees every idle object now; :meth:`Executor.release` frees everything.

Strict mode (``strict=True``; the default when ``GGL_STRICT_GPU=1`` is set, as the test
suite and ``--debug`` do) makes a uniform, texture slot or vertex attribute that a
program does not declare an error instead of a silent skip.
"""

from __future__ import annotations

import os
from collections import OrderedDict
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..assets.meshdata import MODE_WIDTH
from ..errors import OptionError, RenderFailure
from ..renderlist import BrdfLutRef, DrawItem, EnvironmentRef, Pass, RenderList, SkyboxRef, TextureRef, graph_problems
from . import passdata, shader_source
from .context import create_context, gpu_info, output_limit_problems
from .refcache import IdleLru, budget_bytes
from .resources import ResourceManager
from .state import StateApplier
from .targets import GpuTarget, TargetPool

#: moderngl's draw modes (GL_TRIANGLES, GL_LINES, GL_POINTS) per ``MeshData.mode``
_GL_MODES = {"triangles": 0x0004, "lines": 0x0001, "points": 0x0000}

if TYPE_CHECKING:
    import moderngl

STRICT_ENV = "GGL_STRICT_GPU"


def strict_default() -> bool:
    return os.environ.get(STRICT_ENV, "") not in ("", "0")


@dataclass
class FrameStats:
    draws: int = 0
    instances: int = 0
    triangles: int = 0
    culled: int = 0
    passes: int = 0
    uploads: dict = field(default_factory=dict)    # kind -> count created this frame
    reuses: dict = field(default_factory=dict)
    releases: dict = field(default_factory=dict)   # freed this frame (evictions included)
    resident: dict = field(default_factory=dict)   # alive after the frame, idle included
    targets: dict = field(default_factory=dict)    # created, reused, released this frame; resident
    evictions: dict = field(default_factory=dict)  # kind (targets too) -> idle objects evicted this frame
    idle: dict = field(default_factory=dict)       # kind (targets too) -> idle objects after the frame
    bytes: dict = field(default_factory=dict)      # kind (targets too) -> estimated resident bytes
    idle_bytes: dict = field(default_factory=dict)  # kind (targets too) -> of those, idle
    budget: int = 0                                # the idle budget, bytes


@dataclass(eq=False)
class Frame:
    """A rendered image: ``pixels`` uint8 (height, width, 3), row 0 at the top."""

    pixels: np.ndarray
    stats: FrameStats
    frame: int = 0
    aovs: dict[str, np.ndarray] = field(default_factory=dict)   # RenderList.aovs read back (_read_aovs)


class Executor:
    def __init__(self, library, ctx=None, backend: str | None = None, strict: bool | None = None,
                 cache_mb: float | None = None):
        self.ctx = ctx if ctx is not None else create_context(backend)
        self._owns_ctx = ctx is None
        self.info = gpu_info(self.ctx, backend or "egl")
        self.library = library
        self.strict = strict_default() if strict is None else strict
        self.lru = IdleLru(budget_bytes(cache_mb))       # idle programs, meshes, textures, targets
        self.resources = ResourceManager(self.ctx, anisotropy=min(16.0, self.info.max_anisotropy or 16.0),
                                         lru=self.lru)
        self.targets = TargetPool(self.ctx, lru=self.lru)
        self.state = StateApplier(self.ctx)
        self._pass_block: moderngl.Buffer | None = None  # the PassData uniform buffer
        self._held: list[tuple[str, object]] = []      # what the last frame acquired
        self._released = False
        self._environments: OrderedDict[tuple, object] = OrderedDict()   # prefiltered CPU copies, LRU
        self._lut: np.ndarray | None = None
        self._prefilter_programs: set = set()          # programs a prefilter acquired (released after it)
        self._ready_levels: dict = {}                  # texture levels made side by side for this frame
        self.environment_stats = {"prefiltered": 0, "disk_hits": 0, "memory_hits": 0, "seconds": 0.0,
                                  "lut_seconds": 0.0}

    # -- lifecycle -------------------------------------------------------------------------
    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc) -> None:
        self.release()

    def release(self) -> None:
        if self._released:
            return
        self._released = True
        self.make_current()
        self._release_all()
        if self._owns_ctx:
            self.ctx.release()

    def trim(self, keep_mb: float = 0.0) -> int:
        """Free idle objects (those the last frame did not use), least recently used first,
        until at most ``keep_mb`` of them remain (0: all). Returns how many were freed. For a
        caller that knows what comes next (shots: release what no later shot uses)."""
        if self._released:
            return 0
        self.make_current()
        if keep_mb > 0:
            return self.lru.enforce(budget_bytes(keep_mb))
        return self.resources.trim() + self.targets.trim()

    def release_unused(self, keep_meshes, keep_textures) -> dict[str, int]:
        """Free now the meshes outside ``keep_meshes`` (mesh keys) and the textures reading an
        image outside ``keep_textures`` (image keys), idle or held by the last frame (its
        references are dropped); programs and targets stay. For a caller that knows what comes
        next (shots: what no later shot uses). Returns how many meshes and textures were freed."""
        if self._released:
            return {"meshes": 0, "textures": 0}
        from ..renderlist import image_keys
        self.make_current()

        def mesh_dropped(key) -> bool:
            return key not in keep_meshes

        def texture_dropped(ref) -> bool:
            return not all(k in keep_textures for k in image_keys(ref))
        drop = {"meshes": mesh_dropped, "textures": texture_dropped}
        held = []
        for kind, key in self._held:
            if kind in drop and drop[kind](key):
                getattr(self.resources, kind).release(key)
            else:
                held.append((kind, key))
        self._held = held
        caches = self.resources.caches()
        return {kind: caches[kind].trim_where(dropped) for kind, dropped in drop.items()}

    @property
    def budget(self) -> int:
        """The idle budget in bytes."""
        return self.lru.budget

    def memory(self) -> dict[str, dict[str, int]]:
        """Per kind (programs, meshes, textures, targets): resident and idle counts and
        estimated bytes, and the evictions so far."""
        out = {k: {"resident": len(c), "idle": c.idle_count(), "bytes": c.bytes(), "idle_bytes": c.idle_bytes(),
                   "evictions": c.counters.evictions} for k, c in self.resources.caches().items()}
        t = self.targets
        out["targets"] = {"resident": len(t), "idle": t.idle_count(), "bytes": t.bytes(),
                          "idle_bytes": t.idle_bytes(), "evictions": t.stats.evicted}
        return out

    def live_objects(self) -> int:
        """GL objects this executor holds between frames: cached programs, meshes (two
        buffers each), textures, the pooled targets' framebuffers and attachments, and the pass
        block (soak tests compare it with the objects moderngl has alive)."""
        res = self.resources
        return (len(res.programs.cache) + 2 * len(res.meshes.cache) + len(res.textures.cache)
                + self.targets.gl_objects() + (self._pass_block is not None))

    def _release_all(self) -> None:
        self._release_held(self._held)
        self._held = []
        self.resources.release()
        self.targets.release()
        if self._pass_block is not None:
            self._pass_block.release()
            self._pass_block = None

    def _release_held(self, held) -> None:
        for kind, key in held:
            getattr(self.resources, kind).release(key)

    # -- frame -----------------------------------------------------------------------------
    def _check(self, rl: RenderList) -> None:
        limits = output_limit_problems(rl.width, rl.height, rl.samples, self.info)
        if limits:
            raise OptionError("; ".join(f"output.{key}: {msg}" for key, msg in limits))
        problems = graph_problems(rl)
        if problems:
            raise RenderFailure("render list: " + "; ".join(problems))

    def _acquire_targets(self, rl: RenderList) -> dict[str, GpuTarget]:
        out = {}
        for t in rl.targets:
            d = t.desc
            try:
                out[t.name] = self.targets.acquire(d)
            except RenderFailure:
                raise
            except Exception as exc:
                raise OptionError(f"this GL implementation cannot create a {d.width}x{d.height} "
                                  f"render target with {d.samples} sample(s) ({exc}): lower the size "
                                  f"or samples") from None
        return out

    def execute(self, rl: RenderList) -> Frame:
        """Draw ``rl`` and read it back. Makes this executor's context current first (and
        leaves it current), so several executors (renderers) can live in one process."""
        self._check(rl)
        self.make_current()
        return self._execute(rl)

    def make_current(self) -> None:
        self.ctx.__enter__()      # moderngl/glcontext: eglMakeCurrent on this context

    def _execute(self, rl: RenderList) -> Frame:
        caches = self.resources.caches()
        before = {k: (c.counters.uploads, c.counters.reuses, c.counters.releases) for k, c in caches.items()}
        pool = self.targets.stats
        pool_before = (pool.created, pool.reused, pool.released)
        evicted_before = {k: c.counters.evictions for k, c in caches.items()} | {"targets": pool.evicted}
        held: list[tuple[str, object]] = []
        stats = FrameStats(culled=len(rl.culled), passes=len(rl.passes))
        try:
            self._prepare_environments(rl)
            self._prepare_textures(rl)
            targets = self._acquire_targets(rl)
            for p in rl.passes:
                self._run_pass(p, targets, held, stats)
            pixels = self._read(targets[rl.output])
            aovs = self._read_aovs(rl, targets)
        except Exception:
            self._release_held(held)
            raise
        finally:
            self.targets.end_frame()
        # keep what this frame uses, free what only the previous one used
        self._release_held(self._held)
        self._held = held
        for k, c in caches.items():
            stats.uploads[k] = c.counters.uploads - before[k][0]
            stats.reuses[k] = c.counters.reuses - before[k][1]
            stats.releases[k] = c.counters.releases - before[k][2]
            stats.resident[k] = len(c)
        stats.targets = {"created": pool.created - pool_before[0], "reused": pool.reused - pool_before[1],
                         "released": pool.released - pool_before[2], "resident": len(self.targets)}
        for k, m in self.memory().items():
            stats.evictions[k] = m["evictions"] - evicted_before[k]
            stats.idle[k], stats.bytes[k], stats.idle_bytes[k] = m["idle"], m["bytes"], m["idle_bytes"]
        stats.budget = self.lru.budget
        return Frame(pixels=pixels, stats=stats, frame=rl.frame, aovs=aovs)

    # -- environments (gpu/environment.py) -------------------------------------------------
    MAX_ENVIRONMENTS = 4        # prefiltered environments kept on the CPU (their textures: the GPU cache)

    def _prepare_environments(self, rl: RenderList) -> None:
        """Make (or find in memory or on disk) the prefiltered data of every environment and the
        LUT this frame samples whose textures are not resident, before any pass draws (the
        prefilter draws into its own targets)."""
        cache = self.resources.textures.cache
        for p in rl.passes:
            for it in p.items:
                for binding in it.textures:
                    src = binding.source
                    if isinstance(src, EnvironmentRef) and src not in cache:
                        self._environment(src.form, src.keys)
                    elif isinstance(src, BrdfLutRef) and src not in cache:
                        self._brdf_lut(src.size)

    def _env_disk(self):
        if not self.library.use_disk_cache:
            return None
        from ..assets.envcache import EnvironmentDiskCache
        root = self.library.disk_cache.root if self.library.disk_cache is not None else None
        return EnvironmentDiskCache(root)

    @contextmanager
    def _prefiltering(self):
        """Around a prefilter's own draws: the context current, the programs it acquires
        (:meth:`_program_for`) released after it, the state applier's memory reset."""
        self.make_current()
        self._prefilter_programs = set()
        try:
            yield
        finally:
            self.state.reset()
            for k in self._prefilter_programs:
                self.resources.programs.release(k)
            self._prefilter_programs = set()

    def _program_for(self, key):
        program = self.resources.programs.acquire(key)
        self._prefilter_programs.add(key)
        return program

    def _environment(self, form: str, keys: tuple[str, ...]):
        import time

        from . import environment as env
        ident = (form, keys)
        hit = self._environments.get(ident)
        if hit is not None:
            self._environments.move_to_end(ident)
            self.environment_stats["memory_hits"] += 1
            return hit
        t0 = time.perf_counter()
        disk = self._env_disk()
        from ..compile.environment import environment_key
        key = environment_key(form, keys)
        stored = disk.load(key) if disk is not None else None
        data = None
        if stored is not None:
            try:
                data = env.PrefilteredEnvironment(
                    specular=tuple(stored[f"specular{i}"] for i in range(env.SPECULAR_LEVELS)),
                    irradiance=stored["irradiance"])
                self.environment_stats["disk_hits"] += 1
            except KeyError:
                data = None
        if data is None:
            kind, arrays = env.source_radiance(self.library, form, keys)
            with self._prefiltering():
                data = env.prefilter(self.ctx, self._program_for, self.state, kind, arrays)
            self.environment_stats["prefiltered"] += 1
            if disk is not None:
                disk.store(key, {**{f"specular{i}": a for i, a in enumerate(data.specular)},
                                 "irradiance": data.irradiance})
        self.environment_stats["seconds"] += time.perf_counter() - t0
        self._environments[ident] = data
        while len(self._environments) > self.MAX_ENVIRONMENTS:
            self._environments.popitem(last=False)
        return data

    def _sky_levels(self, ref: SkyboxRef):
        """A skybox's texture levels (``gpu/skybox_textures.SkyLevels``): from the disk cache, or
        decoded, checked and filtered (then stored), so a second process does neither."""
        from ..compile.environment import sky_key
        from .skybox_textures import SkyLevels, prepare
        disk = self._env_disk()
        key = sky_key(ref.form, ref.keys)
        stored = disk.load(key) if disk is not None else None
        if stored is not None and all(f"level{i}" in stored for i in range(len(stored))) and stored:
            levels = tuple(stored[f"level{i}"] for i in range(len(stored)))
            return SkyLevels(levels, source=ref.keys[0].rsplit("@", 1)[0])
        from ..assets.skybox import load as load_sky
        sky = prepare(load_sky(self.library, ref.form, ref.keys))
        if disk is not None:
            disk.store(key, {f"level{i}": a for i, a in enumerate(sky.levels)})
        return sky

    #: images at least this many pixels keep their decoded levels on disk (smaller ones decode
    #: faster than an entry is read)
    TEXTURE_CACHE_MIN_PIXELS = 512 * 512

    def _prepare_textures(self, rl: RenderList) -> None:
        """The levels of the frame's image textures that are neither on the GPU nor on disk,
        made side by side on the CPU's cores (decoding and mip chains release the GIL; the
        result is the same bytes as one by one), before the passes upload them."""
        from ..renderlist import plain_texture_refs
        cache = self.resources.textures.cache
        todo = [ref for ref in plain_texture_refs(rl)
                if ref not in cache and not texture_cached_on_disk(self.library, ref)]
        if len(todo) < 2 or (os.cpu_count() or 1) < 2:
            return
        from concurrent.futures import ThreadPoolExecutor
        with ThreadPoolExecutor(max_workers=min(len(todo), os.cpu_count() or 1)) as pool:
            made = list(pool.map(self._texture_levels, todo))
        self._ready_levels = dict(zip(todo, made))

    def _texture_levels(self, ref: TextureRef) -> tuple[np.ndarray, list[np.ndarray]]:
        """An image texture's level 0 (rows bottom-up, as GL takes them) and its mipmap chain
        (``gpu/mipmaps.py``; empty without mipmaps): from the disk cache, or decoded and
        filtered (then stored when the image is big), so a second process decodes nothing."""
        if ref in self._ready_levels:               # made by _prepare_textures for this frame
            return self._ready_levels.pop(ref)
        from .mipmaps import mip_chain
        disk = self._env_disk()
        key = texture_cache_key(ref)
        stored = disk.load(key, copy=False) if disk is not None else None
        if stored is not None and "level0" in stored and all(f"level{i}" in stored for i in range(len(stored))):
            levels = [stored[f"level{i}"] for i in range(len(stored))]
            return levels[0], levels[1:]
        img = self.library.image(ref.key)
        base = np.ascontiguousarray(img.pixels[::-1])
        chain = mip_chain(base, ref.srgb) if ref.mipmaps else []
        if disk is not None and img.width * img.height >= self.TEXTURE_CACHE_MIN_PIXELS:
            disk.store(key, {f"level{i}": a for i, a in enumerate([base, *chain])})
        return base, chain

    def _brdf_lut(self, size: int) -> np.ndarray:
        if self._lut is not None and self._lut.shape[0] == size:
            return self._lut
        import time
        t0 = time.perf_counter()
        from ..compile.environment import lut_key
        from . import environment as env
        disk = self._env_disk()
        key = lut_key(size)
        stored = disk.load(key) if disk is not None else None
        lut = stored.get("lut") if stored is not None else None
        if lut is None or lut.shape != (size, size, 2):
            with self._prefiltering():
                lut = env.brdf_lut(self.ctx, self._program_for, self.state, size)
            if disk is not None:
                disk.store(key, {"lut": lut})
        self._lut = lut
        self.environment_stats["lut_seconds"] += time.perf_counter() - t0
        return lut

    def _upload_pass_data(self, p: Pass) -> None:
        if p.data is None:
            return
        data = passdata.pack(p.data)
        if self._pass_block is None:
            self._pass_block = self.ctx.buffer(reserve=passdata.SIZE)
        self._pass_block.write(data)
        self._pass_block.bind_to_uniform_block(passdata.BINDING)

    def _run_pass(self, p: Pass, targets: dict[str, GpuTarget], held: list, stats: FrameStats) -> None:
        target = targets[p.target]
        fbo = target.fbo
        assert fbo is not None                         # pooled targets are live until released
        self.state.bind(fbo)
        self.ctx.viewport = p.viewport or (0, 0, target.desc.width, target.desc.height)
        if p.clear_color is not None or p.clear_depth is not None:
            fbo.depth_mask = True                      # glClear honours the write masks
            if fbo.color_attachments:
                fbo.color_mask = (True,) * 4
            rgb = p.clear_color or (0.0, 0.0, 0.0)
            r, g, b, a = (*rgb, 1.0) if len(rgb) == 3 else rgb
            fbo.clear(r, g, b, a, depth=1.0 if p.clear_depth is None else p.clear_depth, viewport=p.clear_rect)
        self._upload_pass_data(p)
        for item in p.items:
            self._draw_item(item, targets, held, stats)
        target.finish_face(p.face)
        if target.desc.mipmaps and target.color is not None:
            target.color.build_mipmaps()               # trilinear filtering where it is sampled minified

    def _check_names(self, item: DrawItem) -> None:
        key = item.program
        declared = shader_source.declared_uniforms(key.shader, key.defines)
        names = [n for n, _ in item.uniforms] + [t.uniform for t in item.textures]
        missing = [n for n in names if n not in declared]
        inputs = shader_source.declared_inputs(key.shader, key.defines)
        missing += [f"attribute {n}" for n, _ in item.layout.vertex + item.layout.instance if n not in inputs]
        slots = [t.slot for t in item.textures]
        if len(set(slots)) != len(slots):
            missing.append(f"texture slots used twice: {slots}")
        if missing:
            raise RenderFailure(f"shaders/{key.shader}.vert|frag {dict(key.defines)}: draw item "
                                f"{item.names[0]!r} sets {', '.join(missing)}, which the program does not declare")

    def _draw_item(self, item: DrawItem, targets: dict[str, GpuTarget], held: list, stats: FrameStats) -> None:
        ctx = self.ctx
        res = self.resources
        if self.strict:
            self._check_names(item)
        program = res.programs.acquire(item.program)
        held.append(("programs", item.program))
        bound = []
        for binding in item.textures:
            src = binding.source
            if isinstance(src, TextureRef):
                texture = res.textures.acquire(src, lambda key=src.key: self.library.image(key),
                                               lambda ref=src: self._texture_levels(ref))
                held.append(("textures", src))
            elif isinstance(src, SkyboxRef):
                texture = res.textures.acquire_skybox(src, lambda s=src: self._sky_levels(s))
                held.append(("textures", src))
            elif isinstance(src, EnvironmentRef):
                from .environment import upload
                texture = res.textures.acquire_made(
                    src, lambda s=src: upload(self.ctx, self._environment(s.form, s.keys), s.part))
                held.append(("textures", src))
            elif isinstance(src, BrdfLutRef):
                from .environment import upload_lut
                texture = res.textures.acquire_made(src, lambda s=src: upload_lut(self.ctx, self._brdf_lut(s.size)))
                held.append(("textures", src))
            else:
                texture = targets[src.target].texture(src.attachment)
            bound.append((binding, texture))
        for binding, texture in bound:     # after every upload: creating a texture rebinds unit 0
            texture.use(binding.slot)
            _set(program, binding.uniform, binding.slot)
        for name, value in item.uniforms:
            _set(program, name, value)

        if item.mesh is None:                      # procedural: the vertex shader makes the vertices
            self._draw_procedural(item, program, stats)
            return

        mesh_key = item.mesh.key
        mesh = res.meshes.acquire(mesh_key, lambda: self.library.mesh(mesh_key))
        held.append(("meshes", mesh_key))
        layout = item.layout
        if sum(n for _, n in layout.vertex) != mesh.components:
            raise RenderFailure(f"mesh {mesh_key}: vertex layout {layout.vertex} does not match its "
                                f"{mesh.components} floats per vertex")
        models = item.transforms.astype(np.float64)
        normals = np.linalg.inv(models[:, :3, :3]).swapaxes(1, 2)     # inverse-transpose
        inst = np.concatenate([models.transpose(0, 2, 1).reshape(-1, 16),
                               normals.transpose(0, 2, 1).reshape(-1, 9)], axis=1).astype(np.float32)
        inst_buf = ctx.buffer(inst.tobytes())
        vao = None
        try:
            vfmt, vattrs = _format(program, list(layout.vertex))
            ifmt, iattrs = _format(program, list(layout.instance))
            content = [(mesh.vbo, vfmt, *vattrs), (inst_buf, ifmt + " /i", *iattrs)]
            vao = ctx.vertex_array(program, content, index_buffer=mesh.ibo, index_element_size=4)
            self.state.apply(item.state)
            count = item.mesh.triangle_count if item.mesh.triangle_count >= 0 else mesh.triangles
            width = MODE_WIDTH[mesh.mode]
            vao.render(_GL_MODES[mesh.mode], vertices=count * width, first=item.mesh.first_triangle * width,
                       instances=item.instances)
        finally:
            if vao is not None:
                vao.release()
            inst_buf.release()
        stats.draws += 1
        stats.instances += item.instances
        if mesh.mode == "triangles":
            stats.triangles += count * item.instances

    def _draw_procedural(self, item: DrawItem, program, stats: FrameStats) -> None:
        """``vertex_count`` vertices, once, or once per row of ``instance_data``."""
        import moderngl
        ctx = self.ctx
        if item.instance_data is None:
            vao = ctx.vertex_array(program, [])
            try:
                self.state.apply(item.state)
                vao.render(moderngl.TRIANGLES, vertices=item.vertex_count)
            finally:
                vao.release()
            return
        rows = item.instance_data
        if not len(rows):
            return
        if rows.shape[1] != sum(n for _, n in item.layout.instance):
            raise RenderFailure(f"draw item {item.names[0]!r}: instance data of {rows.shape[1]} floats "
                                f"per row does not match its layout {item.layout.instance}")
        buf = ctx.buffer(np.ascontiguousarray(rows, np.float32))
        vao = None
        try:
            ifmt, iattrs = _format(program, list(item.layout.instance))
            vao = ctx.vertex_array(program, [(buf, ifmt + " /i", *iattrs)])
            self.state.apply(item.state)
            vao.render(moderngl.TRIANGLES, vertices=item.vertex_count, instances=len(rows))
        finally:
            if vao is not None:
                vao.release()
            buf.release()
        stats.draws += 1
        stats.instances += len(rows)
        stats.triangles += item.vertex_count // 3 * len(rows)

    def _read_aovs(self, rl: RenderList, targets: dict[str, GpuTarget]) -> dict[str, np.ndarray]:
        """The AOV targets (``RenderList.aovs``, single-sample 2D rgba32f) as float32, row 0 at
        the top: ``depth`` (height, width) from the red channel, the others (height, width, 3)."""
        out = {}
        for name, target_name in rl.aovs:
            target = targets[target_name]
            d = target.desc
            if d.color != "rgba32f" or d.samples > 1 or d.kind != "2d" or target.fbo is None:
                raise RenderFailure(f"AOV target {target_name!r} must be a single-sample 2D rgba32f target, got {d}")
            n = 1 if name == "depth" else 3
            data = target.fbo.read(components=n, dtype="f4", alignment=1)
            img = np.frombuffer(data, np.float32).reshape(d.height, d.width, n)[::-1]
            out[name] = np.ascontiguousarray(img[..., 0] if n == 1 else img)
        return out

    def _read(self, target: GpuTarget) -> np.ndarray:
        d = target.desc
        if d.color != "rgba8" or d.samples > 1 or d.kind != "2d":
            raise RenderFailure(f"the output target must be a single-sample 2D rgba8 target, got {d}")
        assert target.fbo is not None                  # pooled targets are live until released
        data = target.fbo.read(components=3, alignment=1)
        img = np.frombuffer(data, np.uint8).reshape(d.height, d.width, 3)
        return np.ascontiguousarray(img[::-1])


def _set(program, name: str, value) -> None:
    """Set a uniform if the linked program kept it (the GL drops unused ones)."""
    if name not in program:
        return
    u = program[name]
    if isinstance(value, (bytes, bytearray)):
        u.write(value)
    else:
        u.value = value


def _format(program, attrs: list[tuple[str, int]]) -> tuple[str, list[str]]:
    """A buffer format that skips attributes the program optimised away."""
    parts, names = [], []
    for name, n in attrs:
        if name in program:
            parts.append(f"{n}f")
            names.append(name)
        else:
            parts.append(f"{4 * n}x")
    return " ".join(parts), names


def texture_cache_key(ref: TextureRef) -> str:
    """The disk-cache key of an image texture's decoded levels (``Executor._texture_levels``)."""
    from ..assets.envcache import content_key
    return content_key("texture", 1, (ref.key, str(ref.srgb), str(ref.mipmaps)))


def texture_cached_on_disk(library, ref: TextureRef) -> bool:
    """Whether ``ref``'s decoded levels are in the disk cache (no GL context needed)."""
    if not library.use_disk_cache:
        return False
    from ..assets.envcache import EnvironmentDiskCache
    root = library.disk_cache.root if library.disk_cache is not None else None
    return EnvironmentDiskCache(root).path(texture_cache_key(ref)).is_file()
