"""Reference-counted caches whose unused objects stay resident, up to a memory budget.

:class:`RefCache` (one per resource kind): ``acquire`` creates on a miss and counts a
reference; ``release`` drops one. An object whose count reaches zero is *idle*: it is not
freed but moves to the :class:`IdleLru`, and acquiring it again is a reuse, not an upload.
The LRU is shared by every cache and the render-target pool of one executor, so one byte
budget covers all of them: when the estimated GPU memory of the idle objects exceeds it, the
least recently used ones are freed first (evictions). A budget of 0 frees an object as soon
as nothing uses it.

Keys of file-backed objects may have a *family* (the file and its version): once a new
version of a file is created, idle objects of its older versions are freed at once (an edited
texture cannot be used again), and one still in use is freed as soon as it goes idle.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Hashable, Iterator
from dataclasses import dataclass, field
from typing import Generic, Protocol, TypeVar

from ..budget import budget_bytes as parse_budget

T = TypeVar("T")

BUDGET_ENV = "GGL_GPU_CACHE_MB"
DEFAULT_BUDGET_MB = 512.0


def budget_bytes(mb: float | None = None) -> int:
    """The idle GPU budget in bytes: ``mb``, else ``GGL_GPU_CACHE_MB``, else the default."""
    return parse_budget(mb, BUDGET_ENV, DEFAULT_BUDGET_MB, "cache budget", "free at once")


class _Evictable(Protocol):
    def _evict(self, key: Hashable) -> None: ...


class IdleLru:
    """The idle objects of one executor, least recently used first, with their estimated bytes."""

    def __init__(self, budget: int = 0):
        self.budget = budget
        self.bytes = 0
        self.evictions = 0
        self._order: OrderedDict[tuple[int, Hashable], tuple[_Evictable, int]] = OrderedDict()

    def add(self, owner: _Evictable, key: Hashable, nbytes: int) -> None:
        """``owner``'s object ``key`` is no longer used (the most recently used idle object)."""
        slot = (id(owner), key)
        old = self._order.pop(slot, None)
        if old is not None:
            self.bytes -= old[1]
        self._order[slot] = (owner, nbytes)
        self.bytes += nbytes

    def remove(self, owner: _Evictable, key: Hashable) -> bool:
        """``key`` is used again (or freed by its owner): no longer idle. False if it was not."""
        entry = self._order.pop((id(owner), key), None)
        if entry is None:
            return False
        self.bytes -= entry[1]
        return True

    def enforce(self, budget: int | None = None) -> int:
        """Evict least recently used first until the idle bytes fit ``budget`` (default: this
        LRU's). Returns how many objects were freed."""
        limit = self.budget if budget is None else budget
        n = 0
        while self._order and self.bytes > limit:
            (_, key), (owner, nbytes) = self._order.popitem(last=False)
            self.bytes -= nbytes
            owner._evict(key)
            n += 1
        self.evictions += n
        return n

    def __len__(self) -> int:
        return len(self._order)


@dataclass
class CacheCounters:
    uploads: int = 0     # misses: GPU objects created
    reuses: int = 0      # hits (in use or idle)
    releases: int = 0    # GPU objects freed (for any reason)
    evictions: int = 0   # of those: idle ones freed by the budget (least recently used first)


@dataclass
class _Entry(Generic[T]):
    obj: T
    refs: int
    nbytes: int


Family = Callable[[Hashable], "tuple[Hashable, Hashable] | None"]


@dataclass(eq=False)
class RefCache(Generic[T]):
    kind: str
    free: Callable[[T], None]
    size: Callable[[Hashable, T], int] = lambda key, obj: 0       # estimated GPU bytes
    lru: IdleLru = field(default_factory=IdleLru)                   # own LRU: budget 0
    family: Family | None = None           # key -> (file, version), or None
    counters: CacheCounters = field(default_factory=CacheCounters)
    _items: dict[Hashable, _Entry[T]] = field(default_factory=dict)
    _latest: dict[Hashable, Hashable] = field(default_factory=dict)   # file -> its newest version

    def acquire(self, key: Hashable, create: Callable[[], T]) -> T:
        entry = self._items.get(key)
        if entry is None:
            obj = create()
            entry = _Entry(obj, 0, int(self.size(key, obj)))
            self._items[key] = entry
            self.counters.uploads += 1
            self._supersede(key)
        else:
            self.counters.reuses += 1
            if entry.refs == 0:
                self.lru.remove(self, key)
        entry.refs += 1
        return entry.obj

    def release(self, key: Hashable) -> None:
        entry = self._items.get(key)
        if entry is None or entry.refs <= 0:
            return
        entry.refs -= 1
        if entry.refs > 0:
            return
        if self._stale(key):
            self._free(key)
            return
        self.lru.add(self, key, entry.nbytes)
        self.lru.enforce()

    # -- superseded file versions ------------------------------------------------------------
    def _family(self, key: Hashable) -> tuple[Hashable, Hashable] | None:
        return self.family(key) if self.family is not None else None

    def _file(self, key: Hashable) -> Hashable | None:
        fam = self._family(key)
        return fam[0] if fam is not None else None

    def _stale(self, key: Hashable) -> bool:
        fam = self._family(key)
        return fam is not None and self._latest.get(fam[0], fam[1]) != fam[1]

    def _supersede(self, key: Hashable) -> None:
        fam = self._family(key)
        if fam is None:
            return
        self._latest[fam[0]] = fam[1]
        for k in [k for k, e in self._items.items() if e.refs == 0 and k != key and self._stale(k)]:
            self.lru.remove(self, k)
            self._free(k)

    # -- freeing ---------------------------------------------------------------------------
    def _free(self, key: Hashable) -> None:
        entry = self._items.pop(key)
        self.free(entry.obj)
        self.counters.releases += 1
        fam = self._family(key)
        if fam is not None and not any(self._file(k) == fam[0] for k in self._items):
            self._latest.pop(fam[0], None)      # nothing of that file is left

    def _evict(self, key: Hashable) -> None:
        """Called by the LRU (the entry is already off its list)."""
        self._free(key)
        self.counters.evictions += 1

    def trim(self) -> int:
        """Free every idle object now; returns how many."""
        idle = self.idle_keys()
        for k in idle:
            self.lru.remove(self, k)
            self._free(k)
        return len(idle)

    def trim_where(self, drop: Callable[[Hashable], bool]) -> int:
        """Free the idle objects whose key ``drop`` accepts now; returns how many."""
        idle = [k for k in self.idle_keys() if drop(k)]
        for k in idle:
            self.lru.remove(self, k)
            self._free(k)
        return len(idle)

    def clear(self) -> None:
        """Free everything, in use or idle."""
        for key in list(self._items):
            self.lru.remove(self, key)
            self._free(key)
        self._latest.clear()

    # -- inspection ------------------------------------------------------------------------
    def refcount(self, key: Hashable) -> int:
        entry = self._items.get(key)
        return entry.refs if entry else 0

    def peek(self, key: Hashable) -> T | None:
        """The object under ``key`` if resident (no reference, no counters)."""
        entry = self._items.get(key)
        return entry.obj if entry else None

    def nbytes(self, key: Hashable) -> int:
        """The estimated bytes of the object under ``key`` (0 if not resident)."""
        entry = self._items.get(key)
        return entry.nbytes if entry else 0

    def is_idle(self, key: Hashable) -> bool:
        entry = self._items.get(key)
        return entry is not None and entry.refs == 0

    def __len__(self) -> int:
        return len(self._items)

    def __iter__(self) -> Iterator[Hashable]:
        return iter(list(self._items))

    def __contains__(self, key: object) -> bool:
        return key in self._items

    def keys(self) -> list:
        return list(self._items)

    def idle_keys(self) -> list:
        return [k for k, e in self._items.items() if e.refs == 0]

    def idle_count(self) -> int:
        return sum(1 for e in self._items.values() if e.refs == 0)

    def bytes(self) -> int:
        return sum(e.nbytes for e in self._items.values())

    def idle_bytes(self) -> int:
        return sum(e.nbytes for e in self._items.values() if e.refs == 0)
