"""OBJ materials: finding ``mtllib`` records and joining MTL files to a parsed mesh.

Owns :func:`scan_mtllibs` (the ``mtllib`` records of raw OBJ bytes, found without a full
parse, so the disk cache can check MTL dependencies cheaply) and :func:`attach_materials`
(load the MTL files, warn about missing ones and undefined materials, give every group a
material). MTL parsing and the ``mtllib`` file-name rules live in :mod:`..mtl`.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from ...errors import Warnings
from ..meshdata import MeshData, MtlMaterial
from .text import _decode

# ----------------------------------------------------------------------------- mtllib

def scan_mtllibs(data: bytes) -> list[tuple[int, str]]:
    """``(line, text after 'mtllib')`` for every ``mtllib`` record, found without a full parse.

    The text is kept raw (escaped spaces, several names) for :func:`mtl.resolve_mtllib`.
    """
    out: list[tuple[int, str]] = []
    pos = _find_mtllib(data, 0)
    line, counted = 1, 0
    while pos >= 0:
        ls = data.rfind(b"\n", 0, pos) + 1
        if not data[ls:pos].strip(b" \t") and data[pos + 6:pos + 7] in (b" ", b"\t"):
            le = data.find(b"\n", pos)
            le = len(data) if le < 0 else le
            line += data.count(b"\n", counted, ls)
            counted = ls
            rest = data[pos + 6:le]
            hash_ = rest.find(b" #")
            rest = (rest[:hash_] if hash_ >= 0 else rest).strip(b" \t\r")
            out.append((line, _decode(rest)))
        pos = _find_mtllib(data, pos + 6)
    return out


def _find_mtllib(data: bytes, start: int) -> int:
    # memchr for the rare 'm', then compare: ~8x faster than data.find(b"mtllib")
    pos = data.find(b"m", start)
    while pos >= 0 and not data.startswith(b"mtllib", pos):
        pos = data.find(b"m", pos + 1)
    return pos


def attach_materials(path: str | Path, mesh: MeshData, mtllibs: list[tuple[int, str]],
                     warnings: Warnings) -> MeshData:
    """Load the MTL files named by ``mtllibs`` and give ``mesh`` its material table.

    Missing MTL files and textures are warnings; a material used by ``usemtl`` but defined
    nowhere gets a default material (grey) and a warning, so every group's name resolves.
    """
    from ..mtl import load_mtl, resolve_mtllib
    p = Path(path)
    materials: dict[str, MtlMaterial] = {}
    missing_mtl = False
    deps: list[str] = []
    for line, rest in mtllibs:
        for name, found in resolve_mtllib(p.parent, rest):
            deps.append(str(found if found is not None else p.parent / name.replace("\\", "/")))
            if found is None:
                missing_mtl = True
                warnings.warn(p, f"material library '{name}' not found; "
                                 "using default materials", line)
                continue
            for mname, mat in load_mtl(found, warnings).items():
                materials.setdefault(mname, mat)
    undefined = [g.material for g in mesh.groups
                 if g.material is not None and g.material not in materials]
    if undefined and not missing_mtl:
        where = ("in " + ", ".join(sorted({r for _, r in mtllibs}))) if mtllibs \
            else "(the file names no mtllib)"
        names = ", ".join(f"'{n}'" for n in undefined)
        warnings.warn(p, f"material{'s' if len(undefined) > 1 else ''} {names} not defined "
                         f"{where}; using a default material")
    for name in undefined:
        materials[name] = MtlMaterial(name=name)
    return replace(mesh, materials=materials, dependencies=tuple(deps))
