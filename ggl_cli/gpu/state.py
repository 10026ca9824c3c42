"""The one place that applies fixed-function GL state for a draw: depth test, function and
writes, face culling, blending, colour writes and polygon offset (a :class:`RenderState`)."""

from __future__ import annotations

from ..renderlist import RenderState

_DEPTH_FUNC = {"<": "<", "<=": "<=", "==": "==", ">=": ">=", ">": ">", "!=": "!=", "never": "0", "always": "1"}


class StateApplier:
    """Tracks the state last applied so redundant changes are skipped."""

    def __init__(self, ctx):
        self.ctx = ctx
        self.current: RenderState | None = None
        self.framebuffer = None

    def bind(self, framebuffer) -> None:
        """Make ``framebuffer`` the draw target (depth and colour masks are framebuffer state in moderngl)."""
        framebuffer.use()
        self.framebuffer = framebuffer
        self.current = None

    def apply(self, state: RenderState) -> None:
        if state == self.current:
            return
        import moderngl
        ctx = self.ctx
        flags = moderngl.PROGRAM_POINT_SIZE      # point draws set gl_PointSize (point_size)
        if state.depth_test:
            flags |= moderngl.DEPTH_TEST
        if state.cull != "none":
            flags |= moderngl.CULL_FACE
        if state.blend != "none":
            flags |= moderngl.BLEND
        ctx.enable_only(flags)
        if state.depth_test:
            ctx.depth_func = _DEPTH_FUNC[state.depth_func]
        if state.cull != "none":
            ctx.cull_face = state.cull
        ctx.front_face = state.front_face
        if self.framebuffer is not None:
            self.framebuffer.depth_mask = state.depth_write
            if self.framebuffer.color_attachments:
                self.framebuffer.color_mask = (state.color_write,) * 4
        if state.blend != "none":
            ctx.blend_equation = moderngl.FUNC_ADD
            ctx.blend_func = {
                "alpha": (moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA),
                "premultiplied": (moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA),
                "additive": (moderngl.SRC_ALPHA, moderngl.ONE),
            }[state.blend]
        ctx.polygon_offset = state.polygon_offset
        self.current = state

    def reset(self) -> None:
        self.current = None
