"""The ggl_cli package's modules import each other without circles.

The import graph is read from the source with :mod:`ast`, so it covers every import
statement wherever it stands: module level, inside functions (lazy imports) and under
``if TYPE_CHECKING:``. A circle, even a lazy or type-only one, means two modules each
need the other; the fix is to move what both need into a module of its own.

Edges: ``import a.b.c`` and ``from a.b import c`` point at the module ``a.b.c`` when it is a
module of the package (else at ``a.b``, whose ``__init__`` defines the name). Importing a
submodule also runs its parent packages' ``__init__``, but those edges are not counted:
the ``__init__`` files here hold docstrings and re-exports only.
"""

from __future__ import annotations

import ast
from pathlib import Path

import ggl_cli

PACKAGE_DIR = Path(ggl_cli.__file__).resolve().parent
PACKAGE = "ggl_cli"


def module_names(root: Path = PACKAGE_DIR, package: str = PACKAGE) -> dict[str, Path]:
    """``{dotted module name: source file}`` for every ``.py`` file under ``root``."""
    out: dict[str, Path] = {}
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root).with_suffix("")
        parts = [package, *rel.parts]
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _resolve_from(module: str, is_package: bool, level: int, target: str | None) -> str:
    """The absolute module named by ``from <level dots><target> import ...`` in ``module``."""
    if level == 0:
        return target or ""
    base = module.split(".")
    if not is_package:
        base = base[:-1]                   # a module's siblings live in its package
    if level > 1:
        base = base[: len(base) - (level - 1)]
    return ".".join(base + ([target] if target else []))


def _known(name: str, modules: dict[str, Path]) -> str | None:
    """``name`` if it is a package module, else its longest prefix that is; None outside."""
    parts = name.split(".")
    while parts:
        candidate = ".".join(parts)
        if candidate in modules:
            return candidate
        parts.pop()
    return None


def import_graph(modules: dict[str, Path] | None = None) -> dict[str, set[str]]:
    """``{module: {package modules it imports}}``, every import statement counted."""
    modules = module_names() if modules is None else modules
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for mod, path in modules.items():
        is_package = path.name == "__init__.py"
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for node in ast.walk(tree):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = _resolve_from(mod, is_package, node.level, node.module)
                for alias in node.names:
                    sub = f"{base}.{alias.name}" if base else alias.name
                    targets.append(sub if sub in modules else base)
            for t in targets:
                known = _known(t, modules)
                if known is not None and known != mod:
                    graph[mod].add(known)
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The groups of modules that import each other, directly or not (the strongly
    connected components with more than one module, found with Tarjan's algorithm), each
    sorted, the list sorted: stable output."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[list[str]] = []

    def strongconnect(v: str) -> None:            # recursion depth: the package's size
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                strongconnect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                components.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            strongconnect(v)
    return sorted(components)


def shortest_cycle(graph: dict[str, set[str]], start: str) -> list[str] | None:
    """The shortest import path from ``start`` back to itself, ``[start, ..., start]``."""
    prev: dict[str, str] = {start: start}
    frontier = [start]
    while frontier:
        nxt = []
        for v in frontier:
            for w in sorted(graph.get(v, ())):
                if w == start:
                    path = [v]
                    while path[-1] != start:
                        path.append(prev[path[-1]])
                    return path[::-1] + [start]
                if w not in prev:
                    prev[w] = v
                    nxt.append(w)
        frontier = nxt
    return None


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle per circle (see :func:`circles`): the shortest one through the circle's
    first module, as a path ``[a, b, ..., a]``."""
    return [shortest_cycle(graph, comp[0]) for comp in circles(graph)]  # type: ignore[misc]


def _describe(graph: dict[str, set[str]]) -> str:
    """Each circle: its modules, and every shortest cycle through each of them (deduplicated)."""
    lines = []
    for comp in circles(graph):
        lines.append(f"modules importing each other: {', '.join(comp)}")
        seen: set[tuple[str, ...]] = set()
        for m in comp:
            cyc = shortest_cycle(graph, m)
            if cyc is None:
                continue
            key = tuple(sorted(cyc[:-1]))
            if key not in seen:
                seen.add(key)
                lines.append("    " + " -> ".join(cyc))
    return "\n".join(lines)


def test_the_package_has_no_import_cycles():
    graph = import_graph()
    assert not circles(graph), ("import cycles in ggl_cli (lazy and TYPE_CHECKING imports "
                                "count):\n" + _describe(graph))


def test_the_cli_commands_only_share_common():
    """entry (the executable) falls back to main; main imports the commands; the commands
    import common; common imports no cli module."""
    graph = import_graph()
    cli = {m for m in graph if m.startswith("ggl_cli.cli.")}
    assert "ggl_cli.cli.common" in cli
    assert not {d for d in graph["ggl_cli.cli.common"] if d.startswith("ggl_cli.cli")}
    assert not {m for m in cli if "ggl_cli.cli.entry" in graph[m]}
    for m in cli - {"ggl_cli.cli.main", "ggl_cli.cli.entry"}:
        assert "ggl_cli.cli.main" not in graph[m], f"{m} imports ggl_cli.cli.main"


# -- the checker itself can fail ----------------------------------------------------------

def _package(tmp_path: Path, files: dict[str, str]) -> dict[str, Path]:
    root = tmp_path / "pkg"
    for rel, text in files.items():
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    return module_names(root, "pkg")


def test_a_lazy_or_type_checking_cycle_is_found(tmp_path):
    mods = _package(tmp_path, {
        "__init__.py": "",
        "a.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from .b import B\n",
        "b.py": "def f():\n    from pkg.sub import c\n",
        "sub/__init__.py": "",
        "sub/c.py": "import pkg.a\n",
        "d.py": "from . import a\nimport os\n",
    })
    graph = import_graph(mods)
    assert graph["pkg.a"] == {"pkg.b"} and graph["pkg.b"] == {"pkg.sub.c"}
    assert graph["pkg.sub.c"] == {"pkg.a"} and graph["pkg.d"] == {"pkg.a"}
    assert find_cycles(graph) == [["pkg.a", "pkg.b", "pkg.sub.c", "pkg.a"]]
    assert circles(graph) == [["pkg.a", "pkg.b", "pkg.sub.c"]]
    assert "pkg.a -> pkg.b -> pkg.sub.c -> pkg.a" in _describe(graph)


def test_relative_imports_resolve_from_packages_and_modules(tmp_path):
    mods = _package(tmp_path, {
        "__init__.py": "",
        "x/__init__.py": "from .y import Y\nfrom .. import top\n",
        "x/y.py": "from ..top import T\nfrom . import z\nY = 1\n",
        "x/z.py": "",
        "top.py": "from pkg.x import Y\nT = 1\n",
    })
    graph = import_graph(mods)
    assert graph["pkg.x"] == {"pkg.x.y", "pkg.top"}
    assert graph["pkg.x.y"] == {"pkg.top", "pkg.x.z"}
    assert graph["pkg.top"] == {"pkg.x"}
    assert find_cycles(graph) == [["pkg.top", "pkg.x", "pkg.top"]]
