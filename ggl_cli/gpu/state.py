"""The one place that applies fixed-function GL state (depth, culling, blending) for a draw."""

from __future__ import annotations

from ..renderlist import RenderState


class StateApplier:
    """Tracks the state last applied so redundant changes are skipped."""

    def __init__(self, ctx):
        self.ctx = ctx
        self.current: RenderState | None = None
        self.framebuffer = None

    def bind(self, framebuffer) -> None:
        """Make ``framebuffer`` the draw target (depth writes are framebuffer state in moderngl)."""
        framebuffer.use()
        self.framebuffer = framebuffer
        self.current = None

    def apply(self, state: RenderState) -> None:
        if state == self.current:
            return
        import moderngl
        flags = 0
        if state.depth_test:
            flags |= moderngl.DEPTH_TEST
        if state.cull_back:
            flags |= moderngl.CULL_FACE
        if state.blend:
            flags |= moderngl.BLEND
        self.ctx.enable_only(flags)
        if state.cull_back:
            self.ctx.cull_face = "back"
        if self.framebuffer is not None:
            self.framebuffer.depth_mask = state.depth_write
        if state.blend:
            self.ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        self.current = state

    def reset(self) -> None:
        self.current = None
