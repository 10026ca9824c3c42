"""glTF reading: the file, the GLB container, JSON values, URIs and buffers.

Owns everything that touches bytes before accessors are decoded:

* :func:`read_document` reads a ``.gltf`` or ``.glb`` (told apart by the ``glTF`` magic, not
  the extension), checks the GLB header (version 2, ``length`` equal to the file size), its
  chunks (inside the file, 4-byte aligned, JSON first, an optional BIN) and the JSON itself
  (UTF-8, a BOM tolerated, no ``NaN``, an object, ``asset.version`` ``"2.x"``).
* :class:`Src` is the file being read and its error factory: every error is an
  :class:`~ggl_cli.errors.AssetError` naming the file and the JSON path of the offending
  field (``accessors[3].count``). The typed getters (:func:`int_field`, :func:`num_field`,
  :func:`index_field`, ...) are the only way the other modules read JSON values, so a value
  of the wrong type is always an error at its path, never a ``TypeError``.
* URIs: ``data:`` URIs (base64 or percent-encoded, length-limited before decoding) and
  relative references (percent-decoded, resolved against the glTF's folder; other schemes
  such as ``http:`` are refused). A file must be a regular file (``os.stat`` first: devices,
  FIFOs and folders are refused before they are opened).
* :class:`Buffers` loads every buffer (external file, ``data:`` URI or the GLB BIN chunk),
  each at least ``byteLength`` long, and :class:`Budget` caps the bytes read
  (:data:`MAX_TOTAL_BYTES`, checked before reading) and the bytes decoded from them
  (so a small file cannot make the loader allocate gigabytes).

The limits are module attributes read at call time, so tests can monkeypatch them small.
"""

from __future__ import annotations

import binascii
import json
import math
import os
import re
import stat as _stat
import struct
import urllib.parse
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ...errors import AssetError, Diagnostic
from ..files import os_problem, shown

#: the main file (.gltf or .glb) is refused above this size
MAX_FILE_BYTES = 4 * 1024 ** 3
#: a ``data:`` URI string longer than this is refused before it is decoded
MAX_DATA_URI_CHARS = 1024 ** 3
#: all bytes read for one asset (main file, buffers, data URIs), checked before each read
MAX_TOTAL_BYTES = 8 * 1024 ** 3
#: decoded arrays may total at most DECODE_BASE_BYTES + DECODE_FACTOR * (bytes read)
DECODE_BASE_BYTES = 256 * 1024 ** 2
DECODE_FACTOR = 64

GLB_MAGIC = b"glTF"
CHUNK_JSON = 0x4E4F534A
CHUNK_BIN = 0x004E4942

BUFFER_MIME_TYPES = frozenset({"application/octet-stream", "application/gltf-buffer", ""})

_SCHEME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9+.\-]*:")
_VERSION_RE = re.compile(r"^2\.[0-9]+$")

_MISSING: Any = object()


# ----------------------------------------------------------------------------- errors

class Src:
    """The file being read (as the user named it) and the error factory for it."""

    def __init__(self, file: str | Path):
        self.file = str(file)

    def error(self, path: str, message: str) -> AssetError:
        return AssetError(Diagnostic(file=shown(self.file), path=printable(path[:300]), message=printable(message)))


def printable(s: str) -> str:
    """``s`` with what UTF-8 cannot encode (lone surrogates from JSON ``\\ud800`` escapes) escaped."""
    return s.encode("utf-8", "backslashreplace").decode("utf-8")


def join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def describe(v: Any) -> str:
    """A JSON value's kind, for messages."""
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "a boolean"
    if isinstance(v, (int, float)):
        return "a number"
    if isinstance(v, str):
        return "a string"
    if isinstance(v, list):
        return "an array"
    if isinstance(v, dict):
        return "an object"
    return type(v).__name__        # pragma: no cover - json.loads makes nothing else


# ----------------------------------------------------------------------------- typed JSON getters

def as_obj(src: Src, v: Any, path: str) -> dict[str, Any]:
    if not isinstance(v, dict):
        raise src.error(path, f"expected an object, got {describe(v)}")
    return v


def as_list(src: Src, v: Any, path: str) -> list[Any]:
    if not isinstance(v, list):
        raise src.error(path, f"expected an array, got {describe(v)}")
    return v


def as_int(src: Src, v: Any, path: str, lo: int | None = None, hi: int | None = None) -> int:
    """An integer (an integral float such as ``3.0`` is accepted), within [lo, hi]."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise src.error(path, f"expected an integer, got {describe(v)}")
    if isinstance(v, float):
        if not math.isfinite(v) or v != int(v):
            raise src.error(path, f"expected an integer, got {v!r}")
        v = int(v)
    if lo is not None and v < lo:
        raise src.error(path, f"{v} is below the minimum {lo}")
    if hi is not None and v > hi:
        raise src.error(path, f"{v} is above the maximum {hi}")
    return v


def as_num(src: Src, v: Any, path: str) -> float:
    """A finite number."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise src.error(path, f"expected a number, got {describe(v)}")
    try:
        f = float(v)
    except OverflowError:
        raise src.error(path, "number out of range") from None
    if not math.isfinite(f):
        raise src.error(path, f"expected a finite number, got {v!r}")
    return f


def as_str(src: Src, v: Any, path: str) -> str:
    if not isinstance(v, str):
        raise src.error(path, f"expected a string, got {describe(v)}")
    return v


def obj_field(src: Src, d: dict[str, Any], key: str, path: str, required: bool = False) -> dict[str, Any] | None:
    v = d.get(key, _MISSING)
    if v is _MISSING:
        if required:
            raise src.error(path, f"{key} is required")
        return None
    return as_obj(src, v, join(path, key))


def list_field(src: Src, d: dict[str, Any], key: str, path: str, required: bool = False) -> list[Any]:
    v = d.get(key, _MISSING)
    if v is _MISSING:
        if required:
            raise src.error(path, f"{key} is required")
        return []
    return as_list(src, v, join(path, key))


def int_field(src: Src, d: dict[str, Any], key: str, path: str, default: Any = _MISSING,
              lo: int | None = None, hi: int | None = None) -> Any:
    v = d.get(key, _MISSING)
    if v is _MISSING:
        if default is _MISSING:
            raise src.error(path, f"{key} is required")
        return default
    return as_int(src, v, join(path, key), lo, hi)


def num_field(src: Src, d: dict[str, Any], key: str, path: str, default: Any = _MISSING,
              lo: float | None = None, hi: float | None = None, above: float | None = None) -> Any:
    """A finite number in [lo, hi] (and > ``above``), or ``default`` when absent."""
    v = d.get(key, _MISSING)
    if v is _MISSING:
        if default is _MISSING:
            raise src.error(path, f"{key} is required")
        return default
    p = join(path, key)
    f = as_num(src, v, p)
    if lo is not None and f < lo:
        raise src.error(p, f"{f:g} is below the minimum {lo:g}")
    if hi is not None and f > hi:
        raise src.error(p, f"{f:g} is above the maximum {hi:g}")
    if above is not None and not f > above:
        raise src.error(p, f"{f:g} must be greater than {above:g}")
    return f


def bool_field(src: Src, d: dict[str, Any], key: str, path: str, default: bool) -> bool:
    v = d.get(key, _MISSING)
    if v is _MISSING:
        return default
    if not isinstance(v, bool):
        raise src.error(join(path, key), f"expected a boolean, got {describe(v)}")
    return v


def str_field(src: Src, d: dict[str, Any], key: str, path: str, default: Any = _MISSING) -> Any:
    v = d.get(key, _MISSING)
    if v is _MISSING:
        if default is _MISSING:
            raise src.error(path, f"{key} is required")
        return default
    return as_str(src, v, join(path, key))


def enum_field(src: Src, d: dict[str, Any], key: str, path: str, allowed: tuple[Any, ...], default: Any) -> Any:
    """A value that must be one of ``allowed`` (strings or integers)."""
    v = d.get(key, _MISSING)
    if v is _MISSING:
        return default
    p = join(path, key)
    if isinstance(allowed[0], str):
        v = as_str(src, v, p)
    else:
        v = as_int(src, v, p)
    if v not in allowed:
        shown_v = v if len(str(v)) < 60 else str(v)[:60] + "..."
        raise src.error(p, f"unknown value {shown_v!r}; expected one of {', '.join(map(str, allowed))}")
    return v


def index_field(src: Src, d: dict[str, Any], key: str, path: str, n: int, what: str,
                required: bool = False) -> int | None:
    """An index into an array of ``n`` ``what`` (``"accessors"``), or None when absent."""
    v = d.get(key, _MISSING)
    if v is _MISSING:
        if required:
            raise src.error(path, f"{key} is required")
        return None
    return as_index(src, v, join(path, key), n, what)


def as_index(src: Src, v: Any, path: str, n: int, what: str) -> int:
    i = as_int(src, v, path)
    if not 0 <= i < n:
        raise src.error(path, f"index {i} is out of range: the file has {n} {what}")
    return i


def nums(src: Src, v: Any, path: str, n: int) -> tuple[float, ...]:
    """An array of exactly ``n`` finite numbers."""
    lst = as_list(src, v, path)
    if len(lst) != n:
        raise src.error(path, f"expected {n} numbers, got {len(lst)}")
    return tuple(as_num(src, x, f"{path}[{k}]") for k, x in enumerate(lst))


def nums_field(src: Src, d: dict[str, Any], key: str, path: str, n: int, default: Any) -> Any:
    v = d.get(key, _MISSING)
    if v is _MISSING:
        return default
    return nums(src, v, join(path, key), n)


# ----------------------------------------------------------------------------- budget

class Budget:
    """Bytes read and bytes decoded for one asset; each charge is checked before the work."""

    def __init__(self, src: Src):
        self.src = src
        self.read = 0
        self.decoded = 0

    def charge_read(self, n: int, path: str) -> None:
        limit = MAX_TOTAL_BYTES
        if self.read + n > limit:
            raise self.src.error(path, f"reading {n:,} more bytes would exceed the limit of "
                                       f"{limit:,} bytes read for one glTF asset")
        self.read += n

    def decode_limit(self) -> int:
        return DECODE_BASE_BYTES + DECODE_FACTOR * self.read

    def charge_decoded(self, n: int, path: str) -> None:
        limit = self.decode_limit()
        if self.decoded + n > limit:
            raise self.src.error(path, f"decoding {n:,} more bytes would exceed the limit of {limit:,} "
                                       f"decoded bytes for this asset (a count in the file is implausible)")
        self.decoded += n


# ----------------------------------------------------------------------------- files

def stat_regular(src: Src, p: Path, path: str, what: str) -> os.stat_result:
    """``os.stat`` of a file the glTF names, refusing anything but an existing regular file."""
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise src.error(path, f"{what} file not found: {shown(p)}") from None
    except NotADirectoryError:
        raise src.error(path, f"{what} file not found: {shown(p)} (a folder on the way is a file)") from None
    except OSError as e:
        raise src.error(path, f"cannot read {what} file {shown(p)}: {os_problem(e)}") from None
    except ValueError as e:                      # a NUL byte, an unencodable surrogate
        raise src.error(path, f"invalid {what} path: {e}") from None
    if _stat.S_ISDIR(st.st_mode):
        raise src.error(path, f"{what} path is a directory, not a file: {shown(p)}")
    if not _stat.S_ISREG(st.st_mode):
        kind = ("a FIFO (named pipe)" if _stat.S_ISFIFO(st.st_mode) else
                "a device" if _stat.S_ISCHR(st.st_mode) or _stat.S_ISBLK(st.st_mode) else
                "a socket" if _stat.S_ISSOCK(st.st_mode) else "not a regular file")
        raise src.error(path, f"{what} path is {kind}, not a regular file; it is not read: {shown(p)}")
    return st


def read_prefix(src: Src, p: Path, n: int, path: str, what: str) -> bytes:
    """The first ``n`` bytes of a regular file (already stat'ed to be at least that long)."""
    try:
        with open(p, "rb") as f:
            data = f.read(n)
    except OSError as e:
        raise src.error(path, f"cannot read {what} file {shown(p)}: {os_problem(e)}") from None
    if len(data) < n:
        raise src.error(path, f"{what} file {shown(p)} is shorter than expected ({len(data)} < {n} bytes)")
    return data


# ----------------------------------------------------------------------------- URIs

@dataclass(frozen=True)
class DataUri:
    mime_type: str
    data: bytes


def is_data_uri(uri: str) -> bool:
    return uri[:5].lower() == "data:"


def decode_data_uri(src: Src, uri: str, path: str) -> DataUri:
    """A ``data:[<mediatype>][;base64],<data>`` URI's bytes (length-limited before decoding)."""
    limit = MAX_DATA_URI_CHARS
    if len(uri) > limit:
        raise src.error(path, f"data: URI is {len(uri):,} characters; the limit is {limit:,}")
    head, comma, payload = uri[5:].partition(",")
    if not comma:
        raise src.error(path, "malformed data: URI (no ',')")
    params = [s.strip() for s in head.split(";")]
    b64 = len(params) > 1 and params[-1].lower() == "base64"
    mime = params[0].lower()
    try:
        if b64:
            data = binascii.a2b_base64(payload.encode("ascii"))
        else:
            data = urllib.parse.unquote_to_bytes(payload)
    except (binascii.Error, UnicodeEncodeError, ValueError) as e:
        raise src.error(path, f"malformed data: URI: {e}") from None
    return DataUri(mime, data)


def resolve_uri(src: Src, uri: str, base: Path, path: str) -> Path:
    """A relative URI reference (not ``data:``) as an absolute path: query and fragment
    dropped, percent-decoded, resolved against ``base`` (the glTF's folder)."""
    if _SCHEME_RE.match(uri):
        scheme = uri.split(":", 1)[0]
        raise src.error(path, f"URI scheme {scheme[:20]!r} is not supported (only relative paths and data: URIs)")
    if not uri:
        raise src.error(path, "empty URI")
    ref = uri.split("#", 1)[0].split("?", 1)[0]
    try:
        rel = urllib.parse.unquote(ref, errors="strict")
    except UnicodeDecodeError:
        raise src.error(path, "URI's percent-encoded bytes are not UTF-8") from None
    if "\x00" in rel:
        raise src.error(path, "URI contains a NUL byte")
    return Path(os.path.abspath(os.path.join(base, rel)))


# ----------------------------------------------------------------------------- container

@dataclass
class Container:
    json: dict[str, Any]
    bin: memoryview | None          # the GLB BIN chunk
    is_glb: bool
    size: int                       # bytes of the main file


def _parse_constant(name: str) -> Any:
    raise ValueError(f"{name} is not valid JSON")


def parse_json(src: Src, raw: bytes | memoryview, where: str) -> dict[str, Any]:
    b = bytes(raw)
    if b.startswith(b"\xef\xbb\xbf"):
        b = b[3:]
    b = b.rstrip(b"\x00 \t\r\n")
    try:
        text = b.decode("utf-8")
    except UnicodeDecodeError as e:
        raise src.error("", f"{where} is not UTF-8 (byte {e.start})") from None
    try:
        doc = json.loads(text, parse_constant=_parse_constant)
    except RecursionError:
        raise src.error("", f"{where}: invalid JSON: nested too deeply") from None
    except ValueError as e:            # JSONDecodeError, NaN, over-long integers
        raise src.error("", f"{where}: invalid JSON: {str(e)[:200]}") from None
    if not isinstance(doc, dict):
        raise src.error("", f"{where}: the JSON must be an object, got {describe(doc)}")
    return doc


def parse_glb(src: Src, data: bytes) -> tuple[dict[str, Any], memoryview | None]:
    """The JSON and BIN chunks of a GLB (its header and chunk table checked)."""
    size = len(data)
    if size < 12:
        raise src.error("", f"GLB header truncated ({size} bytes)")
    magic, version, length = struct.unpack_from("<4sII", data, 0)
    if magic != GLB_MAGIC:
        raise src.error("", "not a GLB file (bad magic)")
    if version != 2:
        raise src.error("", f"GLB version {version} is not supported (only 2)")
    if length != size:
        raise src.error("", f"GLB header says {length} bytes but the file has {size}")
    mv = memoryview(data)
    off = 12
    json_chunk: memoryview | None = None
    bin_chunk: memoryview | None = None
    k = 0
    while off < size:
        if size - off < 8:
            raise src.error("", f"GLB chunk {k} header truncated at byte {off}")
        clen, ctype = struct.unpack_from("<II", data, off)
        start = off + 8
        if clen > size - start:
            raise src.error("", f"GLB chunk {k} is {clen} bytes but only {size - start} remain in the file")
        if clen % 4:
            raise src.error("", f"GLB chunk {k} length {clen} is not a multiple of 4")
        if k == 0:
            if ctype != CHUNK_JSON:
                raise src.error("", f"GLB first chunk must be JSON (type 0x{ctype:08x})")
            json_chunk = mv[start:start + clen]
        elif ctype == CHUNK_JSON:
            raise src.error("", f"GLB chunk {k}: a second JSON chunk")
        elif ctype == CHUNK_BIN:
            if bin_chunk is not None:
                raise src.error("", f"GLB chunk {k}: a second BIN chunk")
            bin_chunk = mv[start:start + clen]
        off = start + clen
        k += 1
    if json_chunk is None:
        raise src.error("", "GLB has no JSON chunk")
    return parse_json(src, json_chunk, "GLB JSON chunk"), bin_chunk


def _read_main(src: Src, p: Path, limit: int) -> bytes:
    st = stat_regular(src, p, "", "glTF")
    if st.st_size > limit:
        raise src.error("", f"file is {st.st_size:,} bytes; the limit is {limit:,}")
    return read_prefix(src, p, st.st_size, "", "glTF")


def read_document(src: Src, p: Path, budget: Budget) -> Container:
    """Read and check the container; the JSON's ``asset.version`` is checked too."""
    data = _read_main(src, p, MAX_FILE_BYTES)
    budget.charge_read(len(data), "")
    if data[:4] == GLB_MAGIC:
        doc, bin_chunk = parse_glb(src, data)
        is_glb = True
    else:
        head = data[3:67] if data.startswith(b"\xef\xbb\xbf") else data[:64]
        if head.lstrip()[:1] not in (b"{", b"["):
            raise src.error("", "not a glTF file: no GLB magic ('glTF') and not JSON")
        doc, bin_chunk, is_glb = parse_json(src, data, "file"), None, False
    asset = obj_field(src, doc, "asset", "", required=True)
    assert asset is not None
    version = str_field(src, asset, "version", "asset")
    if not _VERSION_RE.match(version):
        raise src.error("asset.version", f"glTF version {version[:20]!r} is not supported (only 2.x)")
    return Container(doc, bin_chunk, is_glb, len(data))


def read_json_only(src: Src, p: Path) -> dict[str, Any]:
    """The JSON of a .gltf or .glb without reading a GLB's BIN chunk (for dependency lists)."""
    st = stat_regular(src, p, "", "glTF")
    try:
        with open(p, "rb") as f:
            head = f.read(20)
            if head[:4] != GLB_MAGIC:
                if st.st_size > MAX_FILE_BYTES:
                    raise src.error("", f"file is {st.st_size:,} bytes; the limit is {MAX_FILE_BYTES:,}")
                return parse_json(src, head + f.read(), "file")
            if len(head) < 20:
                raise src.error("", "GLB header truncated")
            clen, ctype = struct.unpack_from("<II", head, 12)
            if ctype != CHUNK_JSON:
                raise src.error("", "GLB first chunk must be JSON")
            if clen > st.st_size - 20:
                raise src.error("", "GLB JSON chunk runs past the end of the file")
            return parse_json(src, f.read(clen), "GLB JSON chunk")
    except OSError as e:
        raise src.error("", f"cannot read file: {os_problem(e)}") from None


# ----------------------------------------------------------------------------- buffers

class Buffers:
    """Every buffer's bytes (``data[i]``; None for an EXT_meshopt_compression fallback buffer
    with no data) and declared ``byteLength`` (``lengths[i]``)."""

    def __init__(self, src: Src, doc: dict[str, Any], base: Path, glb_bin: memoryview | None, is_glb: bool,
                 budget: Budget, deps: list[str]):
        self.src = src
        self.data: list[memoryview | None] = []
        self.lengths: list[int] = []
        for i, b in enumerate(list_field(src, doc, "buffers", "")):
            path = f"buffers[{i}]"
            b = as_obj(src, b, path)
            n = int_field(src, b, "byteLength", path, lo=1)
            uri = str_field(src, b, "uri", path, None)
            ext = obj_field(src, b, "extensions", path) or {}
            mo = ext.get("EXT_meshopt_compression")
            fallback = isinstance(mo, dict) and mo.get("fallback") is True
            data: memoryview | None
            if uri is None:
                if is_glb and i == 0:
                    if glb_bin is None:
                        raise src.error(path, "buffer 0 has no uri and the GLB has no BIN chunk")
                    if len(glb_bin) < n:
                        raise src.error(join(path, "byteLength"),
                                        f"byteLength {n} is larger than the GLB BIN chunk ({len(glb_bin)} bytes)")
                    data = glb_bin[:n]
                elif fallback:
                    data = None
                else:
                    raise src.error(path, "buffer has no uri (only a GLB's first buffer may have none)")
            elif is_data_uri(uri):
                du = decode_data_uri(src, uri, join(path, "uri"))
                if du.mime_type not in BUFFER_MIME_TYPES:
                    raise src.error(join(path, "uri"), f"data: URI media type {du.mime_type[:40]!r} is not a buffer's "
                                                       f"(application/octet-stream, application/gltf-buffer)")
                budget.charge_read(len(du.data), join(path, "uri"))
                if len(du.data) < n:
                    raise src.error(join(path, "byteLength"),
                                    f"byteLength {n} is larger than the data: URI's {len(du.data)} bytes")
                data = memoryview(du.data)[:n]
            else:
                fp = resolve_uri(src, uri, base, join(path, "uri"))
                st = stat_regular(src, fp, join(path, "uri"), "buffer")
                if st.st_size < n:
                    raise src.error(join(path, "byteLength"),
                                    f"byteLength {n} is larger than the file {shown(fp)} ({st.st_size} bytes)")
                budget.charge_read(n, join(path, "uri"))
                data = memoryview(read_prefix(src, fp, n, join(path, "uri"), "buffer"))
                if str(fp) not in deps:
                    deps.append(str(fp))
            self.data.append(data)
            self.lengths.append(n)

    def __len__(self) -> int:
        return len(self.lengths)
