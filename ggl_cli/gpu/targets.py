"""Render targets: a multisampled linear float colour + depth target, its resolve texture, and
the 8-bit encode target that is read back. Kept per (size, samples) and reused across frames."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class MainTarget:
    width: int
    height: int
    samples: int
    color: object            # renderbuffer (MSAA) or texture (samples == 1), RGBA32F
    depth: object
    fbo: object
    resolved: object         # RGBA32F texture the encode pass reads
    resolve_fbo: object | None
    output: object           # RGBA8 renderbuffer
    output_fbo: object

    @classmethod
    def create(cls, ctx, width: int, height: int, samples: int) -> "MainTarget":
        size = (width, height)
        if samples > 1:
            color = ctx.renderbuffer(size, 4, samples=samples, dtype="f4")
            depth = ctx.depth_renderbuffer(size, samples=samples)
            resolved = ctx.texture(size, 4, dtype="f4")
            resolve_fbo = ctx.framebuffer(color_attachments=[resolved])
        else:
            color = ctx.texture(size, 4, dtype="f4")
            depth = ctx.depth_renderbuffer(size)
            resolved, resolve_fbo = color, None
        fbo = ctx.framebuffer(color_attachments=[color], depth_attachment=depth)
        output = ctx.renderbuffer(size, 4)
        output_fbo = ctx.framebuffer(color_attachments=[output])
        return cls(width, height, samples, color, depth, fbo, resolved, resolve_fbo, output, output_fbo)

    def resolve(self, ctx) -> None:
        if self.resolve_fbo is not None:
            ctx.copy_framebuffer(self.resolve_fbo, self.fbo)

    def release(self) -> None:
        objs = [self.output_fbo, self.output, self.resolve_fbo, self.fbo, self.depth, self.color]
        if self.resolved is not self.color:
            objs.append(self.resolved)
        for obj in objs:
            if obj is not None:
                obj.release()
        self.output_fbo = self.output = self.resolve_fbo = self.fbo = self.depth = None
        self.color = self.resolved = None
