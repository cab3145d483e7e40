"""Rolling, bounded, stamp-keyed buffers for decoded inputs."""

from __future__ import annotations

import bisect
from typing import Generic, TypeVar

T = TypeVar("T")


class StampedBuffer(Generic[T]):
    """Items keyed by header stamp (ns), kept sorted, bounded by age and count.

    Items older than ``horizon_ns`` before the newest stamp are evicted, and at most
    ``max_items`` are kept. An item with a stamp already present replaces the old one.
    Out-of-order arrivals are inserted in order.
    """

    def __init__(self, horizon_ns: int, max_items: int):
        if horizon_ns <= 0 or max_items <= 0:
            raise ValueError("horizon_ns and max_items must be positive")
        self.horizon_ns = int(horizon_ns)
        self.max_items = int(max_items)
        self._stamps: list[int] = []
        self._items: list[T] = []

    def __len__(self) -> int:
        return len(self._stamps)

    def clear(self) -> None:
        self._stamps.clear()
        self._items.clear()

    @property
    def latest_stamp_ns(self) -> int | None:
        return self._stamps[-1] if self._stamps else None

    def latest(self) -> T | None:
        return self._items[-1] if self._items else None

    def add(self, stamp_ns: int, item: T) -> None:
        """Insert ``item`` at ``stamp_ns`` and evict what falls out of the bounds."""
        i = bisect.bisect_left(self._stamps, stamp_ns)
        if i < len(self._stamps) and self._stamps[i] == stamp_ns:
            self._items[i] = item
        else:
            self._stamps.insert(i, stamp_ns)
            self._items.insert(i, item)
        cutoff = self._stamps[-1] - self.horizon_ns
        drop = bisect.bisect_left(self._stamps, cutoff)
        drop = max(drop, len(self._stamps) - self.max_items)
        if drop > 0:
            del self._stamps[:drop]
            del self._items[:drop]

    def nearest(self, stamp_ns: int, tolerance_ns: int) -> T | None:
        """The item closest in time to ``stamp_ns`` within ``tolerance_ns``, else None."""
        if not self._stamps:
            return None
        i = bisect.bisect_left(self._stamps, stamp_ns)
        best, best_dt = None, tolerance_ns + 1
        for j in (i - 1, i):
            if 0 <= j < len(self._stamps):
                dt = abs(self._stamps[j] - stamp_ns)
                if dt < best_dt:
                    best, best_dt = self._items[j], dt
        return best

    def bracket(self, stamp_ns: int) -> tuple[tuple[int, T] | None, tuple[int, T] | None]:
        """The last item at or before ``stamp_ns`` and the first after it (either may be None)."""
        i = bisect.bisect_right(self._stamps, stamp_ns)
        before = (self._stamps[i - 1], self._items[i - 1]) if i > 0 else None
        after = (self._stamps[i], self._items[i]) if i < len(self._stamps) else None
        return before, after

    def items(self) -> list[tuple[int, T]]:
        return list(zip(self._stamps, self._items))
