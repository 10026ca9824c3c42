"""glTF 2.0 / GLB reader: a ``.gltf`` or ``.glb`` file -> :class:`~.document.Document`.

Hostile-input safe: any bytes give a Document or an :class:`~ggl_cli.errors.AssetError`
(``FILE: accessors[3].count: what``, the first problem found), never another exception; no
recursion over node trees; nothing is allocated from a number the file gives before that
number is checked against the data it describes (and decoded sizes are budgeted).

The work is split by stage: :mod:`.reader` (the file, the GLB container, JSON values, URIs,
buffers, limits), :mod:`.accessors` (bufferViews and accessors -> numpy arrays),
:mod:`.compression` (Draco and meshopt, optional), :mod:`.build` (JSON -> Document, every
field and index checked). :mod:`.document` defines the output.
"""

from __future__ import annotations

from pathlib import Path

from ...errors import AssetError, Warnings
from .build import SUPPORTED_EXTENSIONS, Builder
from .document import Document
from .reader import Budget, Src, as_list, is_data_uri, read_document, read_json_only, resolve_uri

__all__ = ["GLTF_PARSER_VERSION", "SUPPORTED_EXTENSIONS", "Document", "gltf_dependencies", "load_gltf"]

#: Bump when the loader's output changes: the disk cache keys entries with it.
GLTF_PARSER_VERSION = 2


def load_gltf(path: str | Path, warnings: Warnings) -> Document:
    """Read, check and decode a ``.gltf`` / ``.glb`` file (told apart by its first bytes)."""
    p = Path(path)
    src = Src(path)
    budget = Budget(src)
    container = read_document(src, p, budget)
    return Builder(src, p, container, budget, warnings).build()


def gltf_dependencies(path: str | Path) -> list[Path]:
    """The external files (buffers, images) the glTF names, as absolute paths, in order.

    Cheap: only the JSON (a GLB's JSON chunk) is read, and the files are not checked.
    Entries that are not usable file references (``data:`` URIs, other schemes, values of
    the wrong type) are skipped; an unreadable or malformed container is an AssetError.
    """
    p = Path(path)
    src = Src(path)
    doc = read_json_only(src, p)
    base = p.absolute().parent
    out: list[Path] = []
    for key in ("buffers", "images"):
        items = doc.get(key)
        if not isinstance(items, list):
            continue
        for k, item in enumerate(as_list(src, items, key)):
            uri = item.get("uri") if isinstance(item, dict) else None
            if not isinstance(uri, str) or is_data_uri(uri):
                continue
            try:
                fp = resolve_uri(src, uri, base, f"{key}[{k}].uri")
            except AssetError:          # another scheme, bad percent-encoding: not a file reference
                continue
            if fp not in out:
                out.append(fp)
    return out
