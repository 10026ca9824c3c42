"""Model files that are more than one mesh (glTF 2.0 and GLB): their keys in the asset library.

A glTF file is loaded once as a :class:`~ggl_cli.assets.gltf.document.Document` under its file
key (``file:<path>@<mtime>:<size>``, like any mesh file); the library hands out its parts
under keys derived from it, so they are cached, budgeted and replaced with the file:

- ``gltf:<path>#<mesh>/<primitive>[~w<weights>]@<version>``: one primitive as a MeshData
  (with ``~w``: its morph targets weighted in);
- ``gltfimg:<path>#<image>@<version>``: an image stored inside the file (a bufferView or a
  ``data:`` URI), decoded like an image file.

The part before ``@`` differs per part, so the library's "older version of the same file"
rule applies to each part on its own.
"""

from __future__ import annotations

from pathlib import Path

GLTF_EXTENSIONS = (".gltf", ".glb")
#: bump when ``gltf/primitives.py`` makes different MeshData of the same primitive (disk cache key)
PRIMITIVE_VERSION = 3
GLTF_MESH_PREFIX = "gltf:"
GLTF_IMAGE_PREFIX = "gltfimg:"


def is_gltf(path: str | Path) -> bool:
    return Path(str(path)).suffix.lower() in GLTF_EXTENSIONS


def _split(file_key: str) -> tuple[str, str]:
    body = file_key[len("file:"):] if file_key.startswith("file:") else file_key
    path, version = body.rsplit("@", 1)
    return path, version


def primitive_key(file_key: str, mesh: int, primitive: int, weights=None) -> str:
    path, version = _split(file_key)
    w = "" if weights is None else "~w" + ",".join(f"{float(x):.6g}" for x in weights)
    return f"{GLTF_MESH_PREFIX}{path}#{mesh}/{primitive}{w}@{version}"


def parse_primitive_key(key: str) -> tuple[str, int, int, tuple[float, ...] | None]:
    """(file key, mesh, primitive, morph weights or None) of a :func:`primitive_key`."""
    body, version = key[len(GLTF_MESH_PREFIX):].rsplit("@", 1)
    path, part = body.rsplit("#", 1)
    weights = None
    if "~w" in part:
        part, w = part.split("~w", 1)
        weights = tuple(float(x) for x in w.split(",")) if w else ()
    mesh, prim = part.split("/")
    return f"file:{path}@{version}", int(mesh), int(prim), weights


def image_key(file_key: str, image: int) -> str:
    path, version = _split(file_key)
    return f"{GLTF_IMAGE_PREFIX}{path}#{image}@{version}"


def parse_image_key(key: str) -> tuple[str, int]:
    body, version = key[len(GLTF_IMAGE_PREFIX):].rsplit("@", 1)
    path, index = body.rsplit("#", 1)
    return f"file:{path}@{version}", int(index)


def document_bytes(doc) -> int:
    """Memory held by a loaded Document's arrays (for the library's budget)."""
    total = 0
    for mesh in doc.meshes:
        for prim in mesh.primitives:
            for name in ("positions", "normals", "tangents", "uv0", "uv1", "colors", "joints", "weights",
                         "indices"):
                arr = getattr(prim, name)
                if arr is not None:
                    total += int(arr.nbytes)
            for t in prim.targets:
                total += sum(int(a.nbytes) for a in t.values())
    total += sum(len(img.data) for img in doc.images if img.data is not None)
    return total
