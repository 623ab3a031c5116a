"""The channel layout of a twin recording and the pose error it carries (true pose against command)."""

from __future__ import annotations

from typing import Mapping

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError

__all__ = ["COMMAND_CHANNELS", "TRUE_POSE_CHANNELS", "channel", "pose_errors"]

# The commanded pose: APOS of the pose axes X Y Z (mm) and A B C (deg).
COMMAND_CHANNELS = ("X_APOS", "Y_APOS", "Z_APOS", "A_APOS", "B_APOS", "C_APOS")
# The twin's true platform pose: m for x y z, rad for a b c.
TRUE_POSE_CHANNELS = ("pose(x)", "pose(y)", "pose(z)", "pose(a)", "pose(b)", "pose(c)")


def channel(data: Mapping[str, NDArray[np.float64]], name: str) -> NDArray[np.float64]:
    """One channel of a recording as float64, or InputError naming the channels recorded."""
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
    command = np.stack([channel(data, c) for c in COMMAND_CHANNELS], axis=-1)
    true = np.stack([channel(data, c) for c in TRUE_POSE_CHANNELS], axis=-1)
    position = true[:, :3] * 1e3 - command[:, :3]
    angle = (np.degrees(true[:, 3:]) - command[:, 3:] + 180.0) % 360.0 - 180.0
    return position, angle
