"""``ggl watch --window``: whether a native window can be opened, and opening it.

The window itself (its GL context, shaders and drawing) lives in
:mod:`ggl_cli.gpu.preview_window`. Without a display (``DISPLAY``/``WAYLAND_DISPLAY``) the
command refuses with :data:`NO_DISPLAY`: the browser preview is the way to watch over SSH.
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


def display_available() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def backend() -> str | None:
    try:
        import glfw  # noqa: F401
        return "glfw"
    except Exception:
        pass
    try:
        import moderngl_window  # noqa: F401
        return "moderngl-window"
    except Exception:
        return None


def run_window(state: WatchState, stop: threading.Event) -> None:
    """Show the preview until the window closes or ``stop`` is set (call from the main thread)."""
    from ..gpu.preview_window import run_window as run
    run(state, stop, backend() or "moderngl-window")
