"""The preview state shared by the render thread, the file watcher and the HTTP server.

One :class:`SceneSlot` per scene (its id is its index, stable for the session). A slot keeps
the newest *good* frame (PNG bytes in memory, served as ``/frame/<id>.png``) even while the
scene is broken, so the page can show the error over the last good image. Every change bumps
:attr:`WatchState.seq`; the server-sent-events handlers block in :meth:`WatchState.wait` until
it moves.

An animated scene's slot also knows its clip (``frames``, ``fps``), the frame its image shows
(``frame``: where a save re-renders) and the parsed scene of its newest good render, from which
the render thread renders the frames a page asks for (``/frame/<id>.png?f=K``). Those frame
renders replace the slot's image without bumping ``version`` or ``seq`` (they are answers to
one page's request, not news for every page), and the encoded frames of the current version
are kept in a small cache (:data:`FRAME_CACHE_BYTES`), so a looping clip renders each frame once.
``position`` is the frame last answered (rendered or from the cache; ``frame`` in the public
state): a save re-renders that one.
"""

from __future__ import annotations

import os
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

#: PNG bytes of rendered animation frames kept in memory (all scenes together).
FRAME_CACHE_BYTES = 64 << 20


def file_signature(path: Path) -> tuple:
    """What identifies one version of a file (the asset library keys files the same way)."""
    try:
        st = os.stat(path)
    except (OSError, ValueError):
        return (str(path), None)
    return (str(path), st.st_mtime_ns, st.st_size, st.st_ino)


@dataclass
class SceneSlot:
    id: int
    path: Path                      # absolute scene file
    name: str                       # shown in the page (relative to the watched folder)
    version: int = 0                # bumps with every new good frame
    png: bytes | None = None        # the newest good frame
    pixels: np.ndarray | None = None
    width: int = 0
    height: int = 0
    seconds: float = 0.0            # render time of the newest good frame
    encode_seconds: float = 0.0
    warnings: list[str] = field(default_factory=list)
    errors: list[str] | None = None     # the diagnostics of the last failed render, None when fine
    status: str = "pending"             # pending | rendering | ok | error
    renders: int = 0                    # attempts, good or bad
    updated: float = 0.0                # wall clock (time.time()) of the last result
    asset_files: set[Path] = field(default_factory=set)   # from the last good render
    extra_files: set[Path] = field(default_factory=set)   # best-effort references while broken
    signature: tuple = ()               # file versions the last result saw
    frame: int = 0                      # the animation frame the image shows (0 for a still)
    position: int = 0                   # the frame last answered to a page: a save re-renders it
    frames: int | None = None           # clip length of an animated scene; None: a still
    fps: float | None = None
    parsed: Any = None                  # ParsedScene of the newest good render (frame renders use it)

    @property
    def animated(self) -> bool:
        return self.frames is not None

    @property
    def files(self) -> set[Path]:
        """Every file whose change should re-render this scene."""
        return {self.path} | self.asset_files | self.extra_files

    def public(self) -> dict:
        return {"id": self.id, "name": self.name, "version": self.version, "width": self.width,
                "height": self.height, "ms": round(self.seconds * 1000, 1),
                "encode_ms": round(self.encode_seconds * 1000, 1), "warnings": list(self.warnings),
                "errors": list(self.errors) if self.errors is not None else None,
                "status": self.status, "renders": self.renders, "updated": self.updated,
                "has_frame": self.png is not None, "frame": self.position, "frames": self.frames,
                "fps": self.fps}


class WatchState:
    """Thread-safe: every method takes the lock; :meth:`wait` is what SSE streams block on."""

    def __init__(self, root: Path, mode: str):
        self.root = root            # the scene file or the gallery folder
        self.mode = mode            # "file" | "dir"
        self.slots: list[SceneSlot] = []
        self.seq = 0
        self.closed = False
        self._cond = threading.Condition()
        self._cache: OrderedDict[tuple[int, int, int], bytes] = OrderedDict()   # (id, version, frame)
        self._cache_bytes = 0
        self.cache_budget = FRAME_CACHE_BYTES

    # -- scenes -------------------------------------------------------------------------
    def add_scene(self, path: Path, name: str | None = None) -> SceneSlot:
        with self._cond:
            for s in self.slots:
                if s.path == path:
                    return s
            slot = SceneSlot(id=len(self.slots), path=path, name=name or path.name)
            self.slots.append(slot)
            self._changed()
            return slot

    def slot(self, scene_id: int) -> SceneSlot | None:
        with self._cond:
            if 0 <= scene_id < len(self.slots):
                return self.slots[scene_id]
            return None

    def frame(self, scene_id: int) -> tuple[bytes, int] | None:
        with self._cond:
            s = self.slot(scene_id)
            if s is None or s.png is None:
                return None
            return s.png, s.version

    def image(self, scene_id: int, frame: int | None = None) -> tuple[bytes, int, int] | None:
        """``(png, version, frame)`` of the newest good image; with ``frame``, only when that
        frame of the current version is at hand (the slot's image or the frame cache)."""
        with self._cond:
            s = self.slot(scene_id)
            if s is None or s.png is None:
                return None
            if frame is None or frame == s.frame:
                return s.png, s.version, s.frame
            png = self._cache.get((scene_id, s.version, frame))
            if png is None:
                return None
            self._cache.move_to_end((scene_id, s.version, frame))
            return png, s.version, frame

    def set_position(self, scene_id: int, version: int, frame: int) -> None:
        """A page was answered frame ``frame`` of ``version``: the frame a save re-renders."""
        with self._cond:
            s = self.slot(scene_id)
            if s is not None and s.version == version:
                s.position = int(frame)

    def frame_source(self, scene_id: int) -> tuple[int, Any, int | None] | None:
        """What the render thread needs for a frame of this scene: ``(version, parsed scene,
        clip length or None)``; None without a good render yet."""
        with self._cond:
            s = self.slot(scene_id)
            if s is None or s.png is None:
                return None
            return s.version, s.parsed, s.frames

    def remember(self, scene_id: int, version: int, frame: int, png: bytes) -> None:
        """Keep an encoded frame of ``version`` (dropped when the scene changes, or oldest first
        beyond :attr:`cache_budget`)."""
        with self._cond:
            s = self.slot(scene_id)
            if s is None or s.version != version or len(png) > self.cache_budget:
                return
            key = (scene_id, version, frame)
            old = self._cache.pop(key, None)
            if old is not None:
                self._cache_bytes -= len(old)
            self._cache[key] = png
            self._cache_bytes += len(png)
            while self._cache_bytes > self.cache_budget:
                _k, dropped = self._cache.popitem(last=False)
                self._cache_bytes -= len(dropped)

    def cached_frames(self, scene_id: int) -> list[int]:
        """Frames of the current version in the cache (for tests and the page's meta)."""
        with self._cond:
            s = self.slot(scene_id)
            if s is None:
                return []
            return sorted(f for (i, v, f) in self._cache if i == scene_id and v == s.version)

    def _forget(self, scene_id: int, keep_version: int) -> None:
        for key in [k for k in self._cache if k[0] == scene_id and k[1] != keep_version]:
            self._cache_bytes -= len(self._cache.pop(key))

    # -- results from the render thread -------------------------------------------------
    def mark_rendering(self, scene_id: int) -> None:
        with self._cond:
            s = self.slots[scene_id]
            s.status = "rendering"
            self._changed()

    def set_frame(self, scene_id: int, png: bytes, pixels: np.ndarray, seconds: float,
                  encode_seconds: float, warnings: list[str], asset_files: set[Path],
                  signature: tuple, frame: int = 0, frames: int | None = None,
                  fps: float | None = None, parsed: Any = None) -> SceneSlot:
        """A new good render of the scene (after a save): a new ``version``, news for every page."""
        with self._cond:
            s = self.slots[scene_id]
            s.version += 1
            s.png, s.pixels = png, pixels
            s.frame, s.frames, s.fps, s.parsed = int(frame), frames, fps, parsed
            s.position = s.frame
            self._forget(scene_id, s.version)
            if frames is not None:
                self.remember(scene_id, s.version, s.frame, png)
            s.height, s.width = int(pixels.shape[0]), int(pixels.shape[1])
            s.seconds, s.encode_seconds = seconds, encode_seconds
            s.warnings = warnings
            s.errors = None
            s.status = "ok"
            s.renders += 1
            s.updated = time.time()
            s.asset_files = set(asset_files)
            s.extra_files = set()
            s.signature = signature
            self._changed()
            return s

    def set_frame_image(self, scene_id: int, version: int, frame: int, png: bytes,
                        pixels: np.ndarray, seconds: float, encode_seconds: float) -> bool:
        """Another frame of the same version (a page asked for it): it becomes the slot's image
        and its position (a save re-renders this frame), quietly (no new version, no event).
        False when the scene changed meanwhile (the frame is then only the asker's)."""
        with self._cond:
            s = self.slot(scene_id)
            if s is None or s.version != version:
                return False
            s.png, s.pixels, s.frame, s.position = png, pixels, int(frame), int(frame)
            s.height, s.width = int(pixels.shape[0]), int(pixels.shape[1])
            s.seconds, s.encode_seconds = seconds, encode_seconds
            self.remember(scene_id, version, frame, png)
            return True

    def set_error(self, scene_id: int, errors: list[str], extra_files: set[Path],
                  signature: tuple) -> SceneSlot:
        with self._cond:
            s = self.slots[scene_id]
            s.errors = errors
            s.status = "error"
            s.renders += 1
            s.updated = time.time()
            s.extra_files = set(extra_files)
            s.signature = signature
            self._changed()
            return s

    # -- readers --------------------------------------------------------------------------
    def snapshot(self) -> dict:
        with self._cond:
            return {"seq": self.seq, "mode": self.mode, "root": str(self.root),
                    "scenes": [s.public() for s in self.slots]}

    def files_by_scene(self) -> dict[int, set[Path]]:
        with self._cond:
            return {s.id: s.files for s in self.slots}

    def signatures(self) -> dict[int, tuple[str, tuple]]:
        with self._cond:
            return {s.id: (s.status, s.signature) for s in self.slots}

    def wait(self, seq: int, timeout: float) -> int:
        """Block until :attr:`seq` differs from ``seq`` (or timeout / close); returns it."""
        with self._cond:
            self._cond.wait_for(lambda: self.seq != seq or self.closed, timeout=timeout)
            return self.seq

    def close(self) -> None:
        with self._cond:
            self.closed = True
            self._cond.notify_all()

    def _changed(self) -> None:
        self.seq += 1
        self._cond.notify_all()
