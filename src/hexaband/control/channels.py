"""Recording channel names: what a name means, independent of the back end that records it.

``time``; axis variables ``APOS(i)``, ``RPOS(i)``, ``FPOS(i)``, ``FVEL(i)``, ``PE(i)``, ``MST(i)``,
``FAULT(i)`` for axes i = 0..7 (or a letter: ``FPOS(X)``, ``X_FPOS``); the twin's sensors
``band_force(1..6)``, ``accel(x|y|z)``, ``pose(x|y|z|a|b|c)``, ``velocity(vx|…|wz)`` and the
temperature channel ``temperature(1)`` (°C, the sensor an analog input carries).
"""

from __future__ import annotations

import re
from functools import lru_cache
from typing import NamedTuple

from ..errors import InputError
from .codes import AXIS_LETTERS

__all__ = ["Channel", "parse_channel", "AXIS_CHANNELS", "SENSOR_CHANNELS"]

AXIS_CHANNELS = ("APOS", "RPOS", "FPOS", "FVEL", "PE", "MST", "FAULT")
SENSOR_CHANNELS = {"band_force": ("1", "2", "3", "4", "5", "6"), "accel": ("x", "y", "z"),
                   "pose": ("x", "y", "z", "a", "b", "c"), "velocity": ("vx", "vy", "vz", "wx", "wy", "wz"),
                   "temperature": ("1",)}
_CALL = re.compile(r"^\s*([A-Za-z_]+)\s*\(\s*([A-Za-z0-9]+)\s*\)\s*$")
_PREFIXED = re.compile(r"^\s*([XYZTABCD])_([A-Z]+)\s*$")


class Channel(NamedTuple):
    """A parsed channel: ``family`` (``time``, an axis variable, or a sensor name) and its ``index``
    (axis 0..7, or the position of the part in the sensor's list)."""

    family: str
    index: int


def _axis(token: str, channel: str) -> int:
    if token.isdigit() and 0 <= int(token) <= 7:
        return int(token)
    if len(token) == 1 and token.upper() in AXIS_LETTERS:
        return AXIS_LETTERS.index(token.upper())
    raise InputError(f"channel {channel!r}: axis {token!r} not known; give 0..7 or a letter of {AXIS_LETTERS}")


def parse_channel(channel: str) -> Channel:
    """What a channel name means; InputError names a name that is not a channel."""
    if not isinstance(channel, str):
        raise InputError(f"channel {channel!r}: give a name such as FPOS(0), X_APOS, band_force(1)")
    return _parse(channel)


# A recording names the same few dozen channels each time it starts: their meanings are kept
# (a refused name raises each time, lru_cache keeps no exception).
@lru_cache(maxsize=1024)
def _parse(channel: str) -> Channel:
    if channel.strip() == "time":
        return Channel("time", 0)
    m = _PREFIXED.match(channel)
    name, arg = (m.group(2), m.group(1)) if m else (None, None)
    if m is None:
        m = _CALL.match(channel)
        if m is None:
            raise InputError(f"channel {channel!r} not understood; write e.g. FPOS(0), X_APOS, band_force(1)")
        name, arg = m.group(1), m.group(2)
    if name.upper() in AXIS_CHANNELS:
        return Channel(name.upper(), _axis(arg, channel))
    if name in SENSOR_CHANNELS:
        parts = SENSOR_CHANNELS[name]
        if arg not in parts:
            raise InputError(f"channel {channel!r}: {arg!r} not known; allowed: {', '.join(parts)}")
        return Channel(name, parts.index(arg))
    raise InputError(f"channel {channel!r}: variable {name!r} not known; allowed: time, "
                     f"{', '.join(AXIS_CHANNELS)}, {', '.join(SENSOR_CHANNELS)}")
