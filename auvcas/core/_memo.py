"""Process-wide memo tables behind one helper, keyed on values, bounded, and clearable.

Every module-level cache of the package (CasADi graphs, compiled libraries, designs)
is a :class:`Memo` registered here, so :func:`clear_caches` empties them all and none
grows without bound.  Keys must be hashable *values* (numbers, strings, tuples, frozen
dataclasses), never ``id()`` of an object.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Any, Generic, TypeVar

__all__ = ["Memo", "clear_caches"]

V = TypeVar("V")
_REGISTRY: list[Memo[Any]] = []


class Memo(Generic[V]):
    """A bounded, thread-safe least-recently-used table ``key -> value``.

    Parameters
    ----------
    name : str
        What it holds (for :func:`clear_caches` reports).
    maxsize : int
        Entries kept; the least recently used is dropped beyond it.
    """

    def __init__(self, name: str, maxsize: int = 64) -> None:
        self.name = name
        self.maxsize = maxsize
        self._data: OrderedDict[Hashable, V] = OrderedDict()
        self._lock = threading.RLock()
        _REGISTRY.append(self)

    def get(self, key: Hashable, make: Callable[[], V]) -> V:
        """The value of ``key``, made by ``make()`` (outside the lock) on a miss."""
        with self._lock:
            if key in self._data:
                self._data.move_to_end(key)
                return self._data[key]
        value = make()
        with self._lock:
            if key in self._data:  # another thread made it meanwhile: keep the first
                return self._data[key]
            self._data[key] = value
            while len(self._data) > self.maxsize:
                self._data.popitem(last=False)
        return value

    def __len__(self) -> int:
        return len(self._data)

    def clear(self) -> None:
        """Drop every entry."""
        with self._lock:
            self._data.clear()


def clear_caches() -> dict[str, int]:
    """Empty every registered memo table; returns ``{name: entries dropped}``."""
    out = {}
    for m in _REGISTRY:
        out[m.name] = len(m)
        m.clear()
    return out
