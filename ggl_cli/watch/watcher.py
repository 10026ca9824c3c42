"""The file watcher: which files matter, and telling the render thread when they change.

It watches the *directories* holding the scene files and every asset they read (not the files
themselves, non-recursively), so saves that delete and recreate a file (vim, many editors'
"atomic save") are still followed, and filters the events down to the relevant paths. A folder
(gallery) session also reacts to new ``*.yaml`` files. Events are grouped by ``watchfiles``
(about ``debounce_ms``: a save is acted on once nothing changed for half that, at most twice).

The set of relevant files comes from the slots (the scene file, the assets of its last good
render, and while broken the files it names) and is rebuilt after every render; when the set of
directories changes, the ``watchfiles`` iterator is restarted. A periodic check (every
``poll_s``) compares file signatures with what the last render saw, so nothing missed while
restarting, and no watched directory being replaced, goes unnoticed.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable
from pathlib import Path

from .state import WatchState, file_signature

SCENE_SUFFIXES = (".yaml", ".yml")


def norm(p: str | Path) -> str:
    return os.path.abspath(str(p))


def _variants(p: str | Path) -> set[str]:
    a = norm(p)
    return {a, os.path.join(os.path.realpath(os.path.dirname(a)), os.path.basename(a))}


def _nearest_existing(d: str) -> str:
    while not os.path.isdir(d):
        parent = os.path.dirname(d)
        if parent == d:
            break
        d = parent
    return d


def _dir_id(d: str):
    try:
        st = os.stat(d)
    except OSError:
        return None
    return (st.st_dev, st.st_ino)


class _Either:
    """A stop event for ``watchfiles``: set when either event is set."""

    def __init__(self, *events: threading.Event):
        self.events = events

    def is_set(self) -> bool:
        return any(e.is_set() for e in self.events)


class FileWatcher(threading.Thread):
    def __init__(self, state: WatchState, request: Callable[[list[int]], None],
                 log: Callable[..., None] | None = None, debounce_ms: int = 50,
                 poll_s: float = 1.0, busy: Callable[[], set[int]] | None = None):
        super().__init__(name="ggl-watch-files", daemon=True)
        self.state = state
        self.request = request
        self.log = log or (lambda *a, **k: None)
        self.debounce_ms = max(2, int(debounce_ms))
        self.poll_s = poll_s
        self.busy = busy or (lambda: set())
        self._stop_ev = threading.Event()
        self._restart = threading.Event()
        self._lock = threading.Lock()
        self._index: dict[str, set[int]] = {}
        self._dirs: dict[str, object] = {}          # watched dir -> identity
        self._missing: set[str] = set()             # wanted dirs that do not exist yet
        self.ready = threading.Event()              # set once the first watch is running
        self.restarts = 0

    # -- the relevant files -----------------------------------------------------------
    def _compute(self) -> tuple[dict[str, set[int]], set[str], set[str]]:
        index: dict[str, set[int]] = {}
        wanted: set[str] = set()
        for scene_id, files in self.state.files_by_scene().items():
            for f in files:
                for v in _variants(f):
                    index.setdefault(v, set()).add(scene_id)
                wanted.add(os.path.dirname(norm(f)))
        if self.state.mode == "dir":
            wanted.add(norm(self.state.root))
        dirs: set[str] = set()
        missing: set[str] = set()
        for d in wanted:
            if os.path.isdir(d):
                dirs.add(d)
            else:
                missing.add(d)
                dirs.add(_nearest_existing(d))
        return index, dirs, missing

    def refresh(self) -> None:
        """Rebuild the index (after a render); restart watching if the directories changed."""
        index, dirs, missing = self._compute()
        with self._lock:
            self._index = index
            self._missing = missing
            changed = dirs != set(self._dirs)
        if changed:
            self._restart.set()

    # -- events -----------------------------------------------------------------------
    def _is_new_scene(self, path: str) -> bool:
        return (self.state.mode == "dir" and path.endswith(SCENE_SUFFIXES)
                and os.path.dirname(path) == norm(self.state.root)
                and not os.path.basename(path).startswith("."))

    def handle(self, changes) -> list[int]:
        """Turn a batch of ``(change, path)`` into render requests; returns the ids requested."""
        ids: set[int] = set()
        rescan = False
        with self._lock:
            index, missing, watched = self._index, set(self._missing), set(self._dirs)
        known = {norm(s.path) for s in self.state.slots}
        for _change, raw in changes:
            p = norm(raw)
            hit = index.get(p)
            if hit:
                ids |= hit
            elif self._is_new_scene(p) and p not in known and os.path.isfile(p):
                slot = self.state.add_scene(Path(p), name=os.path.basename(p))
                known.add(p)
                ids.add(slot.id)
                rescan = True
            if p in watched or any(m == p or m.startswith(p + os.sep) for m in missing):
                rescan = True           # a watched/wanted folder appeared, vanished or moved
                ids |= {s.id for s in self.state.slots}
        if ids:
            self.request(sorted(ids))
        if rescan:
            self.refresh()
            self._restart.set()
        return sorted(ids)

    def check(self) -> list[int]:
        """The periodic safety net: re-render scenes whose files differ from what the last
        render saw; restart when a watched directory was replaced."""
        busy = self.busy()
        stale = []
        for scene_id, (status, sig) in self.state.signatures().items():
            if status not in ("ok", "error") or scene_id in busy or not sig:
                continue
            now = tuple(file_signature(Path(entry[0])) for entry in sig)
            if now != sig:
                stale.append(scene_id)
        if stale:
            self.request(stale)
        with self._lock:
            dirs = dict(self._dirs)
        if any(_dir_id(d) != ident for d, ident in dirs.items()):
            self._restart.set()
        self.refresh()
        return stale

    # -- the thread -------------------------------------------------------------------
    def stop(self, timeout: float = 5.0) -> None:
        self._stop_ev.set()
        if self.is_alive() and threading.current_thread() is not self:
            self.join(timeout)

    def run(self) -> None:
        import watchfiles
        step = max(1, self.debounce_ms // 2)
        while not self._stop_ev.is_set():
            index, dirs, missing = self._compute()
            with self._lock:
                self._index, self._missing = index, missing
                self._dirs = {d: _dir_id(d) for d in dirs}
            self._restart.clear()
            self.restarts += 1
            try:
                last_check = time.monotonic()
                gen = watchfiles.watch(*sorted(dirs), watch_filter=None, debounce=max(500, self.debounce_ms * 4),
                                       step=step, stop_event=_Either(self._stop_ev, self._restart),
                                       rust_timeout=int(self.poll_s * 1000), yield_on_timeout=True,
                                       raise_interrupt=False, recursive=False,
                                       ignore_permission_denied=True)
                self.ready.set()
                self.check()            # anything that changed while (re)starting
                for changes in gen:
                    if changes:
                        self.handle(changes)
                    if time.monotonic() - last_check >= self.poll_s:
                        last_check = time.monotonic()
                        self.check()
            except Exception as exc:
                self.log(f"ggl watch: file watcher restarting: {type(exc).__name__}: {exc}", error=True)
                self._stop_ev.wait(0.25)
