"""MP4 (H.264) and WebM (VP9) through the ffmpeg binary that imageio-ffmpeg bundles.

Frames go to ffmpeg's stdin as raw RGB (``rgb24``) at the clip's fps, in order; ffmpeg writes a
temp file beside the target (``.clip.mp4.<random>.tmp``), renamed to the target only when
ffmpeg has finished cleanly, so an interrupted or failed run leaves no video at all.

* MP4: ``libx264``, ``yuv420p``, CRF 18, preset medium, ``+faststart`` (plays while it loads).
* WebM: ``libvpx-vp9``, ``yuv420p``, CRF 32 at constant quality, row multithreading.
* Both: BT.709 conversion, tagged as such; ``-fflags +bitexact`` (no encoder version string),
  so the same frames give the same bytes. yuv420p needs even sizes: an odd width or height is
  padded (black, right or bottom edge) to the next even number, with a one-line note.

ffmpeg runs in its own session, so a Ctrl-C in the terminal reaches ggl only, which stops it.
"""

from __future__ import annotations

import subprocess
import tempfile
from collections.abc import Callable
from fractions import Fraction
from pathlib import Path

import numpy as np

from ..errors import OptionError, RenderFailure
from ..writers.atomic import commit_temp, discard_temp, temp_name

CODECS = {
    "mp4": ["-c:v", "libx264", "-preset", "medium", "-crf", "18", "-movflags", "+faststart", "-f", "mp4"],
    "webm": ["-c:v", "libvpx-vp9", "-crf", "32", "-b:v", "0", "-row-mt", "1", "-deadline", "good",
             "-cpu-used", "4", "-f", "webm"],
}
NAMES = {"mp4": "H.264", "webm": "VP9"}


def ffmpeg_exe() -> str:
    """The bundled ffmpeg (``IMAGEIO_FFMPEG_EXE`` overrides it, as imageio-ffmpeg documents)."""
    try:
        import imageio_ffmpeg
    except ImportError:
        raise OptionError("writing .mp4 or .webm needs imageio-ffmpeg (pip install imageio-ffmpeg), "
                          "or write a folder of frames (-o DIR/) or a .gif") from None
    try:
        return str(imageio_ffmpeg.get_ffmpeg_exe())
    except RuntimeError as exc:
        raise OptionError(f"no ffmpeg binary found ({exc}): reinstall imageio-ffmpeg or set "
                          f"IMAGEIO_FFMPEG_EXE") from None


def fps_text(fps: float) -> str:
    """The rate as ffmpeg's exact rational (24 -> 24/1, 29.97 -> 30000/1001)."""
    f = Fraction(fps).limit_denominator(1001)
    return f"{f.numerator}/{f.denominator}"


def even_size(width: int, height: int) -> tuple[int, int]:
    return width + width % 2, height + height % 2


def ffmpeg_command(exe: str, kind: str, width: int, height: int, fps: float, out: Path) -> list[str]:
    filters = []
    if (width, height) != even_size(width, height):
        filters.append("pad=ceil(iw/2)*2:ceil(ih/2)*2:0:0:black")
    filters += ["scale=out_color_matrix=bt709:out_range=tv", "format=yuv420p",
                "setparams=color_primaries=bt709:color_trc=bt709:colorspace=bt709:range=tv"]
    return [exe, "-hide_banner", "-loglevel", "error", "-y",
            "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{width}x{height}", "-framerate", fps_text(fps),
            "-i", "pipe:0", "-an", "-vf", ",".join(filters),
            *CODECS[kind],
            "-colorspace", "bt709", "-color_primaries", "bt709", "-color_trc", "bt709", "-color_range", "tv",
            "-fflags", "+bitexact", "-map_metadata", "-1", str(out)]


class VideoSink:
    """One MP4 or WebM being written; see the module's docstring."""

    def __init__(self, target: Path, kind: str, width: int, height: int, fps: float,
                 note: Callable[[str], None] | None = None):
        if kind not in CODECS:
            raise ValueError(kind)
        exe = ffmpeg_exe()
        self.target = Path(target)
        self.kind = kind
        self.size = (width, height)
        self.frames = 0
        if note is not None and (width, height) != even_size(width, height):
            w2, h2 = even_size(width, height)
            note(f"note: {width}x{height} is padded to {w2}x{h2} in {self.target.name} "
                 f"({NAMES[kind]} in yuv420p needs even sizes)")
        self._log = tempfile.TemporaryFile()  # noqa: SIM115 (closed by finish or abort)
        self._tmp: Path | None = temp_name(self.target)
        cmd = ffmpeg_command(exe, kind, width, height, fps, self._tmp)
        try:
            self._proc: subprocess.Popen | None = subprocess.Popen(
                cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=self._log, start_new_session=True)
        except OSError as exc:
            self._remove_tmp()
            raise OptionError(f"cannot run ffmpeg ({exe}): {exc}") from None

    def _ffmpeg_said(self) -> str:
        self._log.seek(0)
        lines = [ln.strip() for ln in self._log.read().decode("utf-8", "replace").splitlines() if ln.strip()]
        return lines[-1] if lines else "no message"

    def write(self, frame: int, pixels: np.ndarray) -> None:
        proc = self._proc
        assert proc is not None and proc.stdin is not None, "write after finish/abort"
        if pixels.shape[1::-1] != self.size:
            raise RenderFailure(f"frame {frame} is {pixels.shape[1]}x{pixels.shape[0]}, the video "
                                f"{self.size[0]}x{self.size[1]}")
        try:
            proc.stdin.write(np.ascontiguousarray(pixels, np.uint8).data.cast("B"))
        except (BrokenPipeError, OSError):
            proc.wait()
            raise RenderFailure(f"{self.target}: ffmpeg stopped at frame {frame} "
                                f"(exit {proc.returncode}): {self._ffmpeg_said()}") from None
        self.frames += 1

    def finish(self) -> Path:
        proc = self._proc
        assert proc is not None and proc.stdin is not None and self._tmp is not None
        try:
            proc.stdin.close()
        except OSError:
            pass
        code = proc.wait()
        self._proc = None
        if code != 0:
            said = self._ffmpeg_said()
            self._remove_tmp()
            self._log.close()
            raise RenderFailure(f"{self.target}: ffmpeg failed (exit {code}): {said}")
        commit_temp(self._tmp, self.target)
        self._tmp = None
        self._log.close()
        return self.target

    def _remove_tmp(self) -> None:
        discard_temp(self._tmp)
        self._tmp = None

    def abort(self) -> None:
        proc, self._proc = self._proc, None
        if proc is not None:
            if proc.poll() is None:
                proc.kill()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                pass
            if proc.stdin is not None:
                try:
                    proc.stdin.close()
                except OSError:
                    pass
        self._remove_tmp()
        self._log.close()


__all__ = ["VideoSink", "even_size", "ffmpeg_command", "ffmpeg_exe", "fps_text"]
