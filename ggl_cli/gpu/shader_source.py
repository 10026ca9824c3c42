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


_UNIFORM = re.compile(r"^\s*uniform\s+(?:(?:lowp|mediump|highp)\s+)?(\w+)\s+(\w+)\s*(?:\[[^\]]*\])?\s*;", re.M)
_BLOCK = re.compile(r"^\s*(?:layout\s*\([^)]*\)\s*)?uniform\s+(\w+)\s*\{([^}]*)\}", re.M)
_MEMBER = re.compile(r"^\s*(?:(?:lowp|mediump|highp)\s+)?(\w+)\s+(\w+)\s*(?:\[[^\]]*\])?\s*;", re.M)


@functools.lru_cache(maxsize=128)
def declared_uniforms(shader: str, defines: tuple[tuple[str, str], ...] = ()) -> frozenset[str]:
    """Names declared as uniforms (samplers included) or uniform-block members in the
    program's vertex and fragment sources: what a draw may set. The GL drops unused uniforms
    from a linked program, so strict checks compare against the source, not the program."""
    names: set[str] = set()
    for stage in ("vert", "frag"):
        text = active_text(source(f"{shader}.{stage}", defines))
        names.update(n for _, n in _UNIFORM.findall(text))
        for block, body in _BLOCK.findall(text):
            names.add(block)
            names.update(n for _, n in _MEMBER.findall(body))
    return frozenset(names)


_DIRECTIVE = re.compile(r"^\s*#\s*(ifdef|ifndef|if|elif|else|endif|define)\b\s*(.*)$")


def _condition(expr: str, defined: set[str]) -> bool:
    py = re.sub(r"defined\s*\(\s*(\w+)\s*\)", lambda mo: str(mo.group(1) in defined), expr)
    py = py.replace("&&", " and ").replace("||", " or ")
    py = re.sub(r"!(?!=)", " not ", py)
    if not re.fullmatch(r"[\sA-Za-z()]*", py) or set(re.findall(r"\w+", py)) - {"True", "False", "and", "or", "not"}:
        return True                     # an expression this reader does not evaluate: keep the text
    return bool(eval(py, {"__builtins__": {}}))


def active_text(text: str) -> str:
    """``text`` without the lines that ``#ifdef``/``#ifndef``/``#if defined(...)`` blocks
    exclude (the preprocessor subset the shaders use; other ``#if`` expressions count as true)."""
    defined: set[str] = set()
    stack: list[tuple[bool, bool]] = []          # (this branch active, some branch taken)
    out = []
    for line in text.splitlines():
        mo = _DIRECTIVE.match(line)
        active = all(a for a, _ in stack)
        if mo is None:
            if active:
                out.append(line)
            continue
        kind, rest = mo.group(1), mo.group(2).strip()
        if kind == "define":
            if active:
                defined.add(rest.split()[0] if rest else "")
                out.append(line)
        elif kind in ("ifdef", "ifndef", "if"):
            cond = (rest.split()[0] in defined) if kind == "ifdef" else \
                   (rest.split()[0] not in defined) if kind == "ifndef" else _condition(rest, defined)
            stack.append((cond, cond))
        elif kind == "elif" and stack:
            taken = stack[-1][1]
            cond = not taken and _condition(rest, defined)
            stack[-1] = (cond, taken or cond)
        elif kind == "else" and stack:
            stack[-1] = (not stack[-1][1], True)
        elif kind == "endif" and stack:
            stack.pop()
    return "\n".join(out)


_INPUT = re.compile(r"^\s*(?:layout\s*\([^)]*\)\s*)?in\s+(?:(?:lowp|mediump|highp|flat|smooth)\s+)*(\w+)\s+(\w+)\s*;",
                    re.M)


@functools.lru_cache(maxsize=128)
def declared_inputs(shader: str, defines: tuple[tuple[str, str], ...] = ()) -> frozenset[str]:
    """The vertex shader's declared ``in`` attributes (for strict vertex-layout checks)."""
    return frozenset(n for _, n in _INPUT.findall(active_text(source(f"{shader}.vert", defines))))
