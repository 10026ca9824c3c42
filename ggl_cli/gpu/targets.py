"""Render targets from descriptions (:class:`~ggl_cli.renderlist.TargetDesc`) and the pool that
keeps them across frames.

A 2D target is a framebuffer with a colour texture (multisampled with samples > 1; MSAA is
resolved by whichever pass samples it, e.g. the output pass's shader, so no blit is needed)
and a depth renderbuffer, or a depth texture when ``sampled_depth``. A cube target is a
colour cube texture (moderngl cannot attach a cube face to a framebuffer): each face pass
draws into one 2D face framebuffer of the same description, which is then copied into the
face of the cube.

:class:`TargetPool` hands out targets by description: a frame acquires one per declared
target (two targets with equal descriptions get two objects), targets are created only when
the pool has no free one, and after a frame the ones it did not use are released.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, cast

from ..errors import RenderFailure
from ..renderlist import TargetDesc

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
            if desc.depth is not None:
                depth = (ctx.depth_texture(size, samples=ms) if desc.sampled_depth
                         else ctx.depth_renderbuffer(size, samples=ms))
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

    def release(self) -> None:
        for obj in (self.fbo, self.face_color, self.depth, self.color):
            if obj is not None:
                obj.release()
        self.fbo = self.face_color = self.depth = self.color = None


@dataclass
class PoolStats:
    created: int = 0
    reused: int = 0
    released: int = 0


@dataclass(eq=False)
class TargetPool:
    ctx: object
    free: dict[TargetDesc, list[GpuTarget]] = field(default_factory=dict)    # not used by the current frame
    busy: dict[TargetDesc, list[GpuTarget]] = field(default_factory=dict)    # acquired this frame
    stats: PoolStats = field(default_factory=PoolStats)

    def acquire(self, desc: TargetDesc) -> GpuTarget:
        spare = self.free.get(desc)
        if spare:
            t = spare.pop()
            self.stats.reused += 1
        else:
            t = GpuTarget.create(self.ctx, desc)
            self.stats.created += 1
        self.busy.setdefault(desc, []).append(t)
        return t

    def end_frame(self) -> None:
        """The frame is done: keep what it used for the next frame, release the rest."""
        for targets in self.free.values():
            for t in targets:
                t.release()
                self.stats.released += 1
        self.free, self.busy = self.busy, {}

    def __len__(self) -> int:
        return sum(len(v) for v in self.free.values()) + sum(len(v) for v in self.busy.values())

    def release(self) -> None:
        for group in (self.free, self.busy):
            for targets in group.values():
                for t in targets:
                    t.release()
                    self.stats.released += 1
            group.clear()
