"""A reference-counted cache: acquire creates on a miss, release frees at zero (the seed's
resource manager; three.js WebGLPrograms' usedTimes). One instance per resource kind."""

from __future__ import annotations

from collections.abc import Callable, Hashable
from dataclasses import dataclass, field
from typing import Generic, TypeVar

T = TypeVar("T")


@dataclass
class CacheCounters:
    uploads: int = 0     # misses: GPU objects created
    reuses: int = 0      # hits
    releases: int = 0    # GPU objects freed


@dataclass
class RefCache(Generic[T]):
    kind: str
    free: Callable[[T], None]
    counters: CacheCounters = field(default_factory=CacheCounters)
    _items: dict = field(default_factory=dict)     # key -> [object, refcount]

    def acquire(self, key: Hashable, create: Callable[[], T]) -> T:
        entry = self._items.get(key)
        if entry is None:
            entry = [create(), 0]
            self._items[key] = entry
            self.counters.uploads += 1
        else:
            self.counters.reuses += 1
        entry[1] += 1
        return entry[0]

    def release(self, key: Hashable) -> None:
        entry = self._items.get(key)
        if entry is None:
            return
        entry[1] -= 1
        if entry[1] <= 0:
            del self._items[key]
            self.free(entry[0])
            self.counters.releases += 1

    def refcount(self, key: Hashable) -> int:
        entry = self._items.get(key)
        return entry[1] if entry else 0

    def __len__(self) -> int:
        return len(self._items)

    def keys(self):
        return list(self._items)

    def clear(self) -> None:
        for key in list(self._items):
            obj = self._items.pop(key)[0]
            self.free(obj)
            self.counters.releases += 1
