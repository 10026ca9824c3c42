"""What a mesh file format is to the loaders: :class:`MeshFormat`, the steps of loading one.

Its own module so both sides of the disk cache can name it without importing each other:
:mod:`.registry` defines the formats and picks one by extension, :mod:`.diskcache` runs a
format's steps around its cache.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..errors import Warnings
from .meshdata import MeshData


@dataclass(frozen=True)
class MeshFormat:
    """How to load one mesh file format, split so the disk cache can sit in the middle.

    ``parse`` turns bytes into geometry plus JSON-able "links" (for OBJ: the mtllib
    records); ``finish`` attaches what is not cached (materials); ``dependencies`` lists the
    other files whose content or existence changes the result (for OBJ: its MTL files).
    """

    name: str
    extensions: tuple[str, ...]
    read: Callable[[Path], bytes]
    parse: Callable[[Path, bytes, Warnings], tuple[MeshData, list]]
    finish: Callable[[Path, MeshData, list, Warnings], MeshData]
    dependencies: Callable[[Path, bytes], list[Path]]
    parser_version: Callable[[], int]
