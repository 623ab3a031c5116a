"""What a controller reports: the state snapshot and its faults (SI units)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = ["ControllerState", "Fault"]


@dataclass(frozen=True)
class Fault:
    """A latched fault on one axis.

    Attributes
    ----------
    axis : int
        Controller axis 0..7.
    band : int or None
        Band 1..6 driven by that axis, None for an axis without a motor.
    names : list of str
        FAULT bits set, by name (``CPE``, ``DRIVE``, ``BAND_SLACK``, ...).
    code : int
        MERR code (0 when none was stored).
    text : str
        What the code means.
    """

    axis: int
    band: int | None
    names: list[str]
    code: int
    text: str

    def __str__(self) -> str:
        where = f"axis {self.axis}" + (f" (band {self.band})" if self.band else "")
        return f"{where}: {', '.join(self.names)} (MERR {self.code}: {self.text})"


@dataclass(frozen=True)
class ControllerState:
    """A snapshot of the controller and robot.

    Attributes
    ----------
    time : float
        s of controller time.
    pose_command : ndarray (6,)
        Commanded pose (APOS of the pose axes X Y Z A B C), m and rad.
    pose_feedback : ndarray (6,)
        Pose from forward kinematics of the encoders (full band model), m and rad.
    motor_lengths_command, motor_lengths_feedback : ndarray (6,)
        RPOS and FPOS of each band's motor axis, m.
    following_error : ndarray (6,)
        PE of each band's motor axis, m.
    motor_counts : ndarray of int (6,)
        Encoder counts.
    band_lengths : ndarray (6,)
        Free band lengths at the feedback pose, m.
    band_force : ndarray (6,)
        Measured band tensions, N.
    enabled : ndarray of bool (6,)
        Motor enabled (brake released).
    moving : bool
        Any axis in motion.
    faults : list of Fault
        Latched faults; empty when none.
    pose_true : ndarray (6,) or None
        The twin's true platform pose (its displacement sensors), m and rad; None on hardware.
    temperature : float or None
        °C, what the controller's temperature channel reads (the twin's sensor, with its noise and
        lag); None where the robot has no temperature channel.
    """

    time: float
    pose_command: NDArray[np.float64]
    pose_feedback: NDArray[np.float64]
    motor_lengths_command: NDArray[np.float64]
    motor_lengths_feedback: NDArray[np.float64]
    following_error: NDArray[np.float64]
    motor_counts: NDArray[np.int64]
    band_lengths: NDArray[np.float64]
    band_force: NDArray[np.float64]
    enabled: NDArray[np.bool_]
    moving: bool
    faults: list[Fault] = field(default_factory=list)
    pose_true: NDArray[np.float64] | None = None
    temperature: float | None = None
