"""The "Scene keys" page, generated from ``schemas/scene.schema.json``.

``scene_keys_markdown(schema)`` is a pure function (tests call it); the MkDocs hook below adds
its output to the site as ``scene-keys.md``, so the page never goes stale and is never
written by hand.

The page has a section per top-level key (``## camera``) and, below it, a section for every
nested mapping reached through a ``$ref`` (``### camera.rig (type: orbit)``). Each section is a
table of its keys, written as full paths: ``camera.position``, ``objects[].mesh`` (``[]``: an item
of a list), ``materials.<name>.diffuse`` (``<name>``: any key of a mapping). A mapping that was
already described under another path (``cameras.<name>`` has the keys of ``camera``) links there.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

PAGE = "scene-keys.md"
SCHEMA = Path("schemas") / "scene.schema.json"

Node = dict[str, Any]


def scene_keys_markdown(schema: Node) -> str:
    """The reference page (Markdown) of every key of the scene schema ``schema``."""
    return _Writer(schema).page()


class _Writer:
    def __init__(self, schema: Node) -> None:
        self.schema = schema
        self.defs: dict[str, Node] = schema.get("$defs", {})
        self.seen: dict[str, str] = {}          # $def name -> the title of the section that describes it
        self.anchor_of: dict[str, str] = {}     # the same, from a first pass: rows link forward too
        self.out: list[str] = []

    # -- the page ----------------------------------------------------------------------------

    def page(self) -> str:
        self._render()
        self.anchor_of, self.seen = dict(self.seen), {}
        return self._render()

    def _render(self) -> str:
        self.out = [
            "# Scene keys",
            "",
            "Every key a scene file may hold, generated from `schemas/scene.schema.json` (what",
            "`ggl schema` prints). A key is written as its full path: `camera.position`, `objects[].mesh`",
            "(`[]`: each item of a list), `materials.<name>.diffuse` (`<name>`: any name you choose).",
            "A key without a default is required where its section is used. The guides explain what the",
            "keys mean: start at [Scene files](scene-files.md).",
            "",
            "Top-level keys:",
            "",
        ]
        props: Node = self.schema.get("properties", {})
        required = set(self.schema.get("required", []))
        self._table("", props, required)
        for key, node in props.items():
            self.out += ["", f"## {key}", ""]
            desc = _description(node)
            if desc:
                self.out += [_escape_text(desc), ""]
            self.out += [f"`{key}`: {self._type(node)}" + (" (required)" if key in required else ""), ""]
            self._children(key, node, level=2, top=True)
        return "\n".join(self.out).rstrip() + "\n"

    # -- sections ----------------------------------------------------------------------------

    def _children(self, path: str, node: Node, level: int, top: bool = False) -> None:
        """Sections for the mappings that ``node`` (the value at ``path``) holds."""
        for sub_path, ref, label in self._nested(path, node):
            name = ref.rsplit("/", 1)[-1]
            title = sub_path + (f" ({label})" if label else "")
            if name in self.seen:
                if not top:
                    continue                            # the row's type already links there
                self.out += [f"Same keys as [{_title_md(self.seen[name])}](#{_slug(self.seen[name])}).", ""]
                continue
            target = self.defs.get(name, {})
            self.seen[name] = title
            inner = level
            if not (top and sub_path == path and not label):
                inner = min(level + 1, 6)
                self.out += ["", "#" * inner + " " + _title_md(title), ""]
                desc = _description(target)
                if desc:
                    self.out += [_escape_text(desc), ""]
            self._table(sub_path, target.get("properties", {}), set(target.get("required", [])))
            for key, child in target.get("properties", {}).items():
                self._children(f"{sub_path}.{key}", child, inner)

    def _nested(self, path: str, node: Node) -> list[tuple[str, str, str]]:
        """(path, $ref, variant label) of each object type ``node`` may hold, through lists and maps."""
        found: list[tuple[str, str, str]] = []
        if "$ref" in node:
            found.append((path, node["$ref"], ""))
        variants = node.get("oneOf") or node.get("anyOf") or []
        disc = node.get("discriminator", {})
        if disc:
            by_ref = {ref: value for value, ref in disc.get("mapping", {}).items()}
            for v in variants:
                if "$ref" in v:
                    found.append((path, v["$ref"], f"{disc['propertyName']}: {by_ref.get(v['$ref'], '?')}"))
        else:
            refs = [v for v in variants if "$ref" in v]
            for v in variants:
                if "$ref" in v:
                    label = v["$ref"].rsplit("/", 1)[-1] if len(refs) > 1 else ""
                    found.append((path, v["$ref"], label))
                elif v.get("type") != "null":
                    found += self._nested(path, v)
        if node.get("type") == "array" and isinstance(node.get("items"), dict):
            found += self._nested(path + "[]", node["items"])
        if node.get("type") == "object" and isinstance(node.get("additionalProperties"), dict):
            found += self._nested(path + ".<name>", node["additionalProperties"])
        return found

    def _table(self, prefix: str, props: Node, required: set[str]) -> None:
        if not props:
            self.out += ["(no keys)", ""]
            return
        self.out += ["| key | type | default | description |", "|---|---|---|---|"]
        for key, node in props.items():
            full = f"{prefix}.{key}" if prefix else key
            if "default" in node:
                default = f"`{_json(node['default'])}`"
            else:
                default = "required" if key in required else ""
            self.out.append(f"| `{full}` | {self._type(node)} | {_cell(default)} | "
                            f"{_cell(_escape_text(_description(node)))} |")
        self.out.append("")

    # -- types -------------------------------------------------------------------------------

    def _type(self, node: Node) -> str:
        return _cell(self._type_text(node))

    def _type_text(self, node: Node) -> str:
        if "$ref" in node:
            name = node["$ref"].rsplit("/", 1)[-1]
            target = self.anchor_of.get(name)
            return f"[{name}](#{_slug(target)})" if target else name
        if "const" in node:
            return f"`{_json(node['const'])}`"
        if "enum" in node:
            return "one of " + ", ".join(f"`{_json(v)}`" for v in node["enum"])
        variants = node.get("oneOf") or node.get("anyOf")
        if variants:
            parts = [self._type_text(v) for v in variants if v.get("type") != "null"]
            text = " \\| ".join(parts) if parts else "null"
            if any(v.get("type") == "null" for v in variants):
                text += " (or null)"
            return text
        kind = node.get("type")
        if kind == "array":
            if "prefixItems" in node:
                inner = ", ".join(self._type_text(v) for v in node["prefixItems"])
                return f"[{inner}]"
            items = node.get("items")
            text = f"list of {self._type_text(items)}" if isinstance(items, dict) and items else "list"
            return text + _bounds(node, "minItems", "maxItems", "items")
        if kind == "object":
            extra = node.get("additionalProperties")
            if isinstance(extra, dict) and extra:
                return f"mapping of name to {self._type_text(extra)}"
            return "mapping"
        if kind in ("number", "integer"):
            return str(kind) + _number_bounds(node)
        if isinstance(kind, str):
            return kind + _bounds(node, "minLength", "maxLength", "characters")
        return "any"


def _number_bounds(node: Node) -> str:
    marks = []
    for key, sign in (("minimum", ">="), ("exclusiveMinimum", ">"), ("maximum", "<="), ("exclusiveMaximum", "<")):
        if key in node:
            marks.append(f"{sign} {_json(node[key])}")
    return f" ({', '.join(marks)})" if marks else ""


def _bounds(node: Node, lo: str, hi: str, what: str) -> str:
    if node.get(lo) == 1 and hi not in node:
        return f" (at least 1 {what[:-1]})"
    if lo in node and hi in node:
        return f" ({node[lo]} to {node[hi]} {what})"
    if lo in node:
        return f" (at least {node[lo]} {what})"
    if hi in node:
        return f" (at most {node[hi]} {what})"
    return ""


def _description(node: Node) -> str:
    return str(node.get("description", "")).strip()


def _json(value: Any) -> str:
    """Compact JSON, with whole floats as integers: ``[0.0, 1.0]`` -> ``[0, 1]``."""
    def tidy(v: Any) -> Any:
        if isinstance(v, float) and v.is_integer():
            return int(v)
        if isinstance(v, list):
            return [tidy(x) for x in v]
        if isinstance(v, dict):
            return {k: tidy(x) for k, x in v.items()}
        return v
    return json.dumps(tidy(value), ensure_ascii=False, separators=(", ", ": "))


def _cell(text: str) -> str:
    """Table-cell safe: no newlines, and a pipe that is not already escaped gets escaped."""
    return re.sub(r"(?<!\\)\|", r"\\|", text.replace("\n", " "))


def _escape_text(text: str) -> str:
    """Markdown-safe prose: characters Markdown would act on are escaped outside code spans."""
    def plain(p: str) -> str:
        return re.sub(r"([\\*_\[\]{}])", r"\\\1", p).replace("<", "&lt;")

    text = re.sub(r"``(.+?)``", r"`\1`", text)          # reST-style literals (docstrings) as code spans
    parts = re.split(r"(`[^`]+`)", text)
    return "".join(p if p.startswith("`") else plain(p) for p in parts)


def _title_md(title: str) -> str:
    """``objects[].mesh (type: x)`` as a heading: the path in a code span, the label after it."""
    path, _, label = title.partition(" (")
    return f"`{path}`" + (f" ({label}" if label else "")


def _slug(title: str | None) -> str:
    """The anchor Python-Markdown's toc extension gives a heading ``title``."""
    text = re.sub(r"[^\w\s-]", "", (title or "").lower())
    return re.sub(r"[-\s]+", "-", text).strip("-")


# -- the MkDocs hook ---------------------------------------------------------------------------

def _root(config: Any) -> Path:
    return Path(config.config_file_path).resolve().parent


def on_files(files: Any, config: Any) -> Any:
    """Adds the generated ``scene-keys.md`` to the site's files."""
    from mkdocs.structure.files import File, InclusionLevel

    schema = json.loads((_root(config) / SCHEMA).read_text(encoding="utf-8"))
    files.append(File.generated(config, PAGE, content=scene_keys_markdown(schema),
                                inclusion=InclusionLevel.INCLUDED))
    return files


def on_serve(server: Any, config: Any, builder: Any) -> Any:
    """``mkdocs serve`` rebuilds when the schema changes."""
    server.watch(str(_root(config) / SCHEMA))
    return server
