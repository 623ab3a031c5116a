"""Which positioner waits for what: asked values, the coordinated move under way, and when it is done.

A put to a positioner's VAL asks for that coordinate; puts that arrive while a move runs are
queued and go together into the next move (bluesky's ``mv`` of several axes, a ``grid_scan``
step). A positioner's DMOV is 0 from its put until a move that includes its value has ended and
the platform has settled: every platform joint and the reference point within ``SETTLE_M`` of
the target, measured (forward kinematics of the encoders), and still there ``SETTLE_HOLD_S`` later. A move that does not settle within
``settle_timeout_s`` of ending, that ends with faults latched or the motors disabled, ends with a
:class:`~.mapping.Refusal`; a stopped move ends where it stopped, without one (as the motor record's
STOP does).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .mapping import SETTLE_M, Refusal

__all__ = ["MoveTracker", "Outcome", "SETTLE_TIMEOUT_S", "SETTLE_HOLD_S"]

SETTLE_TIMEOUT_S = 5.0    # s after the motion ends that the platform may take to settle (hexaband's choice)
SETTLE_HOLD_S = 0.04      # s the platform must stay within SETTLE_M before it counts as settled


@dataclass
class _Move:
    axes: frozenset[int]
    goal: NDArray[np.float64]        # platform pose, m and rad
    ended_at: float | None = None    # s (monotonic) when the axes were first seen standing still
    within_at: float | None = None   # s (monotonic) since when the platform is within SETTLE_M
    stopped: bool = False


@dataclass(frozen=True)
class Outcome:
    """The end of a move: the positioners now done, and the refusal they report (None: success)."""

    axes: frozenset[int]
    refusal: Refusal | None = None
    retarget: bool = False           # the targets were reset to where the platform stopped


@dataclass
class MoveTracker:
    """Per positioner: the accepted target, the asked value and whether it waits (``pending``).

    Parameters
    ----------
    target : ndarray (6,)
        Positioner values (mm, deg) the platform stands at.
    """

    target: NDArray[np.float64]
    settle_timeout_s: float = SETTLE_TIMEOUT_S
    asked: NDArray[np.float64] = field(init=False)
    pending: set[int] = field(default_factory=set)
    queued: set[int] = field(default_factory=set)
    active: _Move | None = None

    def __post_init__(self) -> None:
        self.target = np.array(self.target, dtype=np.float64)
        self.asked = self.target.copy()

    def ask(self, values: dict[int, float]) -> None:
        """Positioners ``values`` (index → mm or deg) asked for; they wait from now on."""
        for i, v in values.items():
            self.asked[i] = float(v)
            self.pending.add(i)
            self.queued.add(i)

    def next_move(self) -> tuple[NDArray[np.float64], frozenset[int]] | None:
        """The values and positioners of the move to start now, or None (one runs, or none asked)."""
        if self.active is not None or not self.queued:
            return None
        values = self.target.copy()
        axes = frozenset(self.queued)
        for i in axes:
            values[i] = self.asked[i]
        return values, axes

    def started(self, values: NDArray[np.float64], axes: frozenset[int], goal: NDArray[np.float64]) -> None:
        self.target = np.array(values, dtype=np.float64)
        self.queued -= axes
        self.active = _Move(axes, np.asarray(goal, dtype=np.float64))

    def refused(self, axes: frozenset[int], refusal: Refusal) -> Outcome:
        """The move of ``axes`` was refused: they are done, back at their accepted targets."""
        for i in axes:
            self.asked[i] = self.target[i]
        self.queued -= axes
        self.pending -= axes
        return Outcome(axes, refusal)

    def stop(self) -> None:
        """A stop was sent: queued values are dropped; the move ends where the platform stops."""
        self.queued.clear()
        if self.active is not None:
            self.active.stopped = True

    def update(self, moving: bool, error_m: float, faults: str, enabled: bool, now: float,
               here: NDArray[np.float64]) -> Outcome | None:
        """One poll: ``moving`` (any axis), ``error_m`` (settle error to the active goal, m), ``faults``
        (their text, '' when none), ``enabled`` (all six motors), ``now`` (s, monotonic), ``here``
        (the positioners' commanded values, mm and deg). Returns the outcome when the move ends."""
        move = self.active
        if move is None:
            if self.pending and not self.queued:
                # Waiting axes without a move (their move was taken over by a stop): done where they are.
                return self._finish(frozenset(self.pending), None, here)
            return None
        if moving:
            move.ended_at = None
            return None
        if move.ended_at is None:
            move.ended_at = now
        if faults:
            return self._finish(move.axes, Refusal(f"move ended by a fault: {faults}", "STATE"), here)
        if move.stopped:
            return self._finish(move.axes | frozenset(self.pending), None, here)
        if not enabled:
            return self._finish(move.axes, Refusal("move ended with the motors disabled", "STATE"), here)
        if error_m > SETTLE_M:
            move.within_at = None
        elif move.within_at is None:
            move.within_at = now
        if move.within_at is not None and now - move.within_at >= SETTLE_HOLD_S:
            return self._finish(move.axes, None, None)
        if now - move.ended_at > self.settle_timeout_s:
            return self._finish(move.axes, Refusal(
                f"move did not settle within {SETTLE_M * 1e6:g} um of the target in {self.settle_timeout_s:g} s "
                f"(off by {error_m * 1e6:.2f} um)", "TIMEOUT"), None)
        return None

    def _finish(self, axes: frozenset[int], refusal: Refusal | None,
                here: NDArray[np.float64] | None) -> Outcome:
        """End the active move; ``here`` (values where the platform stands) replaces the targets when
        the move ended elsewhere than asked."""
        self.active = None
        retarget = here is not None
        if retarget:
            self.target = np.array(here, dtype=np.float64)
            self.asked = self.target.copy()
            self.queued.clear()
            axes = axes | frozenset(self.pending)
        done = axes - self.queued
        self.pending -= done
        return Outcome(frozenset(done), refusal, retarget)
