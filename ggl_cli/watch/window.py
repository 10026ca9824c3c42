"""``ggl watch --window``: a minimal native preview window (glfw, else moderngl-window).

It only *shows* frames: rendering stays on the render thread's headless context; this module
makes its own on-screen GL context in the main thread and uploads the newest good frame of the
selected scene as a texture whenever its version moves (Left/Right pick the scene in a folder
session, Esc or closing the window stops). Errors are in the window title and the terminal.
Without a display (``DISPLAY``/``WAYLAND_DISPLAY``) the command refuses with :data:`NO_DISPLAY`:
the browser preview is the way to watch over SSH.
"""

from __future__ import annotations

import os
import threading

from .state import WatchState

NO_DISPLAY = ("ggl watch --window: no display: use the browser preview (default): run "
              "`ggl watch SCENE.yaml` and open the printed URL; over SSH forward the port with "
              "`ssh -L 8000:127.0.0.1:8000 HOST` and open http://127.0.0.1:8000/ on your machine")
NO_BACKEND = ("ggl watch --window: needs the glfw package (pip install glfw) or moderngl-window; "
              "or use the browser preview (default)")

VERTEX = """
#version 330
out vec2 uv;
void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    uv = vec2(p.x, 1.0 - p.y);          // frame row 0 is the top
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
"""
FRAGMENT = """
#version 330
uniform sampler2D frame;
in vec2 uv;
out vec4 color;
void main() { color = vec4(texture(frame, uv).rgb, 1.0); }
"""


def display_available() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def backend() -> str | None:
    try:
        import glfw  # noqa: F401
        return "glfw"
    except Exception:  # noqa: BLE001 - ImportError, or the library failing to load
        pass
    try:
        import moderngl_window  # noqa: F401
        return "moderngl-window"
    except Exception:  # noqa: BLE001
        return None


class _View:
    """Draws the selected slot's newest frame, letterboxed, into the current context."""

    def __init__(self, ctx, state: WatchState):
        self.ctx, self.state = ctx, state
        self.prog = ctx.program(vertex_shader=VERTEX, fragment_shader=FRAGMENT)
        self.vao = ctx.vertex_array(self.prog, [])
        self.tex = None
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
        w, h = self.tex.size
        scale = min(fb_w / w, fb_h / h) if w and h else 1.0
        vw, vh = max(1, int(w * scale)), max(1, int(h * scale))
        self.ctx.viewport = ((fb_w - vw) // 2, (fb_h - vh) // 2, vw, vh)
        self.tex.use(0)
        self.vao.render(vertices=3)

    def step(self, delta: int) -> None:
        n = len(self.state.slots)
        if n:
            self.index = (self.index + delta) % n


def run_window(state: WatchState, stop: threading.Event) -> None:
    """Show the preview until the window closes or ``stop`` is set (call from the main thread)."""
    if backend() == "glfw":
        _run_glfw(state, stop)
    else:
        _run_mglw(state, stop)


def _run_glfw(state: WatchState, stop: threading.Event) -> None:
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


def _run_mglw(state: WatchState, stop: threading.Event) -> None:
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
