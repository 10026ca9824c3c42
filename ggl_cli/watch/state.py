"""The preview state shared by the render thread, the file watcher and the HTTP server.

One :class:`SceneSlot` per scene (its id is its index, stable for the session). A slot keeps
the newest *good* frame (PNG bytes in memory, served as ``/frame/<id>.png``) even while the
scene is broken, so the page can show the error over the last good image. Every change bumps
:attr:`WatchState.seq`; the server-sent-events handlers block in :meth:`WatchState.wait` until
it moves.
"""

from __future__ import annotations

import os
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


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
                "has_frame": self.png is not None}


class WatchState:
    """Thread-safe: every method takes the lock; :meth:`wait` is what SSE streams block on."""

    def __init__(self, root: Path, mode: str):
        self.root = root            # the scene file or the gallery folder
        self.mode = mode            # "file" | "dir"
        self.slots: list[SceneSlot] = []
        self.seq = 0
        self.closed = False
        self._cond = threading.Condition()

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

    # -- results from the render thread -------------------------------------------------
    def mark_rendering(self, scene_id: int) -> None:
        with self._cond:
            s = self.slots[scene_id]
            s.status = "rendering"
            self._changed()

    def set_frame(self, scene_id: int, png: bytes, pixels: np.ndarray, seconds: float,
                  encode_seconds: float, warnings: list[str], asset_files: set[Path],
                  signature: tuple) -> SceneSlot:
        with self._cond:
            s = self.slots[scene_id]
            s.version += 1
            s.png, s.pixels = png, pixels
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
