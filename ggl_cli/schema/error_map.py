"""Pydantic errors -> located diagnostics: each error's ``loc`` is read together with the
model types (:func:`error_path`) and mapped to ``file:line:col: dotted.path: message``.

At every union pydantic adds one element naming the member that failed (a discriminated
union's tag, a smart union's label such as ``'tuple[float, float, float]'`` or a class
name): it is dropped from the reported path and picks the member whose fields an unknown key
is matched against. How unions are reported comes from metadata on the models: a smart union
field with a :class:`~.models.UnionHint`, or whose value has the shape of none of its
members, gets one message at the field; a discriminated union's unknown or missing tag is
named with its :class:`~.models.Tagged` noun and the expected tags. Misspelt keys and enum
values get a did-you-mean.
"""

from __future__ import annotations

import difflib
import re
import types
import typing
from collections import abc
from dataclasses import dataclass
from typing import Any

import annotated_types
from pydantic import BaseModel, Discriminator, Tag, ValidationError
from pydantic.fields import FieldInfo
from pydantic_core import ErrorDetails

from ..errors import Diagnostic
from ..io.yamlmarks import Loc, Marks, dotted_path
from . import models as m


def suggest(word: str, options: typing.Iterable[str]) -> str:
    opts = [str(o) for o in options]
    close = difflib.get_close_matches(str(word), opts, n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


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


# -- the model types -------------------------------------------------------------------------

def _strip(tp: Any, meta: tuple = ()) -> tuple[Any, tuple]:
    """``tp`` without Annotated (its metadata added to ``meta``) and without Optional."""
    while True:
        if typing.get_origin(tp) is typing.Annotated:
            tp, *extra = typing.get_args(tp)
            meta += tuple(extra)
        elif len(_union_members(tp)) == 1:
            tp = _union_members(tp)[0]
        else:
            return tp, meta


def _union_members(tp: Any) -> tuple:
    """The members of a union type, ``None`` left out (pydantic validates it apart); () for others."""
    if typing.get_origin(tp) not in (typing.Union, types.UnionType):
        return ()
    return tuple(t for t in typing.get_args(tp) if t is not type(None))


def _is_model(tp: Any) -> bool:
    return isinstance(tp, type) and issubclass(tp, BaseModel)


def _marker(meta: tuple, kind: type) -> Any:
    return next((x for x in meta if isinstance(x, kind)), None)


def _field(model: type[BaseModel], key: Any) -> FieldInfo | None:
    """The field ``key`` names (pydantic's loc has the alias where there is one)."""
    return next((f for name, f in model.model_fields.items() if key in (name, f.alias)), None)


def _field_type(f: FieldInfo) -> tuple[Any, tuple]:
    return _strip(f.annotation, (*f.metadata, f))


def _shape(tp: Any) -> str:
    """The YAML value a type takes: 'mapping', 'sequence', 'scalar', or 'mixed' for a union of several."""
    tp, _ = _strip(tp)
    members = _union_members(tp)
    if members:
        shapes = {_shape(t) for t in members}
        return shapes.pop() if len(shapes) == 1 else "mixed"
    origin = typing.get_origin(tp) or tp
    if _is_model(tp) or (isinstance(origin, type) and issubclass(origin, abc.Mapping)):
        return "mapping"
    if isinstance(origin, type) and issubclass(origin, (abc.Sequence, abc.Set)) \
            and not issubclass(origin, (str, bytes)):
        return "sequence"
    return "scalar"


def _value_shape(value: Any) -> str:
    return "mapping" if isinstance(value, dict) else "sequence" if isinstance(value, list) else "scalar"


def _child(tp: Any, part: Any) -> tuple[Any, tuple]:
    """The type of the value at key or index ``part`` in a value of type ``tp`` (None: unknown)."""
    if _is_model(tp):
        f = _field(tp, part)
        return _field_type(f) if f is not None else (None, ())
    args = typing.get_args(tp)
    item = None
    if typing.get_origin(tp) is tuple and args and args[-1] is not Ellipsis:
        if isinstance(part, int) and 0 <= part < len(args):
            item = args[part]
    elif _shape(tp) == "sequence" and args:
        item = args[0]
    elif _shape(tp) == "mapping" and len(args) == 2:
        item = args[1]
    return _strip(item) if item is not None else (None, ())


def _dict_key_type(tp: Any) -> Any:
    args = typing.get_args(tp)
    return args[0] if not _is_model(tp) and _shape(tp) == "mapping" and len(args) == 2 else None


def _discriminator(meta: tuple) -> Any:
    """What a union's metadata discriminates on (a field name or a callable); None for a smart union."""
    for x in meta:
        d: Any = x.discriminator if isinstance(x, FieldInfo) else x
        if isinstance(d, Discriminator):
            return d.discriminator
        if isinstance(x, FieldInfo) and d is not None:
            return d
    return None


def _tags(member: Any, key: Any) -> tuple:
    """The tags that select ``member`` of a union discriminated on field ``key``, in order."""
    tp, meta = _strip(member)
    tags = tuple(x.tag for x in meta if isinstance(x, Tag))
    if tags:
        return tags
    if _union_members(tp):                          # a nested discriminated union
        return tuple(t for inner in _union_members(tp) for t in _tags(inner, key))
    f = _field(tp, key) if _is_model(tp) and isinstance(key, str) else None
    literal = _field_type(f)[0] if f is not None else None
    return typing.get_args(literal) if typing.get_origin(literal) is typing.Literal else ()


def _plural(words: str) -> str | None:
    simple = re.fullmatch(r"an? ([\w -]+)", words)
    return simple.group(1) + "s" if simple else None


def _number_words(tp: Any, meta: tuple) -> str:
    constraints = [c for x in meta for c in (x.metadata if isinstance(x, FieldInfo) else [x])]
    if any(isinstance(c, annotated_types.Gt) and c.gt == 0 for c in constraints):
        return f"a positive {'integer' if tp is int else 'number'}"
    if any(isinstance(c, annotated_types.Ge) and c.ge == 0 for c in constraints):
        return f"a non-negative {'integer' if tp is int else 'number'}"
    return "an integer" if tp is int else "a number"


def _describe(tp: Any) -> str:
    """A type in words, for "should be one of: a number, a list of 3 numbers, a mapping (Track)"."""
    tp, meta = _strip(tp)
    args = typing.get_args(tp)
    if tp is None:
        return "a value"
    if _is_model(tp):
        return f"a mapping ({tp.__name__})"
    if _union_members(tp):
        return " or ".join(_describe(t) for t in _union_members(tp))
    if typing.get_origin(tp) is typing.Literal:
        return " or ".join(repr(a) for a in args)
    if tp is bool:
        return "true or false"
    if tp in (int, float):
        return _number_words(tp, meta)
    if tp is str:
        return "a string"
    if typing.get_origin(tp) is tuple and args and args[-1] is not Ellipsis:
        items = {_describe(a) for a in args}
        return f"a list of {len(args)} {(_plural(items.pop()) if len(items) == 1 else None) or 'items'}"
    shape = _shape(tp)
    if shape in ("sequence", "mapping"):
        return "a list" if shape == "sequence" else "a mapping"
    return getattr(tp, "__name__", str(tp))


# -- pydantic's error locations read against the types ----------------------------------------

_END = object()         # no loc element after this one
_DICT_KEY = "[key]"     # pydantic's loc element after a mapping key that is itself invalid


@dataclass(frozen=True)
class _Step:
    """A position in the data and the type that validates the value there."""

    loc: Loc
    tp: Any             # Annotated and Optional stripped; None where the models say nothing
    meta: tuple = ()    # that type's Annotated metadata (and its field's FieldInfo)


@dataclass(frozen=True)
class _Crossing:
    """A smart (not discriminated) union that an error went through."""

    step: _Step         # the union and where its value is
    member: Any         # the member the error came from; None when that cannot be told

    @property
    def hint(self) -> m.UnionHint | None:
        return _marker(self.step.meta, m.UnionHint)


@dataclass(frozen=True)
class ErrorPath:
    """A pydantic error ``loc`` read against the models: the data path, without union tags."""

    steps: tuple[_Step, ...]        # the root first, then one per key or index in the data
    unions: tuple[_Crossing, ...]   # the smart unions passed, outermost first

    @property
    def loc(self) -> Loc:
        return self.steps[-1].loc

    @property
    def end(self) -> _Step:
        return self.steps[-1]

    @property
    def parent_model(self) -> type[BaseModel] | None:
        """The model whose mapping holds the last key (where an unknown key was written)."""
        tp = self.steps[-2].tp if len(self.steps) > 1 else None
        return tp if _is_model(tp) else None


def _member(union: _Step, label: Any, after: Any) -> Any:
    """The member of ``union`` that the loc element ``label`` stands for (None: cannot tell).

    A discriminated union's label is a tag; a smart union's is a class name, or else the
    element ``after`` it says what the member holds (an index: a list, a key: a mapping)."""
    members = _union_members(union.tp)
    key = _discriminator(union.meta)
    if key is not None:
        return next((t for t in members if label in _tags(t, key)), None)
    named = [t for t in members if getattr(_strip(t)[0], "__name__", None) == label]
    if len(named) == 1:
        return named[0]
    if after is _END:
        return None
    shape = "sequence" if isinstance(after, int) else "mapping"
    holding = [t for t in members if _shape(t) == shape]
    return holding[0] if len(holding) == 1 else None


def error_path(loc: typing.Sequence[Any], root: type[BaseModel] = m.Scene) -> ErrorPath:
    """Walk pydantic's error ``loc`` down the types from ``root``, consuming one loc element at
    every union (the member's tag or label) and one per model field, list item or mapping value."""
    steps = [_Step((), *_strip(root))]
    unions: list[_Crossing] = []
    parts = list(loc)
    while parts:
        here = steps[-1]
        key_type = _dict_key_type(steps[-2].tp) if parts[0] == _DICT_KEY and len(steps) > 1 else None
        if key_type is not None:                    # the mapping key itself is invalid
            parts.pop(0)
            steps[-1] = _Step(here.loc, *_strip(key_type))
        elif _union_members(here.tp):
            member = _member(here, parts.pop(0), parts[0] if parts else _END)
            if _discriminator(here.meta) is None:
                unions.append(_Crossing(here, member))
            if member is None:                      # the error is about the union's value as a whole
                break
            steps[-1] = _Step(here.loc, *_strip(member))
        else:
            part = parts.pop(0)
            steps.append(_Step(here.loc + (part,), *_child(here.tp, part)))
    return ErrorPath(tuple(steps), tuple(unions))


# -- messages ----------------------------------------------------------------------------------

def _inside(union: _Crossing, data: Any) -> bool:
    """Whether the error comes from the one member of a hint-less union that the value's shape
    asks for (a mapping: the model or dict member; a list: the list or tuple; else the scalar)."""
    shape = _value_shape(_value_at(data, union.step.loc))
    fitting = [t for t in _union_members(union.step.tp) if _shape(t) == shape]
    return union.hint is None and len(fitting) == 1 and union.member is fitting[0]


def _folding_union(path: ErrorPath, data: Any) -> _Crossing | None:
    """The outermost union that reports this error as one message about its whole value."""
    return next((u for u in path.unions if not _inside(u, data)), None)


def _union_message(union: _Crossing, data: Any) -> str:
    hint = union.hint
    what = hint.text if hint else "one of: " + ", ".join(_describe(t) for t in _union_members(union.step.tp))
    return f"should be {what}{_got(_value_at(data, union.step.loc))}"


def _tag_message(err: ErrorDetails, path: ErrorPath) -> tuple[Loc, str, bool]:
    """A discriminated union's unknown or missing tag, named with the union's Tagged noun and
    (when it discriminates on a field, as ``type``) at that field."""
    ctx = err.get("ctx", {})
    union = path.end
    noun = getattr(_marker(union.meta, m.Tagged), "noun", "item")
    field = str(ctx.get("discriminator", "")).strip("'") if isinstance(_discriminator(union.meta), str) else None
    if err["type"] == "union_tag_invalid":
        tag = str(ctx.get("tag", ""))
        expected = [t.strip().strip("'") for t in str(ctx.get("expected_tags", "")).split(",")]
        what = f"{noun} {field}" if field else noun
        return (path.loc + ((field,) if field else ()),
                f"unknown {what} '{tag}': expected one of {', '.join(expected)}{suggest(tag, expected)}", False)
    expected = [str(t) for member in _union_members(union.tp) for t in _tags(member, _discriminator(union.meta))]
    article = "an" if noun[:1] in ("a", "e", "i", "o", "u") else "a"
    needs = f"a '{field}'" if field else "a tag"
    return path.loc, f"{article} {noun} needs {needs}: one of {', '.join(expected)}", False


def _error_message(err: ErrorDetails, path: ErrorPath, data: Any) -> tuple[Loc, str, bool]:
    """Where to report one pydantic error, its message, and whether at the key (not the value)."""
    loc, etype = path.loc, err["type"]
    msg = err["msg"].removeprefix("Value error, ")
    if etype in ("float_parsing", "int_parsing"):     # drop ", unable to parse string as ..."
        msg = msg.split(",")[0]
    if etype == "extra_forbidden":
        model = path.parent_model
        options = [f.alias or name for name, f in model.model_fields.items()] if model else []
        key = loc[-1] if loc else ""
        return loc, f"unknown key '{key}'{suggest(key, options)}", True
    if etype == "missing":
        parent = _value_at(data, loc[:-1])
        if loc and isinstance(loc[-1], int) and isinstance(parent, list):
            # a short [x, y, z]: report the list, not its missing element
            return loc[:-1], f"expected {_describe(path.steps[-2].tp)}, got {len(parent)}", False
        return loc, f"required key '{loc[-1]}' is missing" if loc else "required key is missing", False
    if etype in ("union_tag_invalid", "union_tag_not_found"):
        return _tag_message(err, path)
    value = err.get("input")
    if etype in ("literal_error", "enum"):
        expected = re.findall(r"'([^']*)'", str(err.get("ctx", {}).get("expected", "")))
        return loc, f"{msg}{_got(value)}{suggest(value, expected) if isinstance(value, str) else ''}", False
    return loc, f"{msg}{_got(value)}", False


def pydantic_diagnostics(exc: ValidationError, data: Any, marks: Marks, file: str,
                         root: type[BaseModel] = m.Scene) -> list[Diagnostic]:
    """One diagnostic per problem in ``exc``, raised validating ``data`` (read with ``marks``
    from ``file``) against ``root``. A union that an error cannot be placed inside (it has a
    UnionHint, or the error is not from the member the value's shape asks for) gets one
    message at its value instead, unless errors from that member already explain it."""
    errors = [(err, error_path(err["loc"], root)) for err in exc.errors(include_url=False)]
    explained = {u.step.loc for _, path in errors for u in path.unions if _inside(u, data)}
    diags: dict[tuple, Diagnostic] = {}

    def add(loc: Loc, msg: str, prefer_key: bool = False) -> None:
        line, col = marks.find(loc, prefer_key=prefer_key)
        diags.setdefault((line, col, dotted_path(loc), msg), Diagnostic(file, line, col, dotted_path(loc), msg))

    for err, path in errors:
        union = _folding_union(path, data)
        if union is None:
            add(*_error_message(err, path, data))
        elif union.hint is not None or union.step.loc not in explained:
            add(union.step.loc, _union_message(union, data))
    return list(diags.values())


