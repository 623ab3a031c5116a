"""Tracking figures of a twin recording: true pose against the command, following errors, band forces."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..io.recording import COMMAND_CHANNELS, TRUE_POSE_CHANNELS, channel, pose_errors

__all__ = ["TrackingSummary", "COMMAND_CHANNELS", "TRUE_POSE_CHANNELS", "pose_errors", "summarise_recording"]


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
    time = channel(data, "time")
    if time.size == 0:
        raise InputError("recording: no samples")
    position, angle = pose_errors(data)
    pe = np.stack([channel(data, f"PE({a})") for a in motor_axes])
    force = np.stack([channel(data, f"band_force({k})") for k in range(1, 7)])
    return TrackingSummary(
        samples=int(time.size),
        duration_s=float(time[-1] - time[0]),
        position_error_max_mm=float(np.linalg.norm(position, axis=-1).max()),
        angle_error_max_deg=float(np.abs(angle).max()),
        following_error_max_um=float(np.abs(pe).max() * 1e3),
        band_force_min_n=float(force.min()),
        band_force_max_n=float(force.max()),
    )
