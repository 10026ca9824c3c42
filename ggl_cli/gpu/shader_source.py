"""Shader files from ``shaders/`` with ``#include "..."`` expanded and ``#define``s injected.

Pure text; cached per (file, defines). Include paths are relative to the shaders folder and
may not leave it.
"""

from __future__ import annotations

import functools
import re
from pathlib import Path

from ..errors import RenderFailure
from ..resources_path import data_dir

GLSL_VERSION = "#version 330 core"
_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$', re.M)


def shader_dir() -> Path:
    return data_dir("shaders")


@functools.lru_cache(maxsize=64)
def _read(rel: str) -> str:
    root = shader_dir().resolve()
    path = (root / rel).resolve()
    if root not in path.parents:
        raise RenderFailure(f"shader include outside the shaders folder: {rel}")
    try:
        return path.read_text(encoding="utf-8")
    except OSError as exc:
        raise RenderFailure(f"{path}: cannot read shader ({exc.strerror})") from None


def expand(rel: str, seen: tuple[str, ...] = ()) -> str:
    if rel in seen:
        raise RenderFailure(f"shader include cycle: {' -> '.join(seen + (rel,))}")
    text = _read(rel)
    return _INCLUDE.sub(lambda mo: expand(mo.group(1), seen + (rel,)), text)


@functools.lru_cache(maxsize=128)
def source(rel: str, defines: tuple[tuple[str, str], ...] = ()) -> str:
    head = [GLSL_VERSION] + [f"#define {k} {v}" for k, v in defines]
    return "\n".join(head) + "\n#line 1\n" + expand(rel)
