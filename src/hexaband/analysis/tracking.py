"""Tracking figures of a twin recording: true pose against the command, following errors, band forces."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError

__all__ = ["TrackingSummary", "COMMAND_CHANNELS", "TRUE_POSE_CHANNELS", "pose_errors", "summarise_recording"]

# The commanded pose: APOS of the pose axes X Y Z (mm) and A B C (deg).
COMMAND_CHANNELS = ("X_APOS", "Y_APOS", "Z_APOS", "A_APOS", "B_APOS", "C_APOS")
# The twin's true platform pose: m for x y z, rad for a b c.
TRUE_POSE_CHANNELS = ("pose(x)", "pose(y)", "pose(z)", "pose(a)", "pose(b)", "pose(c)")


@dataclass(frozen=True)
class TrackingSummary:
    """Extremes of one recording.

    Attributes
    ----------
    samples : int
        Number of samples.
    duration_s : float
        s from the first to the last sample.
    position_error_max_mm : float
        Largest |true position − commanded position|, mm.
    angle_error_max_deg : float
        Largest |true angle − commanded angle| over a, b and c, deg.
    following_error_max_um : float
        Largest |PE| over the motor axes, µm.
    band_force_min_n, band_force_max_n : float
        Smallest and largest band tension over all bands, N.
    """

    samples: int
    duration_s: float
    position_error_max_mm: float
    angle_error_max_deg: float
    following_error_max_um: float
    band_force_min_n: float
    band_force_max_n: float


def _channel(data: Mapping[str, NDArray[np.float64]], name: str) -> NDArray[np.float64]:
    if name not in data:
        raise InputError(f"recording: channel {name!r} missing; recorded: {', '.join(data)}")
    return np.asarray(data[name], dtype=np.float64)


def pose_errors(data: Mapping[str, NDArray[np.float64]]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """True pose minus commanded pose at each sample.

    Parameters
    ----------
    data : mapping
        Channel → samples with ``X_APOS``..``C_APOS`` (mm, deg) and ``pose(x)``..``pose(c)`` (m, rad).

    Returns
    -------
    position_error : ndarray (n, 3)
        mm, true − command.
    angle_error : ndarray (n, 3)
        deg, true − command, wrapped into [−180, 180).
    """
    command = np.stack([_channel(data, c) for c in COMMAND_CHANNELS], axis=-1)
    true = np.stack([_channel(data, c) for c in TRUE_POSE_CHANNELS], axis=-1)
    position = true[:, :3] * 1e3 - command[:, :3]
    angle = (np.degrees(true[:, 3:]) - command[:, 3:] + 180.0) % 360.0 - 180.0
    return position, angle


def summarise_recording(data: Mapping[str, NDArray[np.float64]],
                        motor_axes: Sequence[int] = (0, 1, 2, 4, 5, 6)) -> TrackingSummary:
    """The extremes of a recording with the demo's channels.

    Parameters
    ----------
    data : mapping
        Channel → samples: ``time`` (s), the pose channels of ``pose_errors``, ``PE(i)`` (mm) for
        each motor axis i and ``band_force(1)``..``band_force(6)`` (N).
    motor_axes : sequence of int
        Controller axes of the six motors (``robot.axes``).
    """
    time = _channel(data, "time")
    if time.size == 0:
        raise InputError("recording: no samples")
    position, angle = pose_errors(data)
    pe = np.stack([_channel(data, f"PE({a})") for a in motor_axes])
    force = np.stack([_channel(data, f"band_force({k})") for k in range(1, 7)])
    return TrackingSummary(
        samples=int(time.size),
        duration_s=float(time[-1] - time[0]),
        position_error_max_mm=float(np.linalg.norm(position, axis=-1).max()),
        angle_error_max_deg=float(np.abs(angle).max()),
        following_error_max_um=float(np.abs(pe).max() * 1e3),
        band_force_min_n=float(force.min()),
        band_force_max_n=float(force.max()),
    )
