"""From controller state to what the pose positioners show: tool pose in the work frame, settling,
the workspace range of each positioner, the motor record's MSTA word and refusals as alarms.

Positions are the tool frame's pose in the work frame (:mod:`hexaband.console.workframes`):
x y z in mm, a b c in degrees; with the pivot at the platform's reference point and the work frame
at the base frame they are the platform pose itself.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..console.workframes import Session, from_work, to_work
from ..control.state import ControllerState
from ..errors import ControllerRefused, HexabandError, UnreachablePoseError
from ..robot import Robot
from ..robot.rotation import matrix_from_angles
from ..units import pose_from_user

__all__ = ["AXES", "UNITS", "SETTLE_M", "MSTA", "Refusal", "tool_pose", "platform_pose", "settle_error",
           "workspace_ranges", "msta", "refusal_of", "fault_text"]

AXES = ("X", "Y", "Z", "A", "B", "C")
UNITS = ("mm", "mm", "mm", "deg", "deg", "deg")
SETTLE_M = 1e-6          # m: every platform joint and the reference point this close to the target = settled
REACH = (1000.0, 1000.0, 1000.0, 180.0, 180.0, 180.0)   # mm, deg: the farthest a workspace range is searched
BISECTIONS = 24          # halvings of each search: 1000 mm / 2**24 ≈ 0.06 µm, 180° / 2**24 ≈ 1e-5°

# Motor record MSTA bits (motor.h of the EPICS motor module).
MSTA = {"DIRECTION": 0x1, "DONE": 0x2, "PLUS_LS": 0x4, "HOME_LS": 0x8, "POSITION": 0x20, "SLIP_STALL": 0x40,
        "PRESENT": 0x100, "PROBLEM": 0x200, "MOVING": 0x400, "COMM_ERR": 0x1000, "MINUS_LS": 0x2000,
        "HOMED": 0x4000}


class Refusal(HexabandError):
    """A command the IOC or the controller refused: what a client sees as alarm and ``MSG``.

    Parameters
    ----------
    text : str
        The reason, one line.
    status : str
        EPICS alarm status name: ``SOFT`` (outside a limit), ``WRITE`` (the controller refused),
        ``STATE`` (faults or E-stop), ``TIMEOUT`` (did not settle), ``COMM`` (the controller
        could not be read).
    """

    def __init__(self, text: str, status: str = "WRITE"):
        super().__init__(text)
        self.text, self.status = text, status


def tool_pose(pose: NDArray[np.float64], session: Session) -> NDArray[np.float64]:
    """Positioner values [x y z mm, a b c deg] at platform pose ``pose`` (m, rad)."""
    return np.asarray(to_work(np.asarray(pose, dtype=np.float64), session), dtype=np.float64)


def platform_pose(values: NDArray[np.float64], session: Session, near: NDArray[np.float64]) -> NDArray[np.float64]:
    """The platform pose (m, rad) that puts the positioners at ``values`` (mm, deg)."""
    return from_work(pose_from_user(values), session, np.asarray(near, dtype=np.float64))


def settle_error(robot: Robot, pose: NDArray[np.float64], target: NDArray[np.float64]) -> float:
    """Largest distance (m) between where the platform's reference point and ball joints are at
    ``pose`` and where they are at ``target`` (both m, rad): the settling measure."""
    points = np.vstack([np.zeros(3), robot.platform_joints])
    at = pose[:3] + points @ matrix_from_angles(pose[3:]).T
    goal = target[:3] + points @ matrix_from_angles(target[3:]).T
    return float(np.max(np.linalg.norm(at - goal, axis=1)))


def workspace_ranges(robot: Robot, values: NDArray[np.float64], session: Session,
                     near: NDArray[np.float64]) -> NDArray[np.float64]:
    """(6, 2) low and high limit of each positioner (mm, deg): how far it can move from ``values``
    with the other five held before a pose breaks a constraint of :meth:`Robot.check`.

    Each of the twelve directions is bisected to ``BISECTIONS`` halvings of ``REACH``; a start that
    breaks a constraint itself gives an empty range there (low = high = the value).
    """
    values = np.asarray(values, dtype=np.float64)
    sign = np.repeat([-1.0, 1.0], 6)
    index = np.tile(np.arange(6), 2)
    lo, hi = np.zeros(12), np.asarray(REACH * 2, dtype=np.float64)

    def poses(step: NDArray[np.float64]) -> NDArray[np.float64]:
        out = np.empty((12, 6))
        for k in range(12):
            v = values.copy()
            v[index[k]] += sign[k] * step[k]
            out[k] = platform_pose(v, session, near)
        return out

    if not bool(robot.check(platform_pose(values, session, near)).ok):
        return np.stack([values, values], axis=1)
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        ok = np.asarray(robot.check(poses(mid)).ok)
        lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
    return np.stack([values - lo[:6], values + lo[6:]], axis=1)


def msta(done: bool, moving: bool, direction_positive: bool, enabled: bool, homed: bool, problem: bool) -> int:
    """The motor record's MSTA word for one positioner."""
    word = MSTA["PRESENT"]
    for flag, name in ((done, "DONE"), (moving, "MOVING"), (direction_positive, "DIRECTION"),
                       (enabled, "POSITION"), (homed, "HOMED"), (problem, "PROBLEM")):
        if flag:
            word |= MSTA[name]
    return word


def fault_text(state: ControllerState) -> str:
    """The latched faults in one line ('' when none)."""
    return "; ".join(str(f) for f in state.faults)


def refusal_of(exc: BaseException) -> Refusal:
    """A controller's refusal (or an unreachable target) as the alarm and text a client sees."""
    if isinstance(exc, Refusal):
        return exc
    if isinstance(exc, UnreachablePoseError):
        reasons = list(getattr(exc, "reasons", []) or [])
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else "unreachable"
        return Refusal("; ".join([first, *[r for r in reasons if r not in first]]), "SOFT")
    if isinstance(exc, ControllerRefused):
        return Refusal(" ".join(str(exc).split()), "WRITE")
    if isinstance(exc, HexabandError):
        return Refusal(" ".join(str(exc).split()), "WRITE")
    raise exc
