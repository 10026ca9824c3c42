"""The native preview window of ``ggl watch --window`` (glfw, else moderngl-window).

It only shows frames: rendering stays on the render thread's headless context; this module
makes its own on-screen GL context in the calling (main) thread and uploads the newest good
frame of the selected scene as a texture whenever its version moves (Left/Right pick the
scene in a folder session, Esc or closing the window stops). Errors go in the window title.
"""

from __future__ import annotations

import threading
from typing import TYPE_CHECKING

from . import shader_source

if TYPE_CHECKING:
    import moderngl


class _View:
    """Draws the selected slot's newest frame, letterboxed, into the current context."""

    def __init__(self, ctx, state):
        self.ctx, self.state = ctx, state
        self.prog = ctx.program(vertex_shader=shader_source.source("window.vert"),
                                fragment_shader=shader_source.source("window.frag"))
        self.vao = ctx.vertex_array(self.prog, [])
        self.tex: moderngl.Texture | None = None
        self.shown = (-1, -1)
        self.index = 0

    def title(self) -> str:
        s = self.state.slot(self.index)
        if s is None:
            return "ggl watch"
        t = f"ggl watch - {s.name}"
        if s.png is not None:
            t += f" - {s.width}x{s.height} {s.seconds * 1000:.1f} ms"
        if s.errors:
            t += f" - ERROR: {s.errors[0]}"
        return t

    def draw(self, fb_w: int, fb_h: int) -> None:
        s = self.state.slot(self.index)
        self.ctx.screen.use()
        self.ctx.clear(0.1, 0.1, 0.12)
        if s is None or s.pixels is None:
            return
        if (s.id, s.version) != self.shown:
            px = s.pixels
            if self.tex is not None:
                self.tex.release()
            self.tex = self.ctx.texture((px.shape[1], px.shape[0]), 3, px.tobytes(), alignment=1)
            self.shown = (s.id, s.version)
        tex = self.tex
        assert tex is not None  # made above the first time a frame is shown
        w, h = tex.size
        scale = min(fb_w / w, fb_h / h) if w and h else 1.0
        vw, vh = max(1, int(w * scale)), max(1, int(h * scale))
        self.ctx.viewport = ((fb_w - vw) // 2, (fb_h - vh) // 2, vw, vh)
        tex.use(0)
        if "u_frame" in self.prog:
            self.prog["u_frame"].value = 0
        self.vao.render(vertices=3)

    def step(self, delta: int) -> None:
        n = len(self.state.slots)
        if n:
            self.index = (self.index + delta) % n


def run_window(state, stop: threading.Event, backend: str) -> None:
    """Show the preview until the window closes or ``stop`` is set (call from the main thread);
    ``state`` is the watch session's :class:`~ggl_cli.watch.state.WatchState`."""
    if backend == "glfw":
        _run_glfw(state, stop)
    else:
        _run_mglw(state, stop)


def _run_glfw(state, stop: threading.Event) -> None:
    import glfw
    import moderngl
    if not glfw.init():
        raise RuntimeError("glfw could not initialise the display")
    try:
        glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 3)
        glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
        glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
        glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
        win = glfw.create_window(800, 600, "ggl watch", None, None)
        if not win:
            raise RuntimeError("glfw could not open a window")
        glfw.make_context_current(win)
        glfw.swap_interval(1)
        view = _View(moderngl.create_context(), state)

        def on_key(_w, key, _sc, action, _mods):
            if action != glfw.PRESS:
                return
            if key == glfw.KEY_ESCAPE:
                glfw.set_window_should_close(win, True)
            elif key == glfw.KEY_RIGHT:
                view.step(1)
            elif key == glfw.KEY_LEFT:
                view.step(-1)

        glfw.set_key_callback(win, on_key)
        last_title = ""
        while not glfw.window_should_close(win) and not stop.is_set():
            glfw.wait_events_timeout(0.05)
            view.draw(*glfw.get_framebuffer_size(win))
            glfw.swap_buffers(win)
            t = view.title()
            if t != last_title:
                glfw.set_window_title(win, t)
                last_title = t
        glfw.destroy_window(win)
    finally:
        glfw.terminate()


def _run_mglw(state, stop: threading.Event) -> None:
    import time

    import moderngl_window as mglw
    mglw.settings.WINDOW["gl_version"] = (3, 3)
    mglw.settings.WINDOW["title"] = "ggl watch"
    mglw.settings.WINDOW["size"] = (800, 600)
    wnd = mglw.create_window_from_settings()
    view = _View(wnd.ctx, state)
    last_title = ""
    while not wnd.is_closing and not stop.is_set():
        view.draw(*wnd.buffer_size)
        wnd.swap_buffers()
        t = view.title()
        if t != last_title:
            wnd.title = t
            last_title = t
        time.sleep(0.03)
    wnd.destroy()
