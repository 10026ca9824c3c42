"""What a ``ggl render`` of one scene will write: a still or a sequence (a folder of frames, an
MP4, a WebM or a GIF), which frames, under which names, and whether the output place is usable.

Everything here runs before a GL context exists and writes nothing (the writability probe
creates and removes one temp file), so every problem with the options or the output place is
an :class:`~ggl_cli.errors.OptionError` (exit 2) with nothing half-written.

Rules (docs/sequences.md):

* ``-o DIR/`` (a trailing slash, or an existing folder) or a name without a suffix: a folder
  of ``frame_0000.png`` ... (four digits, more when the clip's last frame number needs them;
  the clip's length decides, not ``--frames``, so partial runs name frames alike).
* ``-o clip.mp4`` / ``.webm`` / ``.gif``: a video at the clip's fps.
* ``-o x.png`` / ``.jpg``: a still of frame ``--frame K`` (default 0).
* no ``-o``: an animated scene writes the folder ``<scene-stem>/`` in the current folder
  (as a still writes ``<scene-stem>.png`` there).
* a still scene with ``-o DIR/`` writes ``DIR/<scene-stem>.png``; a still scene cannot make a
  video or take ``--frames``.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from ..errors import OptionError
from ..schema import models as m

STILL_SUFFIXES = (".png", ".jpg", ".jpeg")
VIDEO_SUFFIXES = {".mp4": "mp4", ".webm": "webm", ".gif": "gif"}
#: Most frames a GIF may have: a GIF is for short loops (10,000 frames are 7 minutes at 24 fps
#: and, at 640x480, gigabytes); longer clips belong in an MP4, a WebM or a folder.
GIF_MAX_FRAMES = 10_000
FRAME_PREFIX = "frame_"
#: fps assumed for the time of frame K of a scene without ``animation`` (as compile does).
STILL_FPS = 24.0

Kind = Literal["still", "folder", "mp4", "webm", "gif"]


@dataclass(frozen=True)
class Clip:
    """A scene's clip: how many frames, at what rate."""

    frames: int
    fps: float


def clip_of(scene: m.Scene) -> Clip | None:
    """The scene's clip, or None for a still scene (a scene with shots: their sum at its fps)."""
    anim = scene.animation
    if scene.shots:
        from ..composition.shot_clip import fps_of, total_frames
        return Clip(frames=total_frames(scene), fps=fps_of(scene))
    if anim is None:
        return None
    return Clip(frames=anim.frame_count, fps=float(anim.fps))


def frame_digits(total: int) -> int:
    """Digits in a frame file's number: four, more when ``total - 1`` needs them."""
    return max(4, len(str(max(total - 1, 0))))


def frame_name(frame: int, digits: int) -> str:
    return f"{FRAME_PREFIX}{frame:0{digits}d}.png"


@dataclass(frozen=True)
class Plan:
    kind: Kind
    target: Path                 # the still or video file, or the folder of frames
    frames: tuple[int, ...]      # the frames to render, in order (one for a still)
    clip: Clip | None            # None: a still scene
    digits: int = 4
    resume: bool = False
    create_folder: bool = False  # the folder does not exist yet: made when the run starts

    @property
    def is_sequence(self) -> bool:
        return self.kind != "still"

    @property
    def fps(self) -> float:
        return self.clip.fps if self.clip else STILL_FPS

    def frame_path(self, frame: int) -> Path:
        return self.target / frame_name(frame, self.digits)


def parse_frames(spec: str, total: int) -> tuple[int, ...]:
    """``--frames A:B`` (A to B-1), ``A:``, ``:B`` or ``K`` (just K) over a clip of ``total`` frames."""
    text = spec.strip()
    where = f"--frames {spec}"
    try:
        if ":" in text:
            a_text, b_text = (s.strip() for s in text.split(":", 1))
            a = int(a_text) if a_text else 0
            b = int(b_text) if b_text else total
        else:
            a = int(text)
            b = a + 1
    except ValueError:
        raise OptionError(f"{where}: expected A:B, A:, :B or K with whole frame numbers "
                          f"(frames 0 to {total - 1})") from None
    if a < 0 or b < 0:
        raise OptionError(f"{where}: frame numbers start at 0")
    if b > total or a >= total:
        raise OptionError(f"{where}: the clip has {total:,} frames (0 to {total - 1}); "
                          f"B is one past the last frame rendered")
    if b <= a:
        raise OptionError(f"{where}: no frames (B must be greater than A; A:B renders A to B-1)")
    return tuple(range(a, b))


def probe_writable(folder: Path, what: Path) -> None:
    """Create and remove a temp file in ``folder``: the one sure test of writing there (a
    read-only mount, permissions, an immutable folder)."""
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".ggl-probe-", suffix=".tmp")
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise OptionError(f"{what}: cannot write in {folder} ({exc.strerror or exc})") from None


def _check_folder(target: Path) -> bool:
    """A folder output is usable; returns True when it has to be created."""
    if target.exists():
        if not target.is_dir():
            raise OptionError(f"{target}: exists and is not a folder")
        probe_writable(target, target)
        return False
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise OptionError(f"{target}/: parent folder {parent} does not exist")
    probe_writable(parent, Path(f"{target}/"))
    return True


def _check_file(target: Path) -> None:
    if target.is_dir():
        raise OptionError(f"{target}: is a directory")
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise OptionError(f"{target}: output folder {parent} does not exist")
    probe_writable(parent, target)


def unsupported(output: str) -> OptionError:
    suffix = Path(output).suffix or "(none)"
    return OptionError(f"{output}: unsupported output type '{suffix}': use .png or .jpg for a still; "
                       f"for an animated scene a folder (DIR/), .mp4, .webm or .gif")


def is_still_output(output: str | None) -> bool:
    """``-o`` names a still image (checked before the scene is read, as ever)."""
    return (output is not None and not output.endswith(("/", os.sep))
            and Path(output).suffix.lower() in STILL_SUFFIXES and not Path(output).is_dir())


def check_suffix(output: str | None) -> None:
    """The output's type is one ggl writes (checked before the scene is read)."""
    if output is None or output.endswith(("/", os.sep)) or Path(output).is_dir():
        return
    suffix = Path(output).suffix.lower()
    if suffix and suffix not in STILL_SUFFIXES and suffix not in VIDEO_SUFFIXES:
        raise unsupported(output)


def plan_output(scene: m.Scene, scene_path: Path, output: str | None, frame: int | None = None,
                frames: str | None = None, resume: bool = False) -> Plan:
    """Decide what to write for ``scene`` with ``-o output``, ``--frame``, ``--frames`` and
    ``--resume``, and check the output place (nothing is written)."""
    clip = clip_of(scene)
    stem = Path(scene_path).stem
    if frame is not None and frames is not None:
        raise OptionError("use either --frame K (one frame) or --frames A:B, not both")
    if frame is not None and frame < 0:
        raise OptionError(f"--frame {frame}: frame numbers start at 0")
    if frame is not None and clip is not None and frame >= clip.frames:
        raise OptionError(f"--frame {frame}: the clip has {clip.frames:,} frames (0 to {clip.frames - 1})")

    folder_form = output is not None and (output.endswith(("/", os.sep)) or Path(output).is_dir())
    still_folder = False
    if output is None:
        kind: str = "folder" if clip else "still"
        target = Path(stem) if clip else Path(stem + ".png")
    elif folder_form:
        kind = "folder" if clip else "still"
        target = Path(output) if clip else Path(output) / (stem + ".png")
        if not clip:
            still_folder = _check_folder(Path(output))     # a still into a new folder: made for it
    else:
        suffix = Path(output).suffix.lower()
        target = Path(output)
        if suffix in STILL_SUFFIXES:
            kind = "still"
        elif suffix in VIDEO_SUFFIXES:
            if clip is None:
                article = "an" if suffix == ".mp4" else "a"
                raise OptionError(f"{output}: {article} {suffix[1:].upper()} needs a scene with animation "
                                  f"(this one is a still): use .png or .jpg")
            kind = VIDEO_SUFFIXES[suffix]
        elif not suffix and clip is not None:
            kind = "folder"
        else:
            raise unsupported(output)

    if kind == "still":
        if frames is not None:
            raise OptionError("--frames renders a sequence: use -o DIR/, .mp4, .webm or .gif"
                              + ("" if clip else " (and a scene with animation)"))
        if resume:
            raise OptionError("--resume continues a folder of frames (-o DIR/), not a still")
        return Plan("still", target, (frame or 0,), clip, create_folder=still_folder)

    assert clip is not None
    if resume and kind != "folder":
        raise OptionError(f"--resume continues a folder of frames (-o DIR/): {target} is written whole")
    if frames is not None:
        todo = parse_frames(frames, clip.frames)
    elif frame is not None:
        todo = (frame,)
    else:
        todo = tuple(range(clip.frames))
    if kind == "gif" and len(todo) > GIF_MAX_FRAMES:
        raise OptionError(f"{target}: {len(todo):,} frames is too many for a GIF (at most {GIF_MAX_FRAMES:,}: "
                          f"GIFs are for short loops); write .mp4, .webm or a folder (-o DIR/), or pick "
                          f"frames with --frames A:B")
    create = False
    if kind == "folder":
        create = _check_folder(target)
    else:
        _check_file(target)
    return Plan(kind, target, todo, clip, digits=frame_digits(clip.frames), resume=resume,  # type: ignore[arg-type]
                create_folder=create)


__all__ = ["GIF_MAX_FRAMES", "Clip", "Plan", "check_suffix", "clip_of", "frame_digits", "frame_name",
           "is_still_output", "parse_frames", "plan_output", "probe_writable"]
