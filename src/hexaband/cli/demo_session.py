"""The scripted twin session behind `hexaband demo`: enable, home, pose moves, a circle, all recorded."""

from __future__ import annotations

import time as wallclock
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from ..errors import UnreachablePoseError
from ..robot import Robot
from ..motion import PoseLimits, circle, plan_curve
from ..sim.controller import SimController
from ..sim.settings import TRANSLATION_PROFILE

__all__ = ["CIRCLE_RADIUS", "SessionResult", "circle_path", "demo_channels", "demo_moves", "run_session"]

CIRCLE_RADIUS = 0.035                                     # m
CIRCLE_SPEED = 0.8 * TRANSLATION_PROFILE["VEL"] * 1e-3    # m/s: 80 % of the pose axes' VEL (mm/s)


def demo_channels(motor_axes: Sequence[int]) -> list[str]:
    """The channels the demo records: time, commanded and true pose, PE and FPOS of the motors, forces, accel."""
    return (["time"] + [f"{a}_APOS" for a in "XYZABC"] + [f"pose({c})" for c in "xyzabc"]
            + [f"PE({a})" for a in motor_axes] + [f"FPOS({a})" for a in motor_axes]
            + [f"band_force({k})" for k in range(1, 7)] + [f"accel({c})" for c in "xyz"])


def circle_path(robot: Robot, cycle_time: float) -> NDArray[np.float64]:
    """The demo's circle: CIRCLE_RADIUS around home in the base xy plane at CIRCLE_SPEED, from and to rest,
    planned and checked in band space by ``plan_curve``; poses (n, 6), m and rad, one per cycle.

    Raises
    ------
    InfeasibleMotionError
        If the robot cannot follow it even slowed down.
    """
    plan = plan_curve(robot, circle(robot.home_pose, CIRCLE_RADIUS), PoseLimits(translation_velocity=CIRCLE_SPEED),
                      cycle_time=cycle_time)
    return plan.require("demo circle").poses


def demo_moves(home: NDArray[np.float64]) -> list[tuple[str, NDArray[np.float64]]]:
    """Named PTP targets (m, rad): ±40 mm in x and y, z +60 mm, ±20° about each axis, home between."""
    deg = np.radians
    offsets = [("x +40 mm", [0.04, 0, 0, 0, 0, 0]), ("x -40 mm", [-0.04, 0, 0, 0, 0, 0]),
               ("y +40 mm", [0, 0.04, 0, 0, 0, 0]), ("y -40 mm", [0, -0.04, 0, 0, 0, 0]),
               ("home", [0] * 6), ("z +60 mm", [0, 0, 0.06, 0, 0, 0]), ("home", [0] * 6),
               ("a +20 deg", [0, 0, 0, deg(20), 0, 0]), ("a -20 deg", [0, 0, 0, deg(-20), 0, 0]), ("home", [0] * 6),
               ("b +20 deg", [0, 0, 0, 0, deg(20), 0]), ("b -20 deg", [0, 0, 0, 0, deg(-20), 0]), ("home", [0] * 6),
               ("c +20 deg", [0, 0, 0, 0, 0, deg(20)]), ("c -20 deg", [0, 0, 0, 0, 0, deg(-20)]), ("home", [0] * 6)]
    return [(name, home + np.array(offset, dtype=np.float64)) for name, offset in offsets]


@dataclass
class SessionResult:
    """What a demo session did.

    Attributes
    ----------
    data : dict
        Channel → samples of the whole session (units as the twin records them).
    recording : Path
        The HDF5 file of the same samples.
    steps : list of str
        Steps completed, in order.
    skipped : list of str
        Steps refused as unreachable, with the reason.
    faults : list of str
        Latched faults at the end, one per faulted axis.
    simulated_s, wall_s : float
        s of controller time and of wall-clock time from enable to the end of the last step.
    circle_samples : int
        Poses in the circle's ``move_along`` path.
    """

    data: dict[str, NDArray[np.float64]]
    recording: Path
    steps: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    faults: list[str] = field(default_factory=list)
    simulated_s: float = 0.0
    wall_s: float = 0.0
    circle_samples: int = 0


def _move(ctl: SimController, name: str, pose: NDArray[np.float64], result: SessionResult) -> bool:
    """PTP to a checked target and wait; False if refused as unreachable (the step is listed as skipped)."""
    verdict = ctl.robot.check(pose)
    if not verdict.ok:
        result.skipped.append(f"{name}: " + "; ".join(verdict.reasons()))
        return False
    try:
        ctl.move_to(pose)
    except UnreachablePoseError as exc:
        result.skipped.append(f"{name}: {exc}")
        return False
    ctl.wait()
    result.steps.append(name)
    return True


def _circle(ctl: SimController, result: SessionResult) -> None:
    """Move to the circle's start, follow the circle around home with move_along, return home."""
    home = ctl.robot.home_pose
    name = f"circle r = {CIRCLE_RADIUS * 1e3:g} mm"
    try:
        path = circle_path(ctl.robot, ctl.cycle_time)
    except UnreachablePoseError as exc:
        result.skipped.append(f"{name}: {exc}")
        return
    if not _move(ctl, "circle start", path[0], result) or ctl.faults:
        return
    ctl.move_along(path)
    ctl.wait()
    result.steps.append(name)
    result.circle_samples = len(path)
    if not ctl.faults:
        _move(ctl, "home", home, result)


def run_session(ctl: SimController, recording_path: str | Path) -> SessionResult:
    """Enable, home, the moves of ``demo_moves`` and the circle on ``ctl``, recorded every cycle.

    Stops at the first latched fault. Unreachable steps are skipped and listed.
    """
    recording_path = Path(recording_path)
    recording = ctl.record(demo_channels(ctl.robot.axes), path=recording_path)
    result = SessionResult(data={}, recording=recording_path)
    sim_start, wall_start = ctl.time, wallclock.perf_counter()
    try:
        ctl.enable()
        ctl.home()
        result.steps.append("home")
        for name, pose in demo_moves(ctl.robot.home_pose):
            if ctl.faults:
                break
            _move(ctl, name, pose, result)
        if not ctl.faults:
            _circle(ctl, result)
    finally:
        result.wall_s = wallclock.perf_counter() - wall_start
        result.simulated_s = ctl.time - sim_start
        recording.stop()
    result.data = recording.data
    result.faults = [str(f) for f in ctl.faults]
    return result
