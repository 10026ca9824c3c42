"""ggl: a declarative scene renderer. YAML scene -> RenderList -> headless moderngl -> image.

The Python API (``import ggl_cli as ggl``):

- ``ggl.render(scene, frame=0, base_dir=None, aovs=())``: one frame's pixels, uint8
  ``(height, width, 3)``, row 0 at the top.
- ``ggl.Renderer()``: a context manager holding one warm OpenGL context and its caches;
  ``.render(scene, frame)`` and ``.frames(scene, range)`` give ``ggl.Result`` objects
  (``.pixels``, ``.image()``, ``.aovs``, ``.save(path)``; Jupyter shows them as images).
- ``ggl.Scene``: the scene file as a pydantic model (``Scene.model_validate(dict)``,
  ``.to_yaml()``); ``ggl.load(path)`` reads a file; ``ggl.check(scene)`` validates one.
- ``ggl.GglError``, ``ggl.SceneError``, ``ggl.AssetError``: bad input, with the command line's
  messages.

A scene is a path to a scene or model file, a dict with the scene file's keys, or a Scene.
Importing this package is cheap: the API, pydantic, numpy and OpenGL load on first use.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ._version import __version__
from .errors import AssetError, GglError, SceneError

if TYPE_CHECKING:
    from .api import AOV_NAMES, Renderer, Result, SceneLike, check, load, render
    from .schema.models import Scene

#: Public names loaded on first use: name -> module.
_LAZY = {"render": "api", "Renderer": "api", "Result": "api", "load": "api", "check": "api",
         "SceneLike": "api", "AOV_NAMES": "api", "Scene": "schema.models"}

__all__ = ["AOV_NAMES", "AssetError", "GglError", "Renderer", "Result", "Scene", "SceneError", "SceneLike",
           "__version__", "check", "load", "render"]


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'ggl_cli' has no attribute {name!r}")
    import importlib
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value               # once: later lookups are plain attribute reads
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
