"""Validate scene data against the models and map every error back to ``file:line:col``.

All errors are collected (pydantic's and the cross-reference checks: material names, unique
object names, light limit, meshes and textures on disk, features not supported yet) and
raised together as one :class:`SceneError`. Misspelt keys and enum values get a did-you-mean.
"""

from __future__ import annotations

import difflib
import re
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from ..errors import Diagnostic, SceneError
from ..io.paths import resolve_relative
from ..io.scene_files import is_mesh_path
from ..io.yamlmarks import Loc, Marks, dotted_path, load_yaml_with_marks
from . import models as m


@dataclass(frozen=True)
class ParsedScene:
    """A validated scene with where it came from."""

    scene: m.Scene
    path: Path          # the scene file
    marks: Marks
    text: str
    #: Values derived from the scene once and reused by every frame compiled from it (the
    #: compile stages' time-independent work, see ``compile/evaluate.py``); never compared.
    memo: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def base_dir(self) -> Path:
        return self.path.parent

    def resolve(self, rel: str) -> Path:
        return resolve_relative(self.base_dir, rel)


def _suggest(word: str, options: typing.Iterable[str]) -> str:
    opts = [str(o) for o in options]
    close = difflib.get_close_matches(str(word), opts, n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


def _unwrap(tp: Any) -> Any:
    """Strip Annotated / Optional down to the interesting type."""
    while True:
        origin = typing.get_origin(tp)
        if origin is typing.Annotated:
            tp = typing.get_args(tp)[0]
            continue
        if origin is typing.Union:
            args = [a for a in typing.get_args(tp) if a is not type(None)]
            if len(args) == 1:
                tp = args[0]
                continue
        return tp


def _model_at(loc: Loc, data: Any) -> tuple[type[BaseModel] | None, Any]:
    """The model class that validates the mapping at ``loc`` (and that mapping), if any."""
    tp: Any = m.Scene
    cur = data
    for part in loc:
        tp = _unwrap(tp)
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            field = tp.model_fields.get(part)
            if field is None:
                return None, None
            tp = field.annotation
        else:
            origin = typing.get_origin(tp)
            args = typing.get_args(tp)
            if origin in (list, tuple) and args:
                tp = args[0]
            elif origin is dict and len(args) == 2:
                tp = args[1]
            else:
                return None, None
        try:
            cur = cur[part]
        except (KeyError, IndexError, TypeError):
            cur = None
        tp = _unwrap(tp)
        if typing.get_origin(tp) is typing.Union and isinstance(cur, dict):
            # discriminated union of lights: pick the member named by ``type``
            for member in typing.get_args(tp):
                member = _unwrap(member)
                if isinstance(member, type) and issubclass(member, BaseModel):
                    f = member.model_fields.get("type")
                    if f is not None and cur.get("type") in typing.get_args(f.annotation):
                        tp = member
                        break
    tp = _unwrap(tp)
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        return tp, cur
    return None, cur


def _clean_loc(loc: tuple, data: Any) -> Loc:
    """Drop pydantic's union-member tags (``'point'``, ``'tuple[...]'``) that are not in the data."""
    out: list[Any] = []
    cur = data
    for part in loc:
        if isinstance(cur, dict):
            if part in cur:
                out.append(part)
                cur = cur[part]
            elif isinstance(part, str) and ("[" in part or part == cur.get("type") or part in m.LIGHT_TYPES
                                           or part in ("float", "int", "str", "constrained-float")):
                continue
            else:
                out.append(part)
                cur = None
        elif isinstance(cur, list):
            if isinstance(part, int) and 0 <= part < len(cur):
                out.append(part)
                cur = cur[part]
            elif isinstance(part, str):
                continue
            else:
                out.append(part)
                cur = None
        else:
            if isinstance(part, str) and ("[" in part or part in ("float", "int", "constrained-float")):
                continue
            out.append(part)
    return tuple(out)


def _got(value: Any) -> str:
    if isinstance(value, (dict, list)):
        return ""
    text = repr(value)
    if len(text) > 40:
        text = text[:37] + "..."
    return f" (got {text})"


def _value_at(data: Any, loc: Loc) -> Any:
    cur = data
    for part in loc:
        try:
            cur = cur[part]
        except (KeyError, IndexError, TypeError):
            return None
    return cur


# fields whose type is a union: one clear message instead of one per alternative
_UNION_FIELDS = {"scale": "should be a positive number or a list [x, y, z] of positive numbers"}


def _pydantic_diagnostics(exc: ValidationError, data: Any, marks: Marks, file: str) -> list[Diagnostic]:
    diags: list[Diagnostic] = []
    seen: set[tuple] = set()
    merged: set[Loc] = set()
    for err in exc.errors(include_url=False):
        loc = _clean_loc(err["loc"], data)
        for i in range(len(loc), 0, -1):
            field = loc[i - 1]
            if isinstance(field, str) and field in _UNION_FIELDS and len(err["loc"]) > len(loc):
                here = loc[:i]
                if here not in merged:
                    merged.add(here)
                    value = _value_at(data, here)
                    line, col = marks.find(here)
                    diags.append(Diagnostic(file, line, col, dotted_path(here),
                                            f"{_UNION_FIELDS[field]}{_got(value)}"))
                loc = None
                break
        if loc is None:
            continue
        etype = err["type"]
        msg = err["msg"]
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, "):]
        if etype in ("float_parsing", "int_parsing"):     # drop ", unable to parse string as ..."
            msg = msg.split(",")[0]
        prefer_key = False
        if etype == "extra_forbidden":
            key = loc[-1] if loc else ""
            model, _ = _model_at(loc[:-1], data)
            options = list(model.model_fields) if model else []
            msg = f"unknown key '{key}'{_suggest(key, options)}"
            prefer_key = True
        elif etype == "missing":
            parent = _value_at(data, loc[:-1])
            if loc and isinstance(loc[-1], int) and isinstance(parent, list):
                # a short [x, y, z]: report the list, not its missing element
                loc = loc[:-1]
                msg = f"expected a list of 3 numbers, got {len(parent)}"
                line, col = marks.find(loc)
            else:
                msg = f"required key '{loc[-1]}' is missing" if loc else "required key is missing"
                line, col = marks.find(loc[:-1])
            d = Diagnostic(file, line, col, dotted_path(loc), msg)
            if (d.line, d.path, d.message) not in seen:
                seen.add((d.line, d.path, d.message))
                diags.append(d)
            continue
        elif etype in ("literal_error", "union_tag_invalid", "enum"):
            expected = re.findall(r"'([^']*)'", str(err.get("ctx", {}).get("expected", "")) or "")
            if etype == "union_tag_invalid":
                expected = list(m.LIGHT_TYPES)
                value = err.get("ctx", {}).get("tag")
                loc = loc + ("type",)
                msg = f"unknown light type '{value}': expected one of {', '.join(expected)}{_suggest(value, expected)}"
            else:
                value = err.get("input")
                msg = f"{msg}{_got(value)}{_suggest(value, expected) if isinstance(value, str) else ''}"
        elif etype == "union_tag_not_found":
            msg = f"a light needs a 'type': one of {', '.join(m.LIGHT_TYPES)}"
        elif etype == "too_long" or etype == "too_short":
            msg = f"{msg}{_got(err.get('input'))}"
        else:
            msg = f"{msg}{_got(err.get('input'))}"
        line, col = marks.find(loc, prefer_key=prefer_key)
        key = (line, col, dotted_path(loc), msg)
        if key in seen:
            continue
        seen.add(key)
        diags.append(Diagnostic(file, line, col, dotted_path(loc), msg))
    return diags


def _iter_objects(objs: list[m.SceneObject], loc: Loc):
    for i, obj in enumerate(objs):
        here = loc + (i,)
        yield obj, here
        yield from _iter_objects(obj.children, here + ("children",))


def _semantic_diagnostics(scene: m.Scene, marks: Marks, path: Path) -> list[Diagnostic]:
    file = str(path)
    diags: list[Diagnostic] = []

    def add(loc: Loc, msg: str, prefer_key: bool = False) -> None:
        line, col = marks.find(loc, prefer_key=prefer_key)
        diags.append(Diagnostic(file, line, col, dotted_path(loc), msg))

    for key in m.NOT_SUPPORTED_YET:
        if getattr(scene, key) is not None:
            add((key,), f"'{key}' is not supported yet in this version of ggl", prefer_key=True)

    lights = [lt for lt in scene.lights if lt.type != "ambient"]
    if len(lights) > m.MAX_LIGHTS:
        add(("lights",), f"too many lights: {len(lights)} (at most {m.MAX_LIGHTS} non-ambient lights)",
            prefer_key=True)

    mats = scene.materials

    def check_material(name: str | None, loc: Loc) -> None:
        if name is not None and name not in mats:
            known = ", ".join(sorted(mats)) or "none defined"
            add(loc, f"unknown material '{name}'{_suggest(name, mats)} (materials: {known})")

    from ..io.scene_files import declared_files
    for f in declared_files(scene, path.parent):
        if f.kind == "mesh":
            from ..assets.registry_names import MESH_EXTENSIONS
            suffix = f.path.suffix.lower()
            if suffix not in MESH_EXTENSIONS:
                add(f.loc, f"unsupported mesh file type '{suffix or f.written}': supported are "
                    + ", ".join(MESH_EXTENSIONS))
                continue
        if not f.path.exists():
            add(f.loc, f"{f.kind} file not found: {f.path}")
        elif f.path.is_dir():
            add(f.loc, f"{f.kind} path is a directory, expected a file: {f.path}")

    if scene.ground is not None:
        check_material(scene.ground.material, ("ground", "material"))

    names: dict[str, Loc] = {}
    for obj, loc in _iter_objects(scene.objects, ("objects",)):
        check_material(obj.material, loc + ("material",))
        if obj.name is not None:
            if obj.name in names:
                add(loc + ("name",), f"duplicate object name '{obj.name}' (first used at {dotted_path(names[obj.name])})")
            else:
                names[obj.name] = loc
        if not is_mesh_path(obj.mesh) and obj.mesh not in m.BUILTIN_MESHES:
            add(loc + ("mesh",), f"unknown built-in mesh '{obj.mesh}'{_suggest(obj.mesh, m.BUILTIN_MESHES)}: "
                f"use one of {', '.join(m.BUILTIN_MESHES)} or a path to an .obj file")
    return diags


def validate_scene(data: Any, marks: Marks, path: Path | str, text: str = "") -> ParsedScene:
    path = Path(path)
    file = str(path)
    if not isinstance(data, dict):
        raise SceneError(Diagnostic(file, 1, 1, "", "a scene file must be a YAML mapping with 'ggl' and 'camera' keys"))
    try:
        scene = m.Scene.model_validate(data)
    except ValidationError as exc:
        diags = _pydantic_diagnostics(exc, data, marks, file)
        diags.sort(key=lambda d: (d.line, d.col))
        raise SceneError(diags) from None
    diags = _semantic_diagnostics(scene, marks, path)
    if diags:
        diags.sort(key=lambda d: (d.line, d.col))
        raise SceneError(diags)
    return ParsedScene(scene=scene, path=path, marks=marks, text=text)


def parse_scene_file(path: Path | str) -> ParsedScene:
    """Load and validate a scene file; raises :class:`SceneError` listing every problem."""
    data, marks, text = load_yaml_with_marks(path)
    return validate_scene(data, marks, path, text)
