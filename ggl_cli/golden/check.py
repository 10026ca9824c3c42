"""The one golden check: an image against its golden file, with the verdict as a value.

Owns :func:`check_golden`, which every user of goldens calls — ``ggl test`` (through
:func:`ggl_cli.golden.runner.judge_image`), the pytest fixtures ``ggl_golden`` and
``ggl_scene_golden``, and the project's own golden tests — so they share one byte-equal
fast path, one comparison, one set of update modes and one naming of failure files. It
also owns that naming (:func:`golden_file`, :func:`failure_paths`,
:func:`write_failure_files`), which the HTML report uses for the images it saves.

Names (keys). A golden is identified by a *name*, a relative ``/``-separated key, not by a
scene: a still scene's name is its stem (``teapot``); a frame chosen for a golden test of an
animated scene (``test: {frames: [...]}``) adds ``.frame_NNNN`` (``orbit.frame_0012``, see
:func:`sequence_frame_name`; ``ggl test`` and the ``ggl_scene_golden`` fixture name them so);
a name may also have folder parts (``suite/orbit``).
From a name:

- the golden is ``<goldens dir>/<name>.png`` (``goldens/orbit.frame_0003.png``);
- the failure files are ``<failures dir>/<name>.<kind>.png`` for the kinds in
  :data:`FAILURE_KINDS`: ``new`` (the image just made), ``diff`` (the absolute difference
  ×10) and ``mask`` (failing pixels in red over the dimmed golden), e.g.
  ``_failures/orbit.frame_0003.diff.png``; when the compactness test found a blob, also
  ``blob`` (:meth:`~ggl_cli.golden.compare.CompareResult.blob_image`: strongly differing
  pixels in orange, the survivors of the erosion in yellow). Reports add ``flip`` (the
  FLIP error map).

Nothing here prints, renders or raises for a test outcome; the callers word the verdict
for their own users (CLI lines, ``pytest.fail``, assertions).
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ggl_cli.errors import GglError
from ggl_cli.golden.compare import CompareResult, Tolerance, as_image, compare_images, load_png, png_bytes
from ggl_cli.golden.metadata import atomic_write_bytes, encode_png_with_metadata, read_png_metadata, renderer_mismatch

#: The failure files of a failing check, in the order written: ``<name>.<kind>.png``.
FAILURE_KINDS: tuple[str, ...] = ("new", "diff", "mask")

#: Update modes: never write; write a missing, unreadable or failing golden (passing ones
#: are left alone: ``ggl test --update``, ``pytest --ggl-update-goldens``); write every
#: golden without comparing (the project's own ``pytest --update-goldens``).
UPDATE_NEVER = "never"
UPDATE_FAILING = "failing"
UPDATE_ALWAYS = "always"
UPDATE_MODES: tuple[str, ...] = (UPDATE_NEVER, UPDATE_FAILING, UPDATE_ALWAYS)

#: Every status a check can end in (the same words as a report's scene statuses).
CHECK_STATUSES: tuple[str, ...] = ("pass", "fail", "missing", "updated", "error")

UpdateMode = bool | str


# -- names --------------------------------------------------------------------------------

def _check_name(name: str) -> str:
    parts = str(name).split("/")
    if not name or any(p in ("", ".", "..") for p in parts):
        raise ValueError(f"golden name must be a relative key like 'stem' or "
                         f"'stem/frame_0003' (got {name!r})")
    return str(name)


def safe_name(text: str) -> str:
    """A name made safe for file names, part by part (``/`` separates the parts): other
    characters than letters, digits, ``.``, ``_`` and ``-`` become ``_``; at most 120
    characters a part; an empty part becomes ``scene``."""
    out = []
    for part in str(text).split("/"):
        s = re.sub(r"[^A-Za-z0-9._-]+", "_", part).strip("._") or "scene"
        out.append(s[:120])
    return "/".join(out)


def sequence_frame_name(stem: str, index: int) -> str:
    """The golden name of frame ``index`` of an animated scene in a golden test:
    ``<stem>.frame_0012`` (four digits, more when needed, like the frames of a sequence)."""
    return f"{stem}.frame_{int(index):04d}"


def frame_label(name: str, index: int) -> str:
    """How a report names frame ``index`` of scene ``name``: ``turntable [frame 12]``."""
    return f"{name} [frame {int(index)}]"


def golden_file(goldens_dir: str | Path, name: str) -> Path:
    """Where the golden ``name`` lives: ``<goldens_dir>/<name>.png``."""
    return Path(goldens_dir) / f"{_check_name(name)}.png"


def failure_paths(failures_dir: str | Path, name: str,
                  kinds: Sequence[str] = FAILURE_KINDS) -> dict[str, Path]:
    """``{kind: <failures_dir>/<name>.<kind>.png}`` (nothing is written)."""
    base = Path(failures_dir) / _check_name(name)
    return {k: base.with_name(f"{base.name}.{k}.png") for k in kinds}


def write_failure_files(failures_dir: str | Path, name: str, actual: np.ndarray,
                        compare: CompareResult | None = None,
                        extra: Mapping[str, np.ndarray | None] | None = None) -> dict[str, Path]:
    """Write the images that explain a verdict: ``new`` (``actual``), and with a
    non-identical ``compare`` also ``diff`` and ``mask`` (and ``blob`` when the compactness
    test found one), then each ``extra`` kind (a report's ``flip``). Atomic
    writes, missing folders created. Returns ``{kind: path}``."""
    images: dict[str, np.ndarray] = {"new": as_image(actual, "actual image")}
    if compare is not None and not compare.identical:
        images["diff"] = compare.diff_image()
        images["mask"] = compare.mask_image()
        if not compare.blob_passed:
            images["blob"] = compare.blob_image()
    for kind, img in (extra or {}).items():
        if img is not None:
            images[kind] = img
    paths = failure_paths(failures_dir, name, tuple(images))
    for kind, img in images.items():
        atomic_write_bytes(paths[kind], png_bytes(img))
    return paths


# -- the check ----------------------------------------------------------------------------

@dataclass(eq=False)
class GoldenCheck:
    """The verdict on one image against its golden.

    ``status``: ``pass`` (equal bytes, or within the tolerance), ``fail`` (beyond it),
    ``missing`` (no golden and not updating), ``updated`` (the golden was written),
    ``error`` (the golden exists but cannot be read; ``error`` holds why).
    ``golden_path``: the golden compared with; for ``missing`` and ``updated``, where it is
    (or would be) written. ``candidates``: every place the golden was looked for.
    ``compare``: the comparison (None when nothing was compared: missing, unreadable, or
    written without comparing). ``failure_files``: ``{kind: path}`` of the failure files
    written (empty unless ``fail`` with a failures folder). ``message``: one line on why.
    """

    name: str
    status: str
    golden_path: Path
    message: str
    candidates: tuple[Path, ...] = ()
    compare: CompareResult | None = None
    renderer_warning: str | None = None
    failure_files: dict[str, Path] = field(default_factory=dict)
    same_bytes: bool = False
    error: GglError | None = None

    @property
    def ok(self) -> bool:
        """True for ``pass`` and ``updated``."""
        return self.status in ("pass", "updated")

    @property
    def exit_code(self) -> int:
        """0 pass/updated, 1 fail/missing, the error's code (2) for an unreadable golden."""
        if self.status == "error":
            return self.error.exit_code if self.error is not None else 2
        return 0 if self.ok else 1


def _update_mode(update: UpdateMode) -> str:
    if update is True:
        return UPDATE_FAILING
    if update is False or update is None:
        return UPDATE_NEVER
    if update not in UPDATE_MODES:
        raise ValueError(f"update must be a bool or one of {', '.join(UPDATE_MODES)} "
                         f"(got {update!r})")
    return str(update)


def check_golden(actual: np.ndarray, golden: str | Path | Sequence[str | Path],
                 tolerance: Tolerance | None = None, meta: Mapping[str, object] | None = None,
                 *, name: str | None = None, failures_dir: str | Path | None = None,
                 update: UpdateMode = False, target: str | Path | None = None,
                 update_hint: str = "run with --update") -> GoldenCheck:
    """Check the image ``actual`` against its golden file and return the verdict.

    ``actual``: uint8 ``(H, W, 3)`` (or RGBA/gray, see :func:`~.compare.as_image`).
    ``golden``: the golden's path, or several candidate paths (the first existing one is
    used: per-renderer goldens before shared ones). ``tolerance``: the rule (default
    :class:`~.compare.Tolerance`). ``meta``: the PNG text chunks a golden of this image
    carries (renderer, versions, scene; ``{}`` when None).
    ``name``: the golden's key for the failure files (default: the first candidate's
    stem); a relative ``/``-separated key such as ``teapot`` or ``orbit.frame_0003``
    (module docs). ``failures_dir``: when given, a ``fail`` writes
    ``<failures_dir>/<name>.new.png``, ``.diff.png`` and ``.mask.png``
    (:func:`write_failure_files`); when None nothing but goldens is ever written.
    ``update``: ``False``/``"never"``, ``True``/``"failing"`` (write a missing, unreadable
    or failing golden; a passing one is never touched) or ``"always"`` (write it without
    comparing). An update writes to ``target`` (default: the first candidate).
    ``update_hint``: how the caller's user asks for an update, for messages
    (``"run with --update"``).

    The steps: with a golden on disk, ``actual`` is encoded exactly as a golden would be
    (same metadata, same encoder, :func:`~.metadata.encode_png_with_metadata`) and equal
    bytes pass without decoding the golden. Otherwise the golden is decoded and compared
    under ``tolerance`` (:func:`~.compare.compare_images`), and the golden's metadata is
    checked for another GL implementation (``renderer_warning``).
    """
    candidates = tuple(Path(p) for p in ([golden] if isinstance(golden, (str, Path)) else golden))
    if not candidates:
        raise ValueError("check_golden needs at least one golden path")
    key = _check_name(name if name is not None else candidates[0].stem)
    mode = _update_mode(update)
    dest = Path(target) if target is not None else candidates[0]
    meta = dict(meta or {})
    found = next((p for p in candidates if p.is_file()), None)
    new_bytes = encode_png_with_metadata(actual, meta)

    def result(status: str, path: Path, message: str, **kw: Any) -> GoldenCheck:
        return GoldenCheck(name=key, status=status, golden_path=path, message=message,
                           candidates=candidates, **kw)

    def write(reason: str, **kw: Any) -> GoldenCheck:
        atomic_write_bytes(dest, new_bytes)
        return result("updated", dest, f"{reason}; wrote {dest}", **kw)

    if mode == UPDATE_ALWAYS:
        return write("golden rewritten" if found is not None else "golden was missing")
    if found is None:
        if mode == UPDATE_FAILING:
            return write("golden was missing")
        where = " or ".join(str(c) for c in candidates)
        return result("missing", dest, f"no golden {where} ({update_hint} to create it)")

    if found.read_bytes() == new_bytes:
        same = compare_images(actual, actual, tolerance)   # identical: no decoding, no diff
        return result("pass", found, f"identical to {found} (same bytes)", compare=same,
                      same_bytes=True)
    try:
        expected = load_png(found)
        golden_meta = read_png_metadata(found)
    except GglError as exc:
        if mode == UPDATE_FAILING:
            return write(f"golden {found} was unreadable")
        return result("error", found, f"{exc.format()} ({update_hint} to rewrite it)", error=exc)
    warning = renderer_mismatch(golden_meta, meta)
    cmp = compare_images(actual, expected, tolerance)
    if cmp.passed:
        return result("pass", found, f"identical pixels to {found}" if cmp.identical
                      else cmp.reason, compare=cmp, renderer_warning=warning)
    if mode == UPDATE_FAILING:
        return write(f"golden failed ({cmp.reason})", compare=cmp, renderer_warning=warning)
    files = (write_failure_files(failures_dir, key, cmp.actual, cmp)
             if failures_dir is not None else {})
    return result("fail", found, cmp.reason, compare=cmp, renderer_warning=warning,
                  failure_files=files)


__all__ = [
    "CHECK_STATUSES",
    "FAILURE_KINDS",
    "UPDATE_ALWAYS",
    "UPDATE_FAILING",
    "UPDATE_MODES",
    "UPDATE_NEVER",
    "GoldenCheck",
    "check_golden",
    "failure_paths",
    "frame_label",
    "golden_file",
    "safe_name",
    "sequence_frame_name",
    "write_failure_files",
]
