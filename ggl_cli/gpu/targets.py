"""Render targets from descriptions (:class:`~ggl_cli.renderlist.TargetDesc`) and the pool that
keeps them across frames.

A 2D target is a framebuffer with a colour texture (multisampled with samples > 1; MSAA is
resolved by whichever pass samples it, e.g. the output pass's shader, so no blit is needed)
and a depth renderbuffer, or a depth texture when ``sampled_depth`` (compared ``<=`` with
linear filtering: read through ``sampler2DShadow``; no colour: a depth-only target, the
shadow maps). A cube target is a
colour cube texture (moderngl cannot attach a cube face to a framebuffer): each face pass
draws into one 2D face framebuffer of the same description, which is then copied into the
face of the cube.

:class:`TargetPool` hands out targets by description: a frame acquires one per declared
target (two targets with equal descriptions get two objects), targets are created only when
the pool has no free one. After a frame, the targets it used are kept for the next one; those
it did not use become idle in the executor's :class:`~ggl_cli.gpu.refcache.IdleLru` (their
bytes: :meth:`TargetDesc.bytes`), reused by a later frame that declares the same
description, freed least recently used first when the idle bytes exceed the budget (budget
0: at the end of the first frame that does not use them), or by :meth:`TargetPool.trim`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, cast

from ..errors import RenderFailure
from ..renderlist import TargetDesc
from .refcache import IdleLru

if TYPE_CHECKING:
    import moderngl

_DTYPE = {"rgba32f": "f4", "rgba16f": "f2", "rgba8": "f1"}


@dataclass(eq=False)
class GpuTarget:
    desc: TargetDesc
    color: moderngl.Texture | moderngl.TextureCube | None   # Texture (2D) or TextureCube
    depth: moderngl.Renderbuffer | moderngl.Texture | None  # Renderbuffer or depth Texture
    fbo: moderngl.Framebuffer | None    # what passes draw into (a cube's face framebuffer); None once released
    face_color: moderngl.Texture | None = None  # cube targets: the 2D colour texture a face is drawn into

    @classmethod
    def create(cls, ctx, desc: TargetDesc) -> GpuTarget:
        size = (desc.width, desc.height)
        ms = desc.samples if desc.samples > 1 else 0
        if desc.kind == "cube" and (ms or desc.color is None or desc.sampled_depth or desc.width != desc.height):
                raise RenderFailure(f"cube target {desc}: needs a square colour target, one sample, "
                                f"no sampled depth")
        color = face = depth = None
        try:
            if desc.color is not None:
                if desc.kind == "cube":
                    color = ctx.texture_cube(size, 4, dtype=_DTYPE[desc.color])
                    face = ctx.texture(size, 4, dtype=_DTYPE[desc.color])
                else:
                    color = ctx.texture(size, 4, samples=ms, dtype=_DTYPE[desc.color])
                    if desc.mipmaps and not ms:        # an offscreen view sampled by materials:
                        color.repeat_x = color.repeat_y = False   # edges clamped, like a screen
            if desc.depth is not None:
                depth = (ctx.depth_texture(size, samples=ms) if desc.sampled_depth
                         else ctx.depth_renderbuffer(size, samples=ms))
                if desc.sampled_depth and not ms:     # shadow maps: sampler2DShadow, hardware 2x2 PCF
                    depth.compare_func = "<="
                    depth.filter = (ctx.LINEAR, ctx.LINEAR)
                    depth.repeat_x = depth.repeat_y = False
            fbo = ctx.framebuffer(color_attachments=[a for a in (face or color,) if a is not None],
                                  depth_attachment=depth)
        except Exception:
            for obj in (face, color, depth):
                if obj is not None:
                    obj.release()
            raise
        return cls(desc, color, depth, fbo, face)

    def texture(self, attachment: str):
        """The attachment a later pass samples."""
        tex = self.color if attachment == "color" else self.depth
        if tex is None or (attachment == "depth" and not self.desc.sampled_depth):
            raise RenderFailure(f"target {self.desc} has no sampled {attachment} attachment")
        return tex

    def finish_face(self, face: int | None) -> None:
        """After a pass drew a cube face: copy it into the cube texture."""
        if self.desc.kind != "cube":
            return
        if face is None or not 0 <= face < 6:
            raise RenderFailure(f"a pass into cube target {self.desc} must name a face 0..5, got {face}")
        cube = cast("moderngl.TextureCube", self.color)   # kind "cube": made by ctx.texture_cube
        assert self.face_color is not None                # cube targets always have a face texture
        cube.write(face, self.face_color.read())

    def gl_objects(self) -> int:
        """The GL objects it holds (framebuffer, colour, depth, cube face texture)."""
        return sum(obj is not None for obj in (self.fbo, self.face_color, self.depth, self.color))

    def release(self) -> None:
        for obj in (self.fbo, self.face_color, self.depth, self.color):
            if obj is not None:
                obj.release()
        self.fbo = self.face_color = self.depth = self.color = None


@dataclass
class PoolStats:
    created: int = 0
    reused: int = 0
    released: int = 0     # freed for any reason
    evicted: int = 0      # of those: idle ones freed by the budget


@dataclass(eq=False)
class TargetPool:
    ctx: object
    lru: IdleLru = field(default_factory=IdleLru)     # the executor's (shared); own one: budget 0
    free: dict[TargetDesc, list[GpuTarget]] = field(default_factory=dict)    # not used by the current frame
    busy: dict[TargetDesc, list[GpuTarget]] = field(default_factory=dict)    # acquired this frame
    stats: PoolStats = field(default_factory=PoolStats)
    _idle: set[GpuTarget] = field(default_factory=set)    # in ``free`` and not used by the last frame

    def acquire(self, desc: TargetDesc) -> GpuTarget:
        spare = self.free.get(desc)
        if spare:
            t = spare.pop()                       # the most recently used one
            if not spare:
                del self.free[desc]
            if t in self._idle:
                self._idle.discard(t)
                self.lru.remove(self, t)
            self.stats.reused += 1
        else:
            t = GpuTarget.create(self.ctx, desc)
            self.stats.created += 1
        self.busy.setdefault(desc, []).append(t)
        return t

    def end_frame(self) -> None:
        """The frame is done: keep what it used for the next frame; what it did not use
        becomes idle (then the budget applies)."""
        for targets in self.free.values():
            for t in targets:
                if t not in self._idle:
                    self._idle.add(t)
                    self.lru.add(self, t, t.desc.bytes())
        for desc, targets in self.busy.items():
            self.free.setdefault(desc, []).extend(targets)     # most recently used last
        self.busy = {}
        self.lru.enforce()

    def _evict(self, key) -> None:
        """Called by the LRU (the target is already off its list)."""
        self._free(key)
        self.stats.evicted += 1

    def _free(self, t: GpuTarget) -> None:
        self._idle.discard(t)
        group = self.free.get(t.desc, [])
        if t in group:
            group.remove(t)
            if not group:
                del self.free[t.desc]
        t.release()
        self.stats.released += 1

    def trim(self) -> int:
        """Free every idle target now; returns how many."""
        idle = list(self._idle)
        for t in idle:
            self.lru.remove(self, t)
            self._free(t)
        return len(idle)

    def __len__(self) -> int:
        return sum(len(v) for v in self.free.values()) + sum(len(v) for v in self.busy.values())

    def idle_count(self) -> int:
        return len(self._idle)

    def gl_objects(self) -> int:
        return sum(t.gl_objects() for group in (self.free, self.busy) for ts in group.values() for t in ts)

    def bytes(self) -> int:
        return sum(t.desc.bytes() for group in (self.free, self.busy) for ts in group.values() for t in ts)

    def idle_bytes(self) -> int:
        return sum(t.desc.bytes() for t in self._idle)

    def release(self) -> None:
        for group in (self.free, self.busy):
            for targets in group.values():
                for t in targets:
                    self.lru.remove(self, t)
                    t.release()
                    self.stats.released += 1
            group.clear()
        self._idle.clear()
