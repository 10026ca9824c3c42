"""Run a RenderList on the GPU and read back the frame.

The executor owns the context and every GPU object (through :class:`ResourceManager`).
Per frame it acquires the programs, meshes and textures the list names, draws each pass
into its target with the state applier, resolves MSAA and encodes linear colour to 8 bits in one pass
(sRGB curve or plain clamp), reads back, then releases what the previous frame used, so
resources shared by consecutive frames stay resident and the rest are freed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import OptionError
from ..renderlist import DrawItem, Pass, ProgramKey, RenderList, RenderState
from .context import create_context, gpu_info, output_limit_problems
from .resources import ResourceManager
from .state import StateApplier
from .targets import MainTarget

_LIGHT_KIND = {"directional": 1, "point": 2, "spot": 3}
FULLSCREEN_STATE = RenderState(depth_test=False, depth_write=False, cull_back=False)


@dataclass
class FrameStats:
    draws: int = 0
    instances: int = 0
    triangles: int = 0
    culled: int = 0
    uploads: dict = field(default_factory=dict)    # kind -> count created this frame
    reuses: dict = field(default_factory=dict)
    releases: dict = field(default_factory=dict)
    resident: dict = field(default_factory=dict)


@dataclass(eq=False)
class Frame:
    """A rendered image: ``pixels`` uint8 (height, width, 3), row 0 at the top."""

    pixels: np.ndarray
    stats: FrameStats
    frame: int = 0


class Executor:
    def __init__(self, library, ctx=None, backend: str | None = None):
        self.ctx = ctx if ctx is not None else create_context(backend)
        self._owns_ctx = ctx is None
        self.info = gpu_info(self.ctx, backend or "egl")
        self.library = library
        self.resources = ResourceManager(self.ctx, anisotropy=min(16.0, self.info.max_anisotropy or 16.0))
        self.state = StateApplier(self.ctx)
        self._target: MainTarget | None = None
        self._held: list[tuple[str, object]] = []      # what the last frame acquired
        self._encode: dict[str, object] = {}
        self._released = False

    # -- lifecycle -------------------------------------------------------------------------
    def __enter__(self) -> "Executor":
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

    def _release_all(self) -> None:
        self._release_held(self._held)
        self._held = []
        for key in list(self._encode):
            self.resources.programs.release(self._encode.pop(key)[0])
        self.resources.release()
        if self._target is not None:
            self._target.release()
            self._target = None

    def _release_held(self, held) -> None:
        for kind, key in held:
            getattr(self.resources, kind).release(key)

    # -- frame -----------------------------------------------------------------------------
    def _check_limits(self, rl: RenderList) -> None:
        problems = output_limit_problems(rl.width, rl.height, rl.samples, self.info)
        if problems:
            raise OptionError("; ".join(f"output.{key}: {msg}" for key, msg in problems))

    def _target_for(self, rl: RenderList) -> MainTarget:
        t = self._target
        if t is None or (t.width, t.height, t.samples) != (rl.width, rl.height, rl.samples):
            if t is not None:
                t.release()
            try:
                self._target = MainTarget.create(self.ctx, rl.width, rl.height, rl.samples)
            except Exception as exc:
                self._target = None
                raise OptionError(f"this GL implementation cannot create a {rl.width}x{rl.height} "
                                  f"render target with {rl.samples} sample(s) ({exc}): lower the size "
                                  f"or samples") from None
        return self._target

    def execute(self, rl: RenderList) -> Frame:
        """Draw ``rl`` and read it back. Makes this executor's context current first (and
        leaves it current), so several executors (renderers) can live in one process."""
        self._check_limits(rl)
        self.make_current()
        return self._execute(rl)

    def make_current(self) -> None:
        self.ctx.__enter__()      # moderngl/glcontext: eglMakeCurrent on this context

    def _execute(self, rl: RenderList) -> Frame:
        before = {k: (c.counters.uploads, c.counters.reuses) for k, c in self.resources.caches().items()}
        rel_before = {k: c.counters.releases for k, c in self.resources.caches().items()}
        held: list[tuple[str, object]] = []
        stats = FrameStats(culled=len(rl.culled))
        target = self._target_for(rl)
        try:
            for p in rl.passes:
                self._draw_pass(p, target, held, stats)
            pixels = self._encode_and_read(target, rl.color_space)
        except Exception:
            self._release_held(held)
            raise
        # keep what this frame uses, free what only the previous one used
        self._release_held(self._held)
        self._held = held
        for k, c in self.resources.caches().items():
            stats.uploads[k] = c.counters.uploads - before[k][0]
            stats.reuses[k] = c.counters.reuses - before[k][1]
            stats.releases[k] = c.counters.releases - rel_before[k]
            stats.resident[k] = len(c)
        return Frame(pixels=pixels, stats=stats, frame=rl.frame)

    def _draw_pass(self, p: Pass, target: MainTarget, held: list, stats: FrameStats) -> None:
        ctx = self.ctx
        self.state.bind(target.fbo)
        ctx.viewport = (0, 0, target.width, target.height)
        if p.clear_color is not None:
            target.fbo.clear(*p.clear_color, 1.0, depth=1.0)
        vp = p.camera.view_projection
        light_uniforms = _light_uniforms(p)
        for item in p.items:
            self._draw_item(item, vp, p, light_uniforms, held, stats)

    def _draw_item(self, item: DrawItem, vp: np.ndarray, p: Pass, light_uniforms: dict,
                   held: list, stats: FrameStats) -> None:
        ctx = self.ctx
        res = self.resources
        program = res.programs.acquire(item.program)
        held.append(("programs", item.program))
        mesh = res.meshes.acquire(item.mesh.key, lambda: self.library.mesh(item.mesh.key))
        held.append(("meshes", item.mesh.key))
        tex_ref = item.material.texture
        if tex_ref is not None:
            texture = res.textures.acquire(tex_ref, lambda: self.library.image(tex_ref.key))
            held.append(("textures", tex_ref))
            texture.use(0)
            _set(program, "u_texture", 0)

        mat = item.material
        uniforms = {
            "u_view_projection": vp.T.tobytes(),
            "u_eye": p.camera.eye,
            "u_mat_ambient": mat.ambient, "u_mat_diffuse": mat.diffuse, "u_mat_specular": mat.specular,
            "u_mat_shininess": mat.shininess, "u_mat_emissive": mat.emissive,
            "u_uv_scale": mat.uv_scale, "u_uv_offset": mat.uv_offset,
        }
        for name, value in uniforms.items():
            _set(program, name, value)
        for name, value in light_uniforms.items():
            _set(program, name, value)

        models = item.transforms.astype(np.float64)
        normals = np.linalg.inv(models[:, :3, :3]).swapaxes(1, 2)     # inverse-transpose
        inst = np.concatenate([models.transpose(0, 2, 1).reshape(-1, 16),
                               normals.transpose(0, 2, 1).reshape(-1, 9)], axis=1).astype(np.float32)
        inst_buf = ctx.buffer(inst.tobytes())
        vao = None
        try:
            vfmt, vattrs = _format(program, [("in_position", 3), ("in_normal", 3), ("in_uv", 2)]
                                   + ([("in_color", 3)] if mesh.has_colors else []))
            ifmt, iattrs = _format(program, [("in_model", 16), ("in_normal_matrix", 9)])
            content = [(mesh.vbo, vfmt, *vattrs), (inst_buf, ifmt + " /i", *iattrs)]
            vao = ctx.vertex_array(program, content, index_buffer=mesh.ibo, index_element_size=4)
            self.state.apply(item.state)
            count = item.mesh.triangle_count if item.mesh.triangle_count >= 0 else mesh.triangles
            vao.render(vertices=count * 3, first=item.mesh.first_triangle * 3, instances=item.instances)
        finally:
            if vao is not None:
                vao.release()
            inst_buf.release()
        stats.draws += 1
        stats.instances += item.instances
        stats.triangles += count * item.instances

    def _encode_and_read(self, target: MainTarget, color_space: str) -> np.ndarray:
        ctx = self.ctx
        defines = target.encode_defines() + ((("SRGB", "1"),) if color_space == "srgb" else ())
        key = ProgramKey("encode", defines)
        if key not in self._encode:
            self._encode[key] = (key, self.resources.programs.acquire(key))
        program = self._encode[key][1]
        import moderngl
        self.state.bind(target.output_fbo)
        self.state.apply(FULLSCREEN_STATE)
        target.color.use(0)
        _set(program, "u_source", 0)
        vao = ctx.vertex_array(program, [])
        try:
            vao.render(moderngl.TRIANGLES, vertices=3)
        finally:
            vao.release()
        data = target.output_fbo.read(components=3, alignment=1)
        img = np.frombuffer(data, np.uint8).reshape(target.height, target.width, 3)
        return np.ascontiguousarray(img[::-1])


def _set(program, name: str, value) -> None:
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


def _light_uniforms(p: Pass) -> dict:
    from ..schema.models import MAX_LIGHTS
    lights = p.lights.lights
    n = MAX_LIGHTS

    def arr(values, width):
        a = np.zeros((n, width), np.float32)
        if values:
            a[: len(values)] = values
        return a.tobytes()

    types = np.zeros(n, np.int32)
    types[: len(lights)] = [_LIGHT_KIND[lt.kind] for lt in lights]
    return {
        "u_light_count": len(lights),
        "u_light_type": types.tobytes(),
        "u_light_position": arr([lt.position for lt in lights], 3),
        "u_light_direction": arr([lt.direction for lt in lights], 3),
        "u_light_color": arr([lt.color for lt in lights], 3),
        "u_light_ambient": arr([lt.ambient for lt in lights], 3),
        "u_light_attenuation": arr([lt.attenuation for lt in lights], 3),
        "u_light_cone": arr([(lt.cos_outer, lt.cos_inner, lt.exponent) for lt in lights], 3),
        "u_ambient": p.lights.ambient,
    }
