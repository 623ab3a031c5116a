"""The feed override: 0–150 % of the programmed speed for every running and planned move.

The twin's controller has no override variable of its own, so on the twin the console re-times the
motion tables it plays: each cycle the engine advances a table's cursor by one sample, and a table
resampled along a time warp σ(t) with dσ/dt = ρ plays the same path at ρ times the speed (velocity
ρ·v(σ), acceleration ρ²·a(σ) + ρ̇·v(σ)). A change of override ramps ρ smoothly (half a cosine over
``RAMP_S``) so the motors see no velocity step; 0 % ramps to a standstill on the path and holds the
rest of it (*feed hold*: the axes still count as moving, so a program waits) until the override
rises again. Every table the controller starts — a
console move, a jog, a program step, a terminal ``PTP`` — is picked up at the next state frame and
re-timed from where it has got to; the path itself never changes.

The original (100 %) table of the present move is kept, so repeated changes never compound
resampling errors. A re-timed table is cut at ``MAX_SAMPLES`` and extended from the original while
it plays, so a slow override of a long move does not grow the tables without bound.

Over a link the console cannot rewrite the controller's tables: there the override scales the
profile (velocity ·f, acceleration ·f², jerk ·f³) of the moves the console starts afterwards, which
is what :meth:`FeedOverride.limits` gives.

Above 100 % a move only speeds up as far as every axis stays within its VEL and ACC (the re-timed
profile's peak velocity and acceleration are checked against them) and, for a pose move, as far
as the planner's band-space check (:func:`~hexaband.motion.feasibility.check_motion`: tensions
under the faster accelerations, band and motor speeds, torques) still passes for the rest of the
move at that speed, so the override never drives the robot beyond what a move may do.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..control import codes as B

__all__ = ["FeedOverride", "RAMP_S", "MAX_SAMPLES"]

RAMP_S = 0.15             # s over which a change of override takes effect
MAX_SAMPLES = 120_000     # samples of a re-timed table held at once (it is extended while it plays)
EXTEND_MARGIN = 10_000    # samples before a cut table's end at which it is extended


class _Move:
    """The original table of the move being re-timed and how the played table maps onto it."""

    def __init__(self, axes: NDArray[np.int64], table: NDArray[np.float64]):
        self.axes = axes
        self.table = table                 # (len(axes), 3, n): the move at 100 %
        n = table.shape[2]
        self.sigma = np.arange(n, dtype=np.float64)   # original sample index of each played sample
        self.rho = np.ones(n)              # speed ratio of each played sample
        self.cut = False                   # the played table ends before the original does
        self.written_len = n               # TABLE_LEN of the table playing now
        self.cursor = 0.0                  # the cursor when last seen (a new table starts at 0)

    @property
    def end(self) -> float:
        return float(self.table.shape[2] - 1)


class FeedOverride:
    """The override and, on the twin, the re-timing of the controller's motion tables.

    Parameters
    ----------
    percent : float
        Initial override, %.
    """

    def __init__(self, percent: float = 100.0, robot: Any = None):
        self.robot = robot                 # for the band-space check above 100 % (None: VEL and ACC only)
        self.percent = float(percent)
        self.effective = self.factor       # the ratio the running move plays at (above 1: capped by VEL, ACC)
        self._move: _Move | None = None

    @property
    def factor(self) -> float:
        return self.percent / 100.0

    @property
    def held(self) -> bool:
        """True while a move waits in feed hold (override 0 %)."""
        return self._move is not None and self.factor == 0.0

    def limits(self, ctl: Any) -> dict[str, float] | None:
        """Profile limits of the pose axes scaled by the override (None at 100 %), for a planned move."""
        f = self.factor
        if f == 1.0:
            return None
        x, a = B.POSE_AXES[0], B.POSE_AXES[3]
        out = {}
        for kind, axis in (("translation", x), ("rotation", a)):
            for what, name, power in (("velocity", "VEL", 1), ("acceleration", "ACC", 2), ("jerk", "JERK", 3)):
                out[f"{kind}_{what}"] = float(ctl.variable(name, axis)) * f ** power
        return out

    def set(self, ctl: Any, percent: float, twin: bool) -> None:
        """Take a new override; on the twin re-time the running move at once."""
        self.percent = float(percent)
        self.effective = self.factor
        if twin:
            self.update(ctl, changed=True)

    # ----- the twin's tables ----------------------------------------------------------------------
    def update(self, ctl: Any, changed: bool = False) -> None:
        """Pick up a newly started table, extend a cut one, or re-time after a change (``changed``).

        Call under the controller's lock, between cycles (the console does at every state frame).
        ``ctl`` must advertise ``capabilities.motion_tables``.
        """
        tables = ctl.motion_tables
        active = tables.playing()
        if len(active) == 0:
            self._move = None              # ended, or a halt, kill or fault stops it along the path
            self.effective = self.factor
            return
        cursor = tables.cursor(active[0])
        move = self._move
        ours = (move is not None and np.array_equal(active, move.axes) and cursor >= move.cursor
                and tables.length(active[0]) == move.written_len)
        if not ours:
            if self.factor == 1.0:
                self._move = None          # nothing to re-time
                return
            move = self._move = _Move(active, tables.read(active, tables.length(active[0])))
        move.cursor = cursor
        if changed or not ours or (move.cut and len(move.sigma) - cursor < EXTEND_MARGIN):
            k = np.arange(len(move.sigma))
            self._play(ctl, move, float(np.interp(cursor, k, move.sigma)), float(np.interp(cursor, k, move.rho)))

    def _play(self, ctl: Any, move: _Move, sigma0: float, rho0: float) -> None:
        """Write and start the table that plays the original from sample ``sigma0`` at speed ratio
        ``rho0``, ramping to the override (at 0 %: to a standstill held on the path)."""
        cycle, target = ctl.motion_tables.cycle_time, self.factor
        if target > 1.0:
            target = min(target, self._speed_cap(ctl, move, sigma0))
        self.effective = target
        ramp = max(int(round(RAMP_S / cycle)), 1)
        phase = np.pi * (np.arange(ramp) + 1) / ramp
        rho = rho0 + (target - rho0) * 0.5 * (1.0 - np.cos(phase))
        rate = (target - rho0) * 0.5 * np.pi / (ramp * cycle) * np.sin(phase)      # dρ/dt, 1/s
        sigma = sigma0 + np.concatenate([[0.0], np.cumsum(rho)[:-1]])
        after = sigma[-1] + rho[-1]
        steps = MAX_SAMPLES if target == 0 else min(max(int(math.ceil((move.end - after) / target)), 0), MAX_SAMPLES)
        sigma = np.concatenate([sigma, after + target * np.arange(steps)])
        rho = np.concatenate([rho, np.full(steps, target)])
        rate = np.concatenate([rate, np.zeros(steps)])
        keep = sigma < move.end
        sigma, rho, rate = sigma[keep], rho[keep], rate[keep]
        finished = target > 0 and (len(sigma) == 0 or sigma[-1] + target >= move.end)
        if finished:
            sigma, rho, rate = np.append(sigma, move.end), np.append(rho, target), np.append(rate, 0.0)
        move.cut = not finished
        k = np.arange(move.table.shape[2])
        played = np.empty((len(move.axes), 3, len(sigma)))
        for j in range(len(move.axes)):
            pos, vel, acc = (np.interp(sigma, k, move.table[j, c]) for c in range(3))
            played[j] = pos, rho * vel, rho * rho * acc + rate * vel
        move.sigma, move.rho, move.cursor = sigma, rho, 0.0
        self._load(ctl, move, played)

    def _speed_cap(self, ctl: Any, move: _Move, sigma0: float) -> float:
        """The largest ratio (≥ 1, at most the override) at which the rest of the move keeps every axis
        within its VEL and ACC and, for a pose move, passes the band-space check: above 100 % the
        override speeds up only moves planned below what the robot may do."""
        rest = move.table[:, :, int(sigma0):]
        vel = np.max(np.abs(rest[:, 1]), axis=1, initial=0.0)
        acc = np.max(np.abs(rest[:, 2]), axis=1, initial=0.0)
        vel_limit, acc_limit = ctl.motion_tables.profile_limits(move.axes)
        with np.errstate(divide="ignore"):
            cap = np.minimum(vel_limit / vel, np.sqrt(acc_limit / acc))
        ratio = float(min(max(np.min(cap), 1.0), self.factor))
        if ratio > 1.0 and self.robot is not None and set(move.axes.tolist()) <= set(B.POSE_AXES):
            ratio = max(ratio * self._band_scale(ctl, move, rest, ratio), 1.0)
        return ratio

    def _band_scale(self, ctl: Any, move: _Move, rest: NDArray[np.float64], ratio: float) -> float:
        """``max_scale`` (≤ 1) of the band-space check of the rest of the move played ``ratio`` times faster."""
        from ..motion.feasibility import check_motion

        n = rest.shape[2]
        user = np.tile(ctl.motion_tables.pose_positions(), (3, n, 1))     # pos, vel, acc per pose axis
        user[1:] = 0.0
        for j, axis in enumerate(move.axes):
            k = B.POSE_AXES.index(int(axis))
            user[:, :, k] = rest[j]
        si = np.array([1e-3, 1e-3, 1e-3, np.pi / 180, np.pi / 180, np.pi / 180])
        times = np.arange(n) * ctl.motion_tables.cycle_time / ratio
        verdict = check_motion(self.robot, times, user[0] * si, user[1] * si * ratio, user[2] * si * ratio ** 2,
                               reachability=False)
        return 1.0 if verdict.ok else float(verdict.max_scale)

    @staticmethod
    def _load(ctl: Any, move: _Move, played: NDArray[np.float64]) -> None:
        """The played table into the controller, as it loads one (cursor at its start)."""
        ctl.motion_tables.load(move.axes, played)
        move.written_len = played.shape[2]
