"""YAML loading that keeps where every value came from, and refuses hostile input.

:func:`load_yaml_with_marks` returns plain Python data plus a :class:`Marks` table giving the
1-based (line, column) of every value and of every mapping key by path (a tuple of keys and
list indices), so an error can point at the value, or at the key itself (an unknown key).

The data is built straight from libyaml's event stream (no node graph), in one pass, with
budgets that a scene from someone else cannot get past (:class:`YamlLimits`):

* the file size, checked with ``fstat`` before a byte is read (a 1 GB file is refused at once;
  the file is opened non-blocking and must be a regular file, so a FIFO or a device is
  refused too, never read);
* the nodes the data holds, *counting every node an alias re-expands into*: ``*a`` where
  ``&a`` holds 1,000 nodes counts 1,000. This is what stops "billion laughs" alias bombs;
* how deep collections nest (aliases included), how deep aliases nest inside anchors, and
  how long one scalar is.

An alias does not copy its anchor: every ``*a`` is the same Python object (as with
``yaml.safe_load``), so a bomb costs no memory before it is refused, and an anchor used
100,000 times by honest scenes costs nothing extra. Code that reads scene data must not
mutate it. An alias inside its own anchor (recursive data) is an error. Marks under an
alias point into the anchor's text; the aliased value itself is marked at the ``*a``.

Merge keys (``<<: *base``, ``<<: [*a, *b]``) work as in YAML 1.1: the mapping's own keys win
over merged ones, the first merged mapping wins over later ones. Duplicate keys are errors.
"""

from __future__ import annotations

import gc
import os
import stat as _stat
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from yaml import (  # the event classes (yaml.events)
    AliasEvent,
    DocumentEndEvent,
    DocumentStartEvent,
    MappingEndEvent,
    MappingStartEvent,
    ScalarEvent,
    SequenceEndEvent,
    SequenceStartEvent,
    StreamEndEvent,
    StreamStartEvent,
)

from ..errors import Diagnostic, OptionError, SceneError
from .paths import special_kind

Loc = tuple[Any, ...]

# ----------------------------------------------------------------------------- limits

MiB = 1024 * 1024


@dataclass(frozen=True)
class YamlLimits:
    """What one scene file may cost. The defaults are far above any real scene (a scene with
    100,000 objects is about 13 MB and 2 million nodes) and far below what hurts; each can be
    raised with the environment variable named in :data:`LIMIT_ENV`."""

    max_bytes: int = 64 * MiB           # file size (GGL_YAML_MAX_BYTES)
    max_nodes: int = 5_000_000          # nodes after alias expansion (GGL_YAML_MAX_NODES)
    max_depth: int = 64                 # nesting of collections (GGL_YAML_MAX_DEPTH)
    max_alias_depth: int = 32           # aliases inside anchors inside ... (GGL_YAML_MAX_ALIAS_DEPTH)
    max_scalar: int = 1 * MiB           # characters in one scalar (GGL_YAML_MAX_SCALAR)

    @classmethod
    def from_env(cls, environ: Mapping[str, str] | None = None) -> YamlLimits:
        """The defaults, with any ``GGL_YAML_MAX_*`` variable set in ``environ`` (default
        ``os.environ``) applied. A value that is not a whole number >= 1 is an OptionError."""
        env = os.environ if environ is None else environ
        values: dict[str, int] = {}
        for name, var in LIMIT_ENV.items():
            raw = env.get(var)
            if raw is None or not raw.strip():
                continue
            try:
                n = int(raw.strip())
            except ValueError:
                n = 0
            if n < 1:
                raise OptionError(f"{var} must be a whole number of at least 1 (got {raw.strip()[:40]!r})")
            values[name] = n
        return cls(**values) if values else DEFAULT_LIMITS


LIMIT_ENV = {
    "max_bytes": "GGL_YAML_MAX_BYTES",
    "max_nodes": "GGL_YAML_MAX_NODES",
    "max_depth": "GGL_YAML_MAX_DEPTH",
    "max_alias_depth": "GGL_YAML_MAX_ALIAS_DEPTH",
    "max_scalar": "GGL_YAML_MAX_SCALAR",
}
DEFAULT_LIMITS = YamlLimits()


def _n(x: int) -> str:
    return f"{x:,}"


def _size(n: int) -> str:
    return f"{n / MiB:.0f} MiB" if n >= MiB and n % MiB == 0 else f"{_n(n)} bytes"


# ----------------------------------------------------------------------------- marks

_COL_BITS = 40
_COL_MASK = (1 << _COL_BITS) - 1


def _unpack(pos: int) -> tuple[int, int]:
    return pos >> _COL_BITS, pos & _COL_MASK


class _Coll:
    """Marks of one collection: its own position, its children's marks (a list for a
    sequence, a dict for a mapping) and, for a mapping, where each key is written."""

    __slots__ = ("keys", "kids", "pos")

    def __init__(self, pos: int, kids: list[Any] | dict[Any, Any], keys: dict[Any, int] | None):
        self.pos = pos
        self.kids = kids
        self.keys = keys


class _Alias:
    """Marks of an aliased collection: the ``*a`` itself, and the anchor's marks below it."""

    __slots__ = ("pos", "target")

    def __init__(self, pos: int, target: _Coll):
        self.pos = pos
        self.target = target


def _pos_of(m: Any) -> int:
    return m if type(m) is int else m.pos


class Marks:
    """Positions of values and of mapping keys by path: :meth:`find`.

    Built by the loader as a tree that follows the data (an alias shares its anchor's
    marks, so marks cost no more than the text). ``Marks(values=..., keys=...)`` with flat
    ``{path: (line, col)}`` dicts also works, and :attr:`values` / :attr:`keys` give that flat
    form of any Marks (expanded on first use, for tests and tools)."""

    def __init__(self, values: dict[Loc, tuple[int, int]] | None = None,
                 keys: dict[Loc, tuple[int, int]] | None = None, *, _root: Any = None):
        self._root = _root
        self._values = values
        self._keys = keys
        if _root is None and values is None:
            self._values = {}
        if _root is None and keys is None:
            self._keys = {}

    # -- lookups -------------------------------------------------------------------------
    def find(self, loc: Loc, prefer_key: bool = False) -> tuple[int, int]:
        """Position of ``loc`` or of its nearest known ancestor; (0, 0) when none. With
        ``prefer_key``, a mapping entry is found at its key rather than its value."""
        loc = tuple(loc)
        if self._root is None:
            return self._find_flat(loc, prefer_key)
        node = self._root
        best = _pos_of(node)
        best_key: int | None = None
        for part in loc:
            if type(node) is _Alias:
                node = node.target
            if type(node) is not _Coll:
                break
            if node.keys is not None:
                try:
                    if part not in node.kids:
                        break
                except TypeError:                      # an unhashable path part
                    break
                child = node.kids[part]
                key_pos: int | None = node.keys[part]
            else:
                if isinstance(part, bool) or not isinstance(part, int) or not 0 <= part < len(node.kids):
                    break
                child = node.kids[part]
                key_pos = None
            node = child
            best, best_key = _pos_of(child), key_pos
        return _unpack(best_key if prefer_key and best_key is not None else best)

    def _find_flat(self, loc: Loc, prefer_key: bool) -> tuple[int, int]:
        values, keys = self._values or {}, self._keys or {}
        while True:
            if prefer_key and loc in keys:
                return keys[loc]
            if loc in values:
                return values[loc]
            if loc in keys:
                return keys[loc]
            if not loc:
                return (0, 0)
            loc = loc[:-1]

    # -- the flat form ---------------------------------------------------------------------
    @property
    def values(self) -> dict[Loc, tuple[int, int]]:
        if self._values is None:
            self._flatten()
        assert self._values is not None
        return self._values

    @property
    def keys(self) -> dict[Loc, tuple[int, int]]:
        if self._keys is None:
            self._flatten()
        assert self._keys is not None
        return self._keys

    def _flatten(self) -> None:
        values: dict[Loc, tuple[int, int]] = {}
        keys: dict[Loc, tuple[int, int]] = {}
        todo: list[tuple[Loc, Any]] = [((), self._root)]
        while todo:
            loc, m = todo.pop()
            values[loc] = _unpack(_pos_of(m))
            if type(m) is _Alias:
                m = m.target
            if type(m) is not _Coll:
                continue
            if m.keys is not None:
                for k, kid in m.kids.items():           # type: ignore[union-attr]
                    keys[loc + (k,)] = _unpack(m.keys[k])
                    todo.append((loc + (k,), kid))
            else:
                todo.extend((loc + (i,), kid) for i, kid in enumerate(m.kids))
        self._values, self._keys = values, keys


def _dotted(loc: Loc) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


dotted_path = _dotted


# ----------------------------------------------------------------------------- reading

def read_scene_bytes(path: str | Path, limits: YamlLimits | None = None) -> bytes:
    """The bytes of a scene file, refusing (SceneError) anything that is not a regular file
    (a FIFO would block, a device never ends) and files over ``limits.max_bytes``, before
    reading. The file is opened non-blocking and checked with ``fstat`` on the open file."""
    limits = limits or YamlLimits.from_env()
    file = str(path)
    try:
        fd = os.open(file, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0))
    except IsADirectoryError:
        raise SceneError(Diagnostic(file, message="is a directory, expected a scene file")) from None
    except FileNotFoundError:
        raise SceneError(Diagnostic(file, message="scene file not found")) from None
    except OSError as exc:
        raise SceneError(Diagnostic(file, message=f"cannot read scene file: {exc.strerror or exc}")) from None
    except ValueError:                                   # an embedded NUL byte
        raise SceneError(Diagnostic(file, message="cannot read scene file: the path contains a NUL byte")) from None
    with os.fdopen(fd, "rb") as f:
        try:
            st = os.fstat(f.fileno())
            if _stat.S_ISDIR(st.st_mode):
                raise SceneError(Diagnostic(file, message="is a directory, expected a scene file"))
            if not _stat.S_ISREG(st.st_mode):
                raise SceneError(Diagnostic(file, message=f"is {special_kind(st.st_mode)}, not a regular file; "
                                                          "scene files must be regular files"))
            if st.st_size > limits.max_bytes:
                raise SceneError(_too_big(file, st.st_size, limits))
            raw = f.read(limits.max_bytes + 1)
        except OSError as exc:
            raise SceneError(Diagnostic(file, message=f"cannot read scene file: {exc.strerror or exc}")) from None
    if len(raw) > limits.max_bytes:                     # it grew after the fstat
        raise SceneError(_too_big(file, len(raw), limits, more=True))
    return raw


def _too_big(file: str, size: int, limits: YamlLimits, more: bool = False) -> Diagnostic:
    return Diagnostic(file, 1, 0, "", f"scene file is {'over ' if more else ''}{_n(size)} bytes; the limit is "
                                      f"{_size(limits.max_bytes)} (raise it with {LIMIT_ENV['max_bytes']})")


def load_yaml_with_marks(path: str | Path, limits: YamlLimits | None = None) -> tuple[Any, Marks, str]:
    """Read ``path`` and return ``(data, marks, text)``. Raises :class:`SceneError` on any problem,
    including every budget of ``limits`` (default: :meth:`YamlLimits.from_env`)."""
    limits = limits or YamlLimits.from_env()
    file = str(path)
    raw = read_scene_bytes(path, limits)
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):           # UTF-16: libyaml would take it, ggl does not
        raise SceneError(Diagnostic(file, 1, 0, "", "file is not UTF-8 text"))
    # libyaml reads the bytes itself (no str copy of the file while parsing); the text is
    # decoded afterwards, for the caller
    data, marks = _load(raw, file, limits)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise SceneError(Diagnostic(file, line, 0, "", "file is not UTF-8 text")) from None
    return data, marks, text


def load_yaml_best_effort(path: str | Path, limits: YamlLimits | None = None) -> Any:
    """The data of a scene file that may be broken or hostile, for tools that only look at it
    (the watcher's list of files to watch): ``None`` when it cannot be read or parsed within
    the same limits as :func:`load_yaml_with_marks`. Duplicate keys are allowed here (the
    last one wins, as in ``yaml.safe_load``). Never raises."""
    try:
        limits = limits or YamlLimits.from_env()
        raw = read_scene_bytes(path, limits)
        return _load(raw, str(path), limits, duplicates_ok=True)[0]
    except Exception:
        return None


_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)   # libyaml when available: ~10x faster


def load_yaml_text(text: str, file: str = "<string>", limits: YamlLimits | None = None) -> tuple[Any, Marks]:
    """Parse ``text`` as one YAML document: ``(data, marks)``; SceneError on any problem."""
    return _load(text, file, limits or YamlLimits.from_env())


def _load(text: str | bytes, file: str, limits: YamlLimits, duplicates_ok: bool = False) -> tuple[Any, Marks]:
    if len(text) > limits.max_bytes:
        raise SceneError(_too_big(file, len(text), limits))
    loader = _Loader(text)
    try:
        with _no_gc():
            data, root = _Builder(file, loader, limits, duplicates_ok).build()
        return data, Marks(_root=root)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (0, 0)
        problem = exc.problem or exc.context or "invalid YAML"
        if exc.context and exc.problem:
            problem = f"{exc.context}: {exc.problem}" if "while" not in exc.context else exc.problem
        if "exceeded maximum nesting depth" in problem:     # libyaml's own stop, before ggl's limit
            raise SceneError(Diagnostic(file, line, col, "", f"collections nest too deep: the YAML parser stops at "
                                        f"1,000 levels (ggl's limit is {_n(limits.max_depth)}, "
                                        f"{LIMIT_ENV['max_depth']})")) from None
        raise SceneError(Diagnostic(file, line, col, "", f"YAML syntax error: {problem}")) from None
    except yaml.reader.ReaderError as exc:
        raise SceneError(_reader_error(file, text, exc)) from None
    except yaml.YAMLError as exc:
        raise SceneError(Diagnostic(file, message=f"YAML error: {exc}")) from None
    finally:
        loader.dispose()


def _reader_error(file: str, text: str | bytes, exc: Any) -> Diagnostic:
    """A libyaml reader error (bad UTF-8, a control character) at its line and column."""
    pos = max(0, int(exc.position or 0))             # a byte offset (libyaml reads UTF-8 bytes)
    raw = text.encode("utf-8", "surrogatepass") if isinstance(text, str) else text
    head = raw[:pos]
    line = head.count(b"\n") + 1
    col = len(head[head.rfind(b"\n") + 1:].decode("utf-8", "replace")) + 1
    if "utf-8" in str(exc.reason).lower():
        return Diagnostic(file, line, 0, "", "file is not UTF-8 text")
    char = exc.character
    what = f"#x{char:04x}" if isinstance(char, int) else repr(char)
    return Diagnostic(file, line, col, "", f"YAML syntax error: unacceptable character {what}: {exc.reason}")


@contextmanager
def _no_gc() -> Iterator[None]:
    """Building millions of containers triggers the cyclic GC over and over (it dominated the
    load time of large scenes); the loader makes no cycles, so pause it while building."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


# ----------------------------------------------------------------------------- building

_YAML_TAG = "tag:yaml.org,2002:"
_STR = "tag:yaml.org,2002:str"
_MERGE_TAG = "tag:yaml.org,2002:merge"
_VALUE_TAG = "tag:yaml.org,2002:value"
_MISS = object()
# tags a collection may carry; it is built as a plain list or dict either way (as before)
_COLLECTION_TAGS = frozenset({"!", *(_YAML_TAG + t for t in ("seq", "map", "set", "omap", "pairs"))})


class _MergeKey:
    """The ``<<`` key."""

    __slots__ = ()

    def __repr__(self) -> str:
        return "'<<'"


_MERGE = _MergeKey()


class _Anchor:
    __slots__ = ("adepth", "height", "mark", "size", "value")

    def __init__(self, value: Any, mark: Any, size: int, height: int, adepth: int):
        self.value = value
        self.mark = mark            # packed position (scalar) or _Coll
        self.size = size            # nodes it expands to
        self.height = height        # collection levels it adds (0 for a scalar)
        self.adepth = adepth        # aliases nested inside it


class _Frame:
    """One open collection while its events arrive."""

    __slots__ = ("adepth", "anchor", "data", "has_key", "height", "key", "key_pos", "keys", "kids",
                 "merges", "pos", "start")

    def __init__(self, data: list[Any] | dict[Any, Any], pos: int, anchor: str | None, start: int):
        self.data = data
        self.kids: list[Any] | dict[Any, Any] = [] if type(data) is list else {}
        self.keys: dict[Any, int] | None = None if type(data) is list else {}
        self.pos = pos
        self.anchor = anchor
        self.start = start          # nodes counted before this collection
        self.height = 0             # deepest child's levels
        self.adepth = 0             # deepest alias nesting inside
        self.has_key = False        # mapping: a key is waiting for its value
        self.key: Any = None
        self.key_pos = 0
        self.merges: list[tuple[dict[Any, Any], _Coll]] | None = None


class _Builder:
    def __init__(self, file: str, loader: Any, limits: YamlLimits, duplicates_ok: bool = False):
        self.file = file
        self.loader = loader
        self.limits = limits
        self.duplicates_ok = duplicates_ok
        self.stack: list[_Frame] = []
        self.fast = {
            "tag:yaml.org,2002:null": loader.construct_yaml_null,
            "tag:yaml.org,2002:bool": loader.construct_yaml_bool,
            "tag:yaml.org,2002:int": loader.construct_yaml_int,
            "tag:yaml.org,2002:float": loader.construct_yaml_float,
        }

    # -- errors ----------------------------------------------------------------------------
    def _path(self, extra: Loc = ()) -> str:
        loc: list[Any] = []
        for f in self.stack:
            if f.keys is None:
                loc.append(len(f.data))
            elif f.has_key:
                loc.append("<<" if f.key is _MERGE else f.key)
        loc.extend(extra)
        if len(loc) > 12:                                   # a path 64 levels deep says nothing more
            return _dotted(tuple(loc[:5])) + "..." + _dotted(tuple(loc[-5:])).lstrip(".")
        return _dotted(tuple(loc))

    def _error(self, mark: Any, message: str, path: str | None = None) -> SceneError:
        return SceneError(Diagnostic(self.file, mark.line + 1, mark.column + 1,
                                     self._path() if path is None else path, message))

    def _too_many(self, mark: Any) -> SceneError:
        n = self.limits.max_nodes
        return self._error(mark, f"the YAML expands to more than {_n(n)} nodes (aliases count every node they "
                                 f"repeat; an alias bomb?); the limit is {_n(n)} (raise it with "
                                 f"{LIMIT_ENV['max_nodes']})")

    def _too_deep(self, mark: Any, alias: bool = False) -> SceneError:
        n = self.limits.max_depth
        via = " through aliases" if alias else ""
        return self._error(mark, f"collections nest more than {n} levels deep{via}; the limit is {n} (raise it with "
                                 f"{LIMIT_ENV['max_depth']})")

    # -- scalars ---------------------------------------------------------------------------
    def _scalar(self, ev: Any) -> Any:
        tag = ev.tag
        value = ev.value
        if tag is None or tag == "!":
            tag = self.loader.resolve(yaml.ScalarNode, value, ev.implicit)
        if tag == _STR:
            return value
        if tag == _MERGE_TAG:
            return _MERGE
        if tag == _VALUE_TAG:
            return value                         # '=' (only meaningful as a key)
        node = yaml.ScalarNode(tag, value, ev.start_mark, ev.end_mark, ev.style)
        fn = self.fast.get(tag)
        try:
            if fn is not None:
                return fn(node)
            return self.loader.construct_object(node, deep=True)
        except (ValueError, TypeError, OverflowError, ArithmeticError) as exc:
            short = "!!" + tag[len(_YAML_TAG):] if tag.startswith(_YAML_TAG) else tag
            raise self._error(ev.start_mark, f"cannot read {value[:40]!r} as {short}: {exc}") from None

    # -- the event loop --------------------------------------------------------------------
    def build(self) -> tuple[Any, Any]:
        lim = self.limits
        max_nodes, max_depth = lim.max_nodes, lim.max_depth
        max_adepth, max_scalar = lim.max_alias_depth, lim.max_scalar
        get_event = self.loader.get_event
        stack = self.stack
        anchors: dict[str, _Anchor] = {}
        open_anchors: set[str] = set()
        plain: dict[str, Any] = {}                # plain scalar text -> value
        total = 0

        ev = get_event()
        if type(ev) is StreamStartEvent:
            ev = get_event()
        if type(ev) is StreamEndEvent:
            raise SceneError(Diagnostic(self.file, 1, 1, "", "scene file is empty"))
        doc_start = ev.start_mark
        if type(ev) is not DocumentStartEvent:
            raise self._error(ev.start_mark, "YAML syntax error: expected a document", "")

        while True:
            ev = get_event()
            t = type(ev)
            height = adepth = 0
            if t is ScalarEvent:
                total += 1
                if total > max_nodes:
                    raise self._too_many(ev.start_mark)
                text = ev.value
                if len(text) > max_scalar:
                    raise self._error(ev.start_mark, f"a single value of {_n(len(text))} characters; the limit is "
                                                     f"{_n(max_scalar)} (raise it with {LIMIT_ENV['max_scalar']})")
                if ev.tag is None:
                    if ev.implicit[0]:
                        value = plain.get(text, _MISS)
                        if value is _MISS:
                            value = self._scalar(ev)
                            if len(plain) < 200_000:
                                plain[text] = value
                    else:
                        value = text                 # quoted, untagged: a string
                else:
                    value = self._scalar(ev)
                if value is _MERGE and not (stack and stack[-1].keys is not None and not stack[-1].has_key):
                    raise yaml.constructor.ConstructorError(None, None, "could not determine a constructor for the "
                                                            f"tag {_MERGE_TAG!r}", ev.start_mark)
                sm = ev.start_mark
                mark: Any = ((sm.line + 1) << _COL_BITS) | (sm.column + 1)
                if ev.anchor is not None:
                    self._new_anchor(ev, anchors, open_anchors)
                    anchors[ev.anchor] = _Anchor(value, mark, 1, 0, 0)
                if stack:                                     # the common case, inline
                    p = stack[-1]
                    if p.keys is None:
                        p.data.append(value)                  # type: ignore[union-attr]
                        p.kids.append(mark)                   # type: ignore[union-attr]
                        continue
                    if p.has_key:
                        key = p.key
                        if key is not _MERGE:
                            p.has_key = False
                            p.data[key] = value
                            p.kids[key] = mark
                            p.keys[key] = p.key_pos
                            continue
                    elif value is not _MERGE and type(value) is str and value not in p.data:
                        p.key = value
                        p.key_pos = mark
                        p.has_key = True
                        continue
            elif t is AliasEvent:
                name = ev.anchor
                a = anchors.get(name)
                if a is None:
                    if name in open_anchors:
                        raise self._error(ev.start_mark, f"alias '*{name}' is inside its own anchor '&{name}': "
                                                         "recursive data is not allowed")
                    raise yaml.composer.ComposerError(None, None, f"found undefined alias {name!r}", ev.start_mark)
                total += a.size
                if total > max_nodes:
                    raise self._too_many(ev.start_mark)
                if len(stack) + a.height > max_depth:
                    raise self._too_deep(ev.start_mark, alias=True)
                adepth = a.adepth + 1
                if adepth > max_adepth:
                    raise self._error(ev.start_mark, f"aliases nest more than {max_adepth} deep (an alias of an anchor "
                                                     f"that holds an alias ...); the limit is {max_adepth} (raise it "
                                                     f"with {LIMIT_ENV['max_alias_depth']})")
                value = a.value
                height = a.height
                sm = ev.start_mark
                pos = ((sm.line + 1) << _COL_BITS) | (sm.column + 1)
                mark = pos if type(a.mark) is int else _Alias(pos, a.mark)
            elif t is SequenceStartEvent or t is MappingStartEvent:
                if stack and stack[-1].keys is not None and not stack[-1].has_key:
                    raise self._error(ev.start_mark, "mapping keys must be plain values", "")
                total += 1
                if total > max_nodes:
                    raise self._too_many(ev.start_mark)
                if len(stack) >= max_depth:
                    raise self._too_deep(ev.start_mark)
                if ev.tag is not None and ev.tag not in _COLLECTION_TAGS:
                    raise yaml.constructor.ConstructorError(None, None, "could not determine a constructor for the "
                                                            f"tag {ev.tag!r}", ev.start_mark)
                if ev.anchor is not None:
                    self._new_anchor(ev, anchors, open_anchors)
                    open_anchors.add(ev.anchor)
                sm = ev.start_mark
                stack.append(_Frame([] if t is SequenceStartEvent else {},
                                    ((sm.line + 1) << _COL_BITS) | (sm.column + 1), ev.anchor, total - 1))
                continue
            elif t is SequenceEndEvent or t is MappingEndEvent:
                f = stack.pop()
                if f.merges is not None:
                    self._apply_merges(f)
                value = f.data
                mark = _Coll(f.pos, f.kids, f.keys)
                height = f.height + 1
                adepth = f.adepth
                if f.anchor is not None:
                    open_anchors.discard(f.anchor)
                    anchors[f.anchor] = _Anchor(value, mark, total - f.start, height, adepth)
            else:
                raise self._error(ev.start_mark, f"YAML syntax error: unexpected {t.__name__}", "")

            # -- hand the finished node to its parent ---------------------------------------
            if not stack:
                root_value, root_mark = value, mark
                break
            p = stack[-1]
            if height > p.height:
                p.height = height
            if adepth > p.adepth:
                p.adepth = adepth
            if p.keys is None:
                p.data.append(value)                          # type: ignore[union-attr]
                p.kids.append(mark)                           # type: ignore[union-attr]
            elif not p.has_key:
                self._key(p, value, mark, ev)
            else:
                p.has_key = False
                key = p.key
                if key is _MERGE:
                    self._merge_source(p, value, mark, ev)
                else:
                    p.data[key] = value
                    p.kids[key] = mark
                    p.keys[key] = p.key_pos

        ev = get_event()
        if type(ev) is DocumentEndEvent:
            ev = get_event()
        if type(ev) is not StreamEndEvent:
            raise yaml.composer.ComposerError("expected a single document in the stream", doc_start,
                                              "but found another document", ev.start_mark)
        return root_value, root_mark

    def _new_anchor(self, ev: Any, anchors: dict[str, _Anchor], open_anchors: set[str]) -> None:
        name = ev.anchor
        if name in anchors or name in open_anchors:
            raise yaml.composer.ComposerError(None, None, f"found duplicate anchor {name!r}", ev.start_mark)

    def _key(self, p: _Frame, value: Any, mark: Any, ev: Any) -> None:
        if type(mark) is _Alias or isinstance(value, (list, dict)):
            raise self._error(ev.start_mark, "mapping keys must be plain values", "")
        try:
            dup = value in p.data or (value is _MERGE and p.merges is not None)
        except TypeError:
            raise self._error(ev.start_mark, "mapping keys must be plain values", "") from None
        if dup and not self.duplicates_ok:
            name = "<<" if value is _MERGE else value
            raise self._error(ev.start_mark, f"duplicate key '{name}'", self._path((name,)))
        p.key = value
        p.key_pos = _pos_of(mark)
        p.has_key = True

    def _merge_source(self, p: _Frame, value: Any, mark: Any, ev: Any) -> None:
        target = mark.target if type(mark) is _Alias else mark
        sources: list[tuple[dict[Any, Any], _Coll]] = []
        if isinstance(value, dict) and type(target) is _Coll:
            sources.append((value, target))
        elif isinstance(value, list) and type(target) is _Coll:
            for item, m in zip(value, target.kids, strict=True):
                m = m.target if type(m) is _Alias else m
                if not isinstance(item, dict) or type(m) is not _Coll:
                    raise self._error(ev.start_mark, "while constructing a mapping: expected a mapping for "
                                                     "merging ('<<'), but found something else")
                sources.append((item, m))
        else:
            raise self._error(ev.start_mark, "while constructing a mapping: expected a mapping or list of mappings "
                                             "for merging ('<<'), but found something else")
        if p.merges is None:
            p.merges = []
        p.merges.extend(sources)

    @staticmethod
    def _apply_merges(f: _Frame) -> None:
        data: dict[Any, Any] = {}
        kids: dict[Any, Any] = {}
        keys: dict[Any, int] = {}
        for src, m in f.merges or ():
            assert m.keys is not None
            for k, v in src.items():
                if k not in data:
                    data[k] = v
                    kids[k] = m.kids[k]
                    keys[k] = m.keys[k]
        own_kids, own_keys = f.kids, f.keys
        assert isinstance(own_kids, dict) and own_keys is not None
        for k, v in f.data.items():                         # type: ignore[union-attr]
            data[k] = v
            kids[k] = own_kids[k]
            keys[k] = own_keys[k]
        f.data, f.kids, f.keys = data, kids, keys
