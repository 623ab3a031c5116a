"""The controller seen by the IOC: every call under the host's lock, refusals as :class:`Refusal`.

The IOC keeps what the controller does not: the pivot point and the work frame the positioners
are expressed in, the feed override of the moves it starts, and an E-stop latch where the back end
cannot raise its emergency-stop input (over a link the IOC sends ``KILL`` and refuses motion until
faults are cleared; on the twin the input itself latches its ES fault).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..console.host import ControllerHost
from ..console.workframes import Session
from ..control.state import ControllerState
from ..robot import Robot
from .mapping import Refusal, platform_pose, refusal_of, tool_pose, workspace_ranges

__all__ = ["Platform", "Snapshot", "OVERRIDE_RANGE"]

OVERRIDE_RANGE = (1.0, 150.0)    # % of the programmed speed a move started from the IOC may run at


@dataclass(frozen=True)
class Snapshot:
    """What one poll reads: the controller state and the flags beside it."""

    state: ControllerState
    homed: bool
    estop: bool


class Platform:
    """Moves, stops and settings of the six pose axes for the IOC.

    Parameters
    ----------
    host : ControllerHost
        The controller and its lock (``hexaband.console.host.open_host``).
    robot : Robot
    """

    def __init__(self, host: ControllerHost, robot: Robot):
        self.host, self.robot = host, robot
        self.session = Session()
        self.override_percent = 100.0
        self._estop = False       # the IOC's own latch, used where the E-stop input cannot be raised
        with host.locked():
            ctl = host.controller
            axes = [int(a) for a in ctl.pose_axes]
            # The controller's profile of the pose axes: the most VELO and acceleration may ask.
            self.vmax = np.array([float(ctl.variable("VEL", a)) for a in axes])
            self.amax = np.array([float(ctl.variable("ACC", a)) for a in axes])
            self.jmax = np.array([float(ctl.variable("JERK", a)) for a in axes])

    @property
    def ctl(self) -> Any:
        return self.host.controller

    def snapshot(self) -> Snapshot:
        with self.host.locked():
            state = self.ctl.state()
            homed = bool(self.ctl.homed)
        if any("ES" in f.names for f in state.faults):
            self._estop = True
        return Snapshot(state, homed, self._estop)

    def values(self, pose: NDArray[np.float64]) -> NDArray[np.float64]:
        """Positioner values (mm, deg) at platform pose ``pose`` (m, rad)."""
        return tool_pose(pose, self.session)

    def ranges(self, values: NDArray[np.float64], near: NDArray[np.float64]) -> NDArray[np.float64]:
        """(6, 2) workspace limits of the positioners about ``values`` (mm, deg)."""
        return workspace_ranges(self.robot, values, self.session, near)

    def profile(self, axes: frozenset[int], velo: NDArray[np.float64], accl_s: NDArray[np.float64]) -> dict[str, float]:
        """The move's profile limits (user units) from the moving positioners' VELO and ACCL, scaled
        by the feed override (velocity ·f, acceleration ·f², jerk ·f³) and capped at the controller's
        VEL, ACC and JERK of the pose axes."""
        f = self.override_percent / 100.0
        out: dict[str, float] = {}
        for kind, group in (("translation", (0, 1, 2)), ("rotation", (3, 4, 5))):
            moving = [i for i in group if i in axes] or [group[0]]
            v = min(float(velo[i]) for i in moving) * f
            a = min(float(velo[i] / accl_s[i]) for i in moving) * f * f
            i0 = group[0]
            out[f"{kind}_velocity"] = min(v, float(self.vmax[i0]))
            out[f"{kind}_acceleration"] = min(a, float(self.amax[i0]))
            out[f"{kind}_jerk"] = float(self.jmax[i0]) * min(f, 1.0) ** 3
        return out

    def move(self, values: NDArray[np.float64], limits: dict[str, float]) -> NDArray[np.float64]:
        """Start the coordinated move that puts the positioners at ``values`` (mm, deg); returns the
        target platform pose (m, rad). Raises :class:`Refusal` with the reason; nothing moves then."""
        if self._estop:
            raise Refusal("move refused: emergency stop latched; clear faults (CLEAR) and enable (ENABLE) first",
                          "STATE")
        try:
            with self.host.locked():
                near = np.asarray(self.ctl.state().pose_command, dtype=np.float64)
                pose = platform_pose(np.asarray(values, dtype=np.float64), self.session, near)
                self.ctl.move_to(pose, limits=limits)
        except Exception as exc:     # noqa: BLE001 - refusal_of re-raises what is not a refusal
            raise refusal_of(exc) from None
        return pose

    def halt(self) -> None:
        with self.host.locked():
            self.ctl.halt()

    def estop(self) -> None:
        """Raise the E-stop input where the back end can, else KILL all axes; both latch."""
        with self.host.locked():
            if "estop" in self.ctl.capabilities.fault_injection:
                self.ctl.inject_fault("estop")
            else:
                self.ctl.kill()
        self._estop = True

    def clear_faults(self) -> None:
        with self.host.locked():
            self.ctl.clear_faults()
            faults = self.ctl.faults
        self._estop = any("ES" in f.names for f in faults)

    def enable(self, on: bool) -> None:
        """Enable (or disable, with a controlled stop) the six motors; Refusal with the reason."""
        if on and self._estop:
            raise Refusal("enable refused: emergency stop latched; clear faults (CLEAR) first", "STATE")
        try:
            with self.host.locked():
                self.ctl.enable() if on else self.ctl.disable()
        except Exception as exc:     # noqa: BLE001
            raise refusal_of(exc) from None

    def set_override(self, percent: float) -> None:
        lo, hi = OVERRIDE_RANGE
        if not lo <= percent <= hi:
            raise Refusal(f"OVERRIDE {percent:g} %: give {lo:g}..{hi:g} % (it applies to the moves started "
                          "from then on)", "SOFT")
        self.override_percent = float(percent)

    def set_frames(self, pivot_mm: list[float] | None = None, work_mm_deg: list[float] | None = None) -> None:
        """Take a new pivot point (platform frame, mm) or work frame (base frame, mm and deg)."""
        for name, given, size in (("PIVOT", pivot_mm, 3), ("WORK", work_mm_deg, 6)):
            if given is not None and (len(given) != size or not np.all(np.isfinite(given))):
                raise Refusal(f"{name}: give {size} finite numbers, got {list(given)}", "SOFT")
        with self.host.locked():
            moving = bool(self.ctl.moving)
        if moving:
            raise Refusal("PIVOT/WORK refused: the platform is moving", "STATE")
        if pivot_mm is not None:
            self.session.pivot_mm = [float(v) for v in pivot_mm]
        if work_mm_deg is not None:
            self.session.work_mm_deg = [float(v) for v in work_mm_deg]
