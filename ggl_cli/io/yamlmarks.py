"""YAML loading that keeps where every value came from.

:func:`load_yaml_with_marks` returns plain Python data plus a :class:`Marks` table mapping
each path (a tuple of keys and list indices) to its 1-based (line, column). Key positions are
kept separately so an unknown key can be reported at the key itself.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from ..errors import Diagnostic, SceneError

Loc = tuple[Any, ...]


@dataclass
class Marks:
    """Positions of values (``values``) and of mapping keys (``keys``) by path."""

    values: dict[Loc, tuple[int, int]] = field(default_factory=dict)
    keys: dict[Loc, tuple[int, int]] = field(default_factory=dict)

    def find(self, loc: Loc, prefer_key: bool = False) -> tuple[int, int]:
        """Position of ``loc`` or of its nearest known ancestor; (0, 0) when none."""
        loc = tuple(loc)
        while True:
            if prefer_key and loc in self.keys:
                return self.keys[loc]
            if loc in self.values:
                return self.values[loc]
            if loc in self.keys:
                return self.keys[loc]
            if not loc:
                return (0, 0)
            loc = loc[:-1]


def _mark(node: yaml.Node) -> tuple[int, int]:
    return node.start_mark.line + 1, node.start_mark.column + 1


class _Builder:
    def __init__(self, file: str, loader):
        self.file = file
        self.loader = loader
        self.marks = Marks()

    def build(self, node: yaml.Node, loc: Loc) -> Any:
        self.marks.values[loc] = _mark(node)
        if isinstance(node, yaml.MappingNode):
            out: dict[Any, Any] = {}
            self.loader.flatten_mapping(node)
            for key_node, value_node in node.value:
                key = self.loader.construct_object(key_node, deep=True)
                if isinstance(key, (list, dict)):
                    line, col = _mark(key_node)
                    raise SceneError(Diagnostic(self.file, line, col, "", "mapping keys must be plain values"))
                if key in out:
                    line, col = _mark(key_node)
                    raise SceneError(Diagnostic(self.file, line, col, _dotted(loc + (key,)),
                                                f"duplicate key '{key}'"))
                self.marks.keys[loc + (key,)] = _mark(key_node)
                out[key] = self.build(value_node, loc + (key,))
            return out
        if isinstance(node, yaml.SequenceNode):
            return [self.build(child, loc + (i,)) for i, child in enumerate(node.value)]
        return self.loader.construct_object(node, deep=True)


def _dotted(loc: Loc) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


dotted_path = _dotted


def load_yaml_with_marks(path: str | Path) -> tuple[Any, Marks, str]:
    """Read ``path`` and return ``(data, marks, text)``. Raises :class:`SceneError` on any problem."""
    path = Path(path)
    file = str(path)
    try:
        raw = path.read_bytes()
    except IsADirectoryError:
        raise SceneError(Diagnostic(file, message="is a directory, expected a scene file")) from None
    except FileNotFoundError:
        raise SceneError(Diagnostic(file, message="scene file not found")) from None
    except OSError as exc:
        raise SceneError(Diagnostic(file, message=f"cannot read scene file: {exc.strerror}")) from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise SceneError(Diagnostic(file, line, 0, "", "file is not UTF-8 text")) from None
    return load_yaml_text(text, file) + (text,)


_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)   # libyaml when available: ~10x faster


def load_yaml_text(text: str, file: str = "<string>") -> tuple[Any, Marks]:
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            raise SceneError(Diagnostic(file, 1, 1, "", "scene file is empty"))
        builder = _Builder(file, loader)
        data = builder.build(node, ())
        return data, builder.marks
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (0, 0)
        problem = exc.problem or exc.context or "invalid YAML"
        if exc.context and exc.problem:
            problem = f"{exc.context}: {exc.problem}" if "while" not in exc.context else exc.problem
        raise SceneError(Diagnostic(file, line, col, "", f"YAML syntax error: {problem}")) from None
    except yaml.YAMLError as exc:
        raise SceneError(Diagnostic(file, message=f"YAML error: {exc}")) from None
    finally:
        loader.dispose()
