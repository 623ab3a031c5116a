"""The twin's data collection: channel names (:mod:`hexaband.control.channels`) → engine sources.

The recordings themselves (memory and HDF5) are :class:`hexaband.control.recording.Recording`;
writing less often than every chunk of cycles keeps HDF5's per-write cost (tens of µs per dataset)
out of the twin's real-time factor.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from ..control.channels import parse_channel
from ..control.recording import Recording, channel_unit, read_recording
from ..errors import InputError
from . import engine as E

__all__ = ["Recording", "resolve_channels", "channel_unit", "read_recording"]

AXIS_VARIABLES = {"APOS": (E.DC_AXR, E.APOS), "RPOS": (E.DC_AXR, E.RPOS), "FPOS": (E.DC_AXR, E.FPOS),
                  "FVEL": (E.DC_AXR, E.FVEL), "PE": (E.DC_AXR, E.PE), "MST": (E.DC_AXI, E.MST),
                  "FAULT": (E.DC_AXI, E.FAULT)}
SENSOR_OFFSETS = {"band_force": E.SENSOR_FORCE, "accel": E.SENSOR_ACCEL, "pose": E.SENSOR_POSE,
                  "velocity": E.SENSOR_VEL, "temperature": E.SENSOR_TEMPERATURE}


def resolve_channels(channels: Sequence[str]) -> NDArray[np.int64]:
    """Engine sources (n, 3) [source, index, column] for channel names; InputError names a bad one."""
    if not channels:
        raise InputError("record: give at least one channel")
    spec = []
    for channel in channels:
        family, index = parse_channel(channel)
        if family == "time":
            spec.append((E.DC_TIME, 0, 0))
        elif family in AXIS_VARIABLES:
            source, column = AXIS_VARIABLES[family]
            spec.append((source, index, column))
        else:
            spec.append((E.DC_SENSOR, SENSOR_OFFSETS[family] + index, 0))
    return np.array(spec, dtype=np.int64)
