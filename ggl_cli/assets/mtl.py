"""Wavefront MTL materials: ``.mtl`` files -> ``{name: MtlMaterial}``, and finding them.

Owns the ``mtllib`` file-name rules (several names on one line, ``\\ `` escaped spaces, names
with plain spaces when that file exists, ``.\\`` Windows separators) and the MTL keys the
renderer uses: ``Ka Kd Ks Ke Ns d Tr illum map_Kd map_d`` with texture options ``-s -o -clamp``
kept and the other options (``-bm -blendu -blendv -boost -mm -t -texres -imfchan -type
-colorspace``) parsed and skipped, and the PBR extension's ``Pr Pm map_Pr map_Pm norm map_Ke``
(``shading: pbr``: roughness, metallic, their maps, the tangent-space normal map, the emissive
map). Unknown keys (``Ni``, ``Tf``, ``map_bump``...) are ignored silently.

Missing things degrade visibly and warn (``Warnings.warn``, an error under strict): a missing
texture leaves ``texture=None`` so the material colour shows. A broken MTL (bad numbers, binary
data) is an :class:`AssetError` naming ``file:line``.

Opacity: ``d`` wins over ``Tr``; ``Tr`` alone gives ``1 - Tr``, except ``Tr 1`` with no ``d``,
which MeshLab and others write for *opaque* materials and is read as opaque.
"""

from __future__ import annotations

import math
import re
import stat as _stat
from dataclasses import replace
from pathlib import Path

from ..errors import AssetError, Warnings
from .meshdata import MtlMaterial
from .registry_names import IMAGE_EXTENSIONS

# texture option -> (min args, max args)
_TEX_OPTIONS = {
    "-blendu": (1, 1), "-blendv": (1, 1), "-boost": (1, 1), "-mm": (2, 2),
    "-o": (1, 3), "-s": (1, 3), "-t": (1, 3), "-texres": (1, 1), "-clamp": (1, 1),
    "-bm": (1, 1), "-imfchan": (1, 1), "-type": (1, 1), "-colorspace": (1, 1), "-cc": (1, 1),
}
_FLOAT_RE = re.compile(r"^[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|nan|inf|infinity)$",
                       re.IGNORECASE)
MAX_MTL_BYTES = 64 * 1024 * 1024


# ----------------------------------------------------------------------------- finding files

def _find(base: Path, name: str) -> Path | None:
    """``name`` relative to ``base``, trying ``\\`` as a separator and the bare file name."""
    cands = [name]
    if "\\" in name:
        cands.append(name.replace("\\", "/"))
    for c in cands:
        p = Path(c).expanduser()
        p = p if p.is_absolute() else base / p
        if p.is_file():
            return p
    bare = re.split(r"[\\/]", name)[-1]
    if bare and bare != name:
        p = base / bare
        if p.is_file():
            return p
    return None


def _split_escaped(rest: str) -> list[str]:
    r"""Split on whitespace not escaped by a backslash; ``\ `` becomes a space."""
    out, cur, i = [], [], 0
    while i < len(rest):
        ch = rest[i]
        if ch == "\\" and i + 1 < len(rest) and rest[i + 1] in " \t":
            cur.append(" ")
            i += 2
            continue
        if ch in " \t":
            if cur:
                out.append("".join(cur))
                cur = []
        else:
            cur.append(ch)
        i += 1
    if cur:
        out.append("".join(cur))
    return out


def resolve_mtllib(obj_dir: Path, rest: str) -> list[tuple[str, Path | None]]:
    """The files an ``mtllib`` line names: ``(name, path or None when missing)``.

    ``rest`` is the raw text after ``mtllib``. The whole text is tried as one file name first
    (``mtllib my file.mtl``); otherwise names are split on unescaped whitespace, joining
    neighbouring names again where that makes an existing file.
    """
    rest = rest.strip()
    if not rest:
        return []
    whole = _find(obj_dir, rest)
    if whole is not None:
        return [(rest, whole)]
    toks = _split_escaped(rest)
    out: list[tuple[str, Path | None]] = []
    i = 0
    while i < len(toks):
        for j in range(len(toks), i, -1):
            name = " ".join(toks[i:j])
            p = _find(obj_dir, name)
            if p is not None:
                out.append((name, p))
                i = j
                break
        else:
            out.append((toks[i], None))
            i += 1
    return out


def mtllib_dependencies(obj_dir: Path, rest: str) -> list[Path]:
    """Every path whose existence or content can change what ``resolve_mtllib`` returns."""
    paths = []
    for name, p in resolve_mtllib(obj_dir, rest):
        paths.append(p if p is not None else obj_dir / name.replace("\\", "/"))
    return paths


# ----------------------------------------------------------------------------- parsing

def load_mtl(path: str | Path, warnings: Warnings) -> dict[str, MtlMaterial]:
    """Parse one MTL file. Unreadable files warn and give no materials."""
    p = Path(path)
    try:
        st = p.stat()
        if _stat.S_ISDIR(st.st_mode):
            warnings.warn(p, "material library is a directory; using default materials")
            return {}
        if st.st_size > MAX_MTL_BYTES:
            raise AssetError.at(p, f"MTL file is {st.st_size} bytes: too large")
        raw = p.read_bytes()
    except FileNotFoundError:
        warnings.warn(p, "material library not found; using default materials")
        return {}
    except OSError as e:
        warnings.warn(p, f"cannot read material library ({e.strerror or e}); "
                         "using default materials")
        return {}
    return parse_mtl(p, raw, warnings)


def _decode(raw: bytes) -> str:
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


def parse_mtl(path: Path, raw: bytes, warnings: Warnings) -> dict[str, MtlMaterial]:
    """MTL bytes -> materials; texture paths are resolved against ``path``'s folder."""
    nul = raw.find(b"\0")
    if nul >= 0:
        raise AssetError.at(path, "binary data (NUL byte): not a text MTL file",
                            line=raw.count(b"\n", 0, nul) + 1)
    text = _decode(raw)
    m = re.search(r"[\x01-\x08\x0e-\x1f\x7f]", text)
    if m:
        raise AssetError.at(path, "binary data: not a text MTL file",
                            line=text.count("\n", 0, m.start()) + 1)
    base = path.parent
    mats: dict[str, MtlMaterial] = {}
    cur: dict | None = None
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")

    def finish():
        if cur is not None:
            mats[cur["name"]] = _make(cur)

    first_data = True
    for no, line in enumerate(lines, 1):
        s = line.strip()
        if " #" in s or "\t#" in s:
            s = re.split(r"\s#", s, maxsplit=1)[0].strip()
        if not s or s.startswith("#"):
            continue
        parts = s.split()
        key, args = parts[0], parts[1:]
        lkey = key.lower()
        if lkey == "newmtl":
            finish()
            name = " ".join(args)
            cur = {"name": name, "_line": no}
            first_data = False
            continue
        if first_data and not re.match(r"^[A-Za-z_][A-Za-z0-9_]*$", key):
            raise AssetError.at(path, f"not an MTL file: '{s[:40]}' is not an MTL record",
                                line=no)
        first_data = False
        if cur is None:
            continue            # keys before the first newmtl have nothing to apply to
        if lkey in ("ka", "kd", "ks", "ke"):
            col = _colour(path, no, key, args)
            if col is not None:
                cur[lkey] = col
        elif lkey == "ns":
            cur["ns"] = _number(path, no, key, args)
        elif lkey == "d":
            a = [x for x in args if x != "-halo"]
            cur["d"] = _number(path, no, key, a)
        elif lkey == "tr":
            cur["tr"] = _number(path, no, key, args)
        elif lkey == "illum":
            cur["illum"] = int(_number(path, no, key, args))
        elif lkey in ("pr", "pm"):
            v = _number(path, no, key, args)
            if not 0.0 <= v <= 1.0:
                raise AssetError.at(path, f"{key}: {v:g} is outside 0..1", line=no)
            cur[lkey] = v
        elif lkey in _TEXTURE_FIELDS:
            opts, name = _texture_args(path, no, key, args)
            if not name:
                raise AssetError.at(path, f"{key} names no texture file", line=no)
            found = _find(base, name)
            field = _TEXTURE_FIELDS[lkey]
            if found is None:
                warnings.warn(path, f"texture '{name}' ({key} of material '{cur['name']}') "
                                    "not found; using the material colour", no)
                cur[field] = None
            elif found.suffix.lower() not in IMAGE_EXTENSIONS:
                warnings.warn(path, f"texture '{name}' has an unsupported format "
                                    f"(supported: {' '.join(IMAGE_EXTENSIONS)}); "
                                    "using the material colour", no)
                cur[field] = None
            else:
                cur[field] = str(found.resolve())
            if lkey == "map_kd":
                cur["tex_opts"] = opts
        # anything else: PBR extensions, Ni, Tf, bump maps... ignored on purpose
    finish()
    return mats


#: MTL keys copied as they are into MtlMaterial fields (Pr, Pm: the PBR extension's roughness, metallic).
_MTL_FIELDS = {"ka": "ambient", "kd": "diffuse", "ks": "specular", "ke": "emissive", "ns": "shininess",
               "illum": "illum", "pr": "roughness", "pm": "metallic"}
#: Texture keys -> MtlMaterial fields (map_Pr, map_Pm, norm: the PBR extension's maps).
_TEXTURE_FIELDS = {"map_kd": "texture", "map_d": "alpha_texture", "map_pr": "roughness_texture",
                   "map_pm": "metallic_texture", "norm": "normal_texture", "map_ke": "emissive_texture"}


def _make(c: dict) -> MtlMaterial:
    if "d" in c:
        opacity = c["d"]
    elif "tr" in c:
        opacity = 1.0 if c["tr"] == 1.0 else 1.0 - c["tr"]
    else:
        opacity = 1.0
    opts = c.get("tex_opts", {})
    kw = dict(name=c["name"], opacity=min(max(opacity, 0.0), 1.0))
    kw.update({field: c[key] for key, field in _MTL_FIELDS.items() if key in c})
    m = MtlMaterial(**kw)
    return replace(m, texture=c.get("texture"), alpha_texture=c.get("alpha_texture"),
                   roughness_texture=c.get("roughness_texture"), metallic_texture=c.get("metallic_texture"),
                   normal_texture=c.get("normal_texture"), emissive_texture=c.get("emissive_texture"),
                   texture_scale=opts.get("s", m.texture_scale),
                   texture_offset=opts.get("o", m.texture_offset),
                   texture_clamp=opts.get("clamp", m.texture_clamp))


def _float(path: Path, no: int, key: str, tok: str) -> float:
    if not _FLOAT_RE.match(tok):
        raise AssetError.at(path, f"{key}: '{tok[:40]}' is not a number", line=no)
    v = float(tok)
    if not math.isfinite(v):
        raise AssetError.at(path, f"{key}: '{tok[:40]}' is not a finite number", line=no)
    return v


def _number(path: Path, no: int, key: str, args: list[str]) -> float:
    if len(args) != 1:
        raise AssetError.at(path, f"{key} expects 1 number, got {len(args)}", line=no)
    return _float(path, no, key, args[0])


def _colour(path: Path, no: int, key: str, args: list[str]):
    if args and args[0].lower() == "spectral":
        return None                                   # spectral curves: keep the default
    if args and args[0].lower() == "xyz":
        args = args[1:]
    if len(args) == 1:
        v = _float(path, no, key, args[0])
        return (v, v, v)
    if len(args) != 3:
        raise AssetError.at(path, f"{key} expects 3 numbers (r g b), got {len(args)}", line=no)
    return tuple(_float(path, no, key, a) for a in args)


def _texture_args(path: Path, no: int, key: str, args: list[str]) -> tuple[dict, str]:
    """Split ``map_*`` arguments into options and the file name (which may contain spaces)."""
    opts: dict = {}
    name_parts: list[str] = []
    i = 0
    while i < len(args):
        a = args[i]
        spec = _TEX_OPTIONS.get(a.lower())
        if spec is None:
            name_parts.append(a)
            i += 1
            continue
        lo, hi = spec
        vals = args[i + 1:i + 1 + hi]
        if lo == hi:
            if len(vals) < lo:
                raise AssetError.at(path, f"{key}: option {a} needs {lo} value(s)", line=no)
            took = vals[:lo]
        else:
            took = []
            for v in vals:
                if not _FLOAT_RE.match(v):
                    break
                took.append(v)
            if len(took) < lo:
                raise AssetError.at(path, f"{key}: option {a} needs a number", line=no)
        opt = a.lower()
        if opt in ("-s", "-o"):
            nums = [_float(path, no, f"{key} {a}", v) for v in took]
            default = 1.0 if opt == "-s" else 0.0
            opts[opt[1:]] = (nums[0], nums[1] if len(nums) > 1 else default)
        elif opt == "-clamp":
            opts["clamp"] = took[0].lower() == "on"
        elif opt in ("-bm", "-boost", "-mm", "-t"):
            for v in took:
                _float(path, no, f"{key} {a}", v)
        i += 1 + len(took)
    return opts, " ".join(name_parts)
