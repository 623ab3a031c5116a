"""ACSPL+ variables in arrays: the storage that interpreted and native compiled code share.

Every scalar variable has a **slot**: a REAL one an element of a float64 array, an INT one an
element of an int64 array. Compiled Python code reads and writes slots through memoryviews
(``G.r[k]``, ``G.i[k]``: a Python float or int, as quick as a dict lookup) and a native BLOCK
function takes the arrays themselves, so the two share the values and nothing is copied per cycle.
INT variables hold 64-bit integers (a real controller's are 32-bit): a larger value is a math error
(``?3043``), never wrapped.
Arrays (``REAL X(3)(4)``) are numpy arrays by name (``G.a``).

A :class:`Slots` table numbers the names; the program buffers' globals share one table, each
compiled program has one for its locals. A slot is reserved when code that uses it is compiled
(a name keeps its slot for good, so that code compiled earlier stays right) and the arrays grow to
the table when a variable is declared, which the buffers do under the twin's lock.
"""

from __future__ import annotations

import threading
from collections.abc import Iterator, MutableMapping
from typing import Any

import numpy as np

__all__ = ["Slots", "Variables"]


class Slots:
    """Slot numbers of scalar variables by (name, kind); kind ``"REAL"`` or ``"INT"``.

    Thread-safe: programs are compiled outside the twin's lock.
    """

    def __init__(self) -> None:
        self._slots: dict[tuple[str, str], int] = {}
        self.counts = {"REAL": 0, "INT": 0}
        self._lock = threading.Lock()

    def slot(self, name: str, kind: str) -> int:
        """The slot of ``name`` as a ``kind`` scalar, reserved on first use."""
        key = (name, kind)
        found = self._slots.get(key)
        if found is not None:
            return found
        with self._lock:
            if key not in self._slots:
                self._slots[key] = self.counts[kind]
                self.counts[kind] += 1
            return self._slots[key]


class Variables(MutableMapping):
    """Declared variables by name on slot arrays: scalars give a Python float or int, arrays the array.

    Parameters
    ----------
    slots : Slots
        The table that numbers the scalars (shared by the programs that use these variables).

    Attributes
    ----------
    real, ints : numpy.ndarray
        The REAL (float64) and INT (int64) slots; replaced by larger ones when declarations need it,
        so compiled code reaches them through this object at each call.
    r, i : memoryview
        The same slots for Python code: ``r[k]`` is a Python float, ``i[k]`` a Python int.
    a : dict[str, numpy.ndarray]
        The declared arrays.
    """

    def __init__(self, slots: Slots | None = None) -> None:
        self.slots = slots if slots is not None else Slots()
        self._scalars: dict[str, tuple[str, int]] = {}      # declared name → (kind, slot)
        self.a: dict[str, np.ndarray] = {}
        self.real = np.zeros(0)
        self.ints = np.zeros(0, dtype=np.int64)
        self.r, self.i = memoryview(self.real), memoryview(self.ints)

    def declare(self, name: str, kind: str, dims: tuple[int, ...]) -> None:
        """Declare ``name`` with value zero; a name already declared keeps its value."""
        if name in self._scalars or name in self.a:
            return
        if dims:
            self.a[name] = np.zeros(dims, dtype=np.int64 if kind == "INT" else np.float64)
            return
        slot = self.slots.slot(name, kind)
        self._grow()
        (self.real if kind == "REAL" else self.ints)[slot] = 0
        self._scalars[name] = (kind, slot)

    def _grow(self) -> None:
        """Arrays as long as the slot table (at least doubling, so that growth is rare)."""
        want_real, want_int = self.slots.counts["REAL"], self.slots.counts["INT"]
        if want_real > len(self.real):
            real = np.zeros(max(want_real, 2 * len(self.real), 16))
            real[:len(self.real)] = self.real
            self.real, self.r = real, memoryview(real)
        if want_int > len(self.ints):
            ints = np.zeros(max(want_int, 2 * len(self.ints), 16), dtype=np.int64)
            ints[:len(self.ints)] = self.ints
            self.ints, self.i = ints, memoryview(ints)

    def __getitem__(self, name: str) -> Any:
        found = self._scalars.get(name)
        if found is None:
            return self.a[name]
        kind, slot = found
        return self.r[slot] if kind == "REAL" else self.i[slot]

    def __setitem__(self, name: str, value: Any) -> None:
        """Assign a declared scalar (cast to its kind) or replace the values of a declared array."""
        found = self._scalars.get(name)
        if found is None:
            self.a[name][...] = value
            return
        kind, slot = found
        if kind == "REAL":
            self.r[slot] = float(value)
        else:
            self.i[slot] = int(value)

    def __delitem__(self, name: str) -> None:
        """Forget a declared name (its slot stays reserved for it)."""
        if self._scalars.pop(name, None) is None:
            del self.a[name]

    def __contains__(self, name: object) -> bool:
        return name in self._scalars or name in self.a

    def __iter__(self) -> Iterator[str]:
        yield from self._scalars
        yield from self.a

    def __len__(self) -> int:
        return len(self._scalars) + len(self.a)
