"""Render targets: a linear float colour + depth target (a multisample texture with MSAA) and
the 8-bit target the encode pass writes and that is read back. Kept per (size, samples)
and reused across frames. MSAA is resolved by the encode shader itself (a box average of
the samples in linear light), so no blit is needed."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class MainTarget:
    width: int
    height: int
    samples: int
    color: object            # RGBA32F texture, multisampled when samples > 1
    depth: object
    fbo: object
    output: object           # RGBA8 renderbuffer
    output_fbo: object

    @classmethod
    def create(cls, ctx, width: int, height: int, samples: int) -> "MainTarget":
        size = (width, height)
        ms = samples if samples > 1 else 0
        color = ctx.texture(size, 4, samples=ms, dtype="f4")
        depth = ctx.depth_renderbuffer(size, samples=ms)
        fbo = ctx.framebuffer(color_attachments=[color], depth_attachment=depth)
        output = ctx.renderbuffer(size, 4)
        output_fbo = ctx.framebuffer(color_attachments=[output])
        return cls(width, height, samples, color, depth, fbo, output, output_fbo)

    def encode_defines(self) -> tuple[tuple[str, str], ...]:
        return (("SAMPLES", str(self.samples)),) if self.samples > 1 else ()

    def release(self) -> None:
        for obj in (self.output_fbo, self.output, self.fbo, self.depth, self.color):
            if obj is not None:
                obj.release()
        self.output_fbo = self.output = self.fbo = self.depth = self.color = None
