"""The checked PTP plans of a twin, kept for the same move asked again.

A PTP's plan is a function of its inputs alone: where the axes start, where they go, the profile
limits, the pose of the other pose axes and whether the pose drives the motors (the robot and the
cycle are the controller's own). From them follow the jerk-limited profile, its band-space check at
every cycle, the time scaling that check chose and the reachability of the straight line. A twin
that moves back and forth between the same poses (a pick-and-place cycle, a test that repeats its
move) asks for the same plans again; ``PlanCache`` hands back what was worked out the first time
instead of planning and checking it afresh.

Only what passed is kept (a refusal is worked out again, and raises, every time). The key is every
input bit for bit, so a hit is the very plan the check would give; the kept arrays are read-only.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Any

import numpy as np

__all__ = ["PlanCache", "PLAN_CACHE_ENTRIES", "PLAN_CACHE_MAX_SAMPLES", "arrays_in"]

PLAN_CACHE_ENTRIES = 32             # plans and lines kept, least recently used dropped first
PLAN_CACHE_MAX_SAMPLES = 20_000     # profiles longer than this (20 s at 1 kHz, a long jog) are not kept


class PlanCache:
    """A small least-recently-used store of checked plans, keyed by their inputs (``key``)."""

    def __init__(self, entries: int = PLAN_CACHE_ENTRIES):
        self._entries = entries
        self._items: OrderedDict[bytes, Any] = OrderedDict()

    @staticmethod
    def key(kind: str, *parts: Any) -> bytes:
        """The key of a plan of ``kind`` from its inputs (arrays, numbers, sequences), bit for bit."""
        chunks = [kind.encode()]
        for part in parts:
            array = np.ascontiguousarray(part, dtype=np.float64)
            chunks += [len(array.shape).to_bytes(1, "little"), np.asarray(array.shape, dtype=np.int64).tobytes(),
                       array.tobytes()]
        return b"\0".join(chunks)

    def values(self) -> list[Any]:
        """The kept values, least recently used first."""
        return list(self._items.values())

    def get(self, key: bytes) -> Any:
        """The kept value, or None."""
        value = self._items.get(key)
        if value is not None:
            self._items.move_to_end(key)
        return value

    def put(self, key: bytes, value: Any, samples: int = 0) -> None:
        """Keep ``value`` (its arrays made read-only) unless it holds more than PLAN_CACHE_MAX_SAMPLES samples."""
        if samples > PLAN_CACHE_MAX_SAMPLES:
            return
        for array in arrays_in(value):
            array.setflags(write=False)
        self._items[key] = value
        self._items.move_to_end(key)
        while len(self._items) > self._entries:
            self._items.popitem(last=False)

    def __len__(self) -> int:
        return len(self._items)


def arrays_in(value: Any) -> list[np.ndarray]:
    """The arrays a kept value holds: itself, a tuple's items, an object's fields, at any depth."""
    if isinstance(value, np.ndarray):
        return [value]
    if isinstance(value, tuple):
        return [a for item in value for a in arrays_in(item)]
    return [a for item in getattr(value, "__dict__", {}).values() for a in arrays_in(item)]
