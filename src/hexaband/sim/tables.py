"""The twin's motion tables by name: what a client in the same process may read and re-time.

A checked move plays on the twin as one table per axis (position, velocity, acceleration per
controller cycle, in user units) whose cursor the engine advances by one sample a cycle. The
console's feed override re-times those tables; it reaches them only through this view, advertised
as ``Capabilities.motion_tables``, so nothing outside sim/ knows the engine's columns.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..control import codes as B
from . import engine as E

if TYPE_CHECKING:
    from .controller import SimController

__all__ = ["MotionTables"]


class MotionTables:
    """Named access to the motion tables the twin's engine plays.

    Parameters
    ----------
    controller : SimController
        The twin whose tables to read and write; call under its lock, between cycles.
    """

    def __init__(self, controller: "SimController"):
        self._ctl = controller

    @property
    def cycle_time(self) -> float:
        """Controller cycle, s: the time between two samples of a table."""
        return float(self._ctl.cycle_time)

    def playing(self) -> NDArray[np.int64]:
        """Controller axes playing a table now (empty while a halt, kill or fault stop runs)."""
        ctl = self._ctl
        if ctl.glob[E.STOPPING] != 0.0:
            return np.zeros(0, dtype=np.int64)
        return np.flatnonzero(ctl.axi[:, E.ACTIVE] != 0)

    def cursor(self, axis: int) -> float:
        """Sample index the table of ``axis`` has reached (fractional between cycles)."""
        return float(self._ctl.axr[axis, E.CURSOR])

    def length(self, axis: int) -> int:
        """Samples in the table of ``axis``."""
        return int(self._ctl.axi[axis, E.TABLE_LEN])

    def read(self, axes: NDArray[np.int64], n: int) -> NDArray[np.float64]:
        """A copy of the first ``n`` samples of the axes' tables, (len(axes), 3, n): position (mm or deg),
        velocity (per s), acceleration (per s²)."""
        return self._ctl.tables[axes, :, :n].copy()

    def load(self, axes: NDArray[np.int64], played: NDArray[np.float64]) -> None:
        """Start ``played`` (len(axes), 3, n) on the axes from its first sample, as the controller loads a
        table; the last sample holds beyond its end."""
        ctl, n = self._ctl, played.shape[2]
        if n > ctl.tables.shape[2]:
            grown = np.zeros((8, 3, n))
            grown[:, :, :ctl.tables.shape[2]] = ctl.tables
            ctl.tables = grown
        ctl.tables[axes, :, :n] = played
        ctl.tables[axes, :, n:] = played[:, :, -1:]
        ctl.axi[axes, E.TABLE_LEN] = n
        ctl.axr[axes, E.CURSOR] = 0.0
        ctl.axi[axes, E.MST] |= B.MST_MOVE

    def profile_limits(self, axes: NDArray[np.int64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """VEL and ACC of the axes (user units per s and s²)."""
        ctl = self._ctl
        return ctl.axr[axes, E.VEL].copy(), ctl.axr[axes, E.ACC].copy()

    def pose_positions(self) -> NDArray[np.float64]:
        """APOS of the pose axes X Y Z A B C (mm, deg)."""
        ctl = self._ctl
        return ctl.axr[list(B.POSE_AXES), E.APOS].copy()
