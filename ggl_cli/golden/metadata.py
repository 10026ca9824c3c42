"""Golden PNG files: text metadata (tEXt) and atomic, deterministic writes.

Owns how a golden records where it came from (``renderer`` = GL_RENDERER, ``gl_version``,
``ggl_version``, ``scene``), how that is read back, the renderer-mismatch warning, and
the atomic write used for every golden artifact (goldens, JUnit XML, reports): a temp
file in the target folder, fsync, then ``os.replace`` — a killed run never leaves a
partial file.

Bytes are deterministic: the same image and metadata always give the same file (no
timestamps, keys in a fixed order, fixed zlib level), so goldens only change in version
control when their pixels or provenance change.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ggl_cli.errors import AssetError
from ggl_cli.golden.compare import as_image
from ggl_cli.writers.image import PNG_COMPRESS_LEVEL  # noqa: F401 (re-exported)
from ggl_cli.writers.image import PNG_TEXT_ORDER as GOLDEN_KEYS  # noqa: F401 (re-exported)


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically, creating missing parent folders
    (:func:`ggl_cli.writers.atomic.write_bytes_atomic`)."""
    from ggl_cli.writers.atomic import write_bytes_atomic
    return write_bytes_atomic(path, data, make_parents=True)


def atomic_write_text(path: str | Path, text: str) -> Path:
    """:func:`atomic_write_bytes` for UTF-8 text."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def encode_png_with_metadata(image: np.ndarray, meta: Mapping[str, object]) -> bytes:
    """PNG bytes of ``image`` with ``meta`` as text chunks; deterministic.

    Known keys come first in :data:`GOLDEN_KEYS` order, then the others sorted; ``None``
    values are skipped and others converted with ``str``. Latin-1 values are stored as
    tEXt, other text as iTXt (UTF-8).
    """
    from ggl_cli.writers.image import encode_png
    return encode_png(as_image(image), dict(meta))


def write_png_with_metadata(path: str | Path, image: np.ndarray,
                            meta: Mapping[str, object]) -> Path:
    """Write ``image`` to ``path`` as PNG with ``meta`` as text chunks, atomically."""
    return atomic_write_bytes(path, encode_png_with_metadata(image, meta))


def read_png_metadata(path: str | Path) -> dict[str, str]:
    """The text chunks (tEXt, zTXt, iTXt) of a PNG as a dict; ``{}`` when it has none.

    A missing or unreadable file raises :class:`~ggl_cli.errors.AssetError`.
    """
    from PIL import Image, UnidentifiedImageError

    p = Path(path)
    try:
        with Image.open(p) as im:
            im.load()   # text chunks after IDAT are only seen once the image is read
            text = getattr(im, "text", None)
            if text is None:
                text = {k: v for k, v in im.info.items() if isinstance(v, str)}
            return {str(k): str(v) for k, v in text.items()}
    except FileNotFoundError:
        raise AssetError.at(p, "image file not found") from None
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError) as exc:
        raise AssetError.at(p, f"cannot read image: {exc}") from None


def renderer_mismatch(golden_meta: Mapping[str, str],
                      current_meta: Mapping[str, object]) -> str | None:
    """A warning when the golden was made by another renderer or GL version, else ``None``.

    Goldens made on a different GL implementation (say NVIDIA vs llvmpipe) can differ
    legitimately; the warning goes in reports next to a failure. Keys missing on either
    side are not compared.
    """
    diffs = []
    for key in ("renderer", "gl_version"):
        g, c = golden_meta.get(key), current_meta.get(key)
        if g and c and g != c:
            diffs.append(f"{key} {g!r} (golden) vs {c!r} (now)")
    if not diffs:
        return None
    return "golden made with a different GL implementation: " + "; ".join(diffs)
