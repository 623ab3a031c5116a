"""Data collection: channel names → engine sources, and recordings kept in memory and in HDF5.

An HDF5 recording has one resizable dataset per channel (float64, unit in its ``unit`` attribute)
and the period in the file's ``period_s`` attribute; it is written and flushed every ``flush_every``
samples (default 1000: one second at the 1 ms cycle), so a run that is interrupted keeps what was
recorded up to the last flush. Writing less often than every chunk of cycles keeps HDF5's per-write
cost (tens of µs per dataset) out of the twin's real-time factor.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from . import engine as E
from .bits import AXIS_LETTERS

__all__ = ["Recording", "resolve_channels", "channel_unit", "read_recording"]

AXIS_VARIABLES = {"APOS": (E.DC_AXR, E.APOS), "RPOS": (E.DC_AXR, E.RPOS), "FPOS": (E.DC_AXR, E.FPOS),
                  "FVEL": (E.DC_AXR, E.FVEL), "PE": (E.DC_AXR, E.PE), "MST": (E.DC_AXI, E.MST),
                  "FAULT": (E.DC_AXI, E.FAULT)}
SENSOR_CHANNELS = {
    "band_force": (E.SENSOR_FORCE, ["1", "2", "3", "4", "5", "6"], "N"),
    "accel": (E.SENSOR_ACCEL, ["x", "y", "z"], "m/s^2"),
    "pose": (E.SENSOR_POSE, ["x", "y", "z", "a", "b", "c"], None),
    "velocity": (E.SENSOR_VEL, ["vx", "vy", "vz", "wx", "wy", "wz"], None),
}
_CALL = re.compile(r"^\s*([A-Za-z_]+)\s*\(\s*([A-Za-z0-9]+)\s*\)\s*$")
_PREFIXED = re.compile(r"^\s*([XYZTABCD])_([A-Z]+)\s*$")


def _axis(token: str, channel: str) -> int:
    if token.isdigit() and 0 <= int(token) <= 7:
        return int(token)
    if len(token) == 1 and token.upper() in AXIS_LETTERS:
        return AXIS_LETTERS.index(token.upper())
    raise InputError(f"channel {channel!r}: axis {token!r} not known; give 0..7 or a letter of {AXIS_LETTERS}")


def resolve_channels(channels: Sequence[str]) -> NDArray[np.int64]:
    """Engine sources (n, 3) [source, index, column] for channel names; InputError names a bad one."""
    if not channels:
        raise InputError("record: give at least one channel")
    spec = []
    for channel in channels:
        if channel.strip() == "time":
            spec.append((E.DC_TIME, 0, 0))
            continue
        m = _PREFIXED.match(channel)
        name, arg = (m.group(2), m.group(1)) if m else (None, None)
        if m is None:
            m = _CALL.match(channel)
            if m is None:
                raise InputError(f"channel {channel!r} not understood; write e.g. FPOS(0), X_APOS, band_force(1)")
            name, arg = m.group(1), m.group(2)
        if name.upper() in AXIS_VARIABLES:
            source, column = AXIS_VARIABLES[name.upper()]
            spec.append((source, _axis(arg, channel), column))
        elif name in SENSOR_CHANNELS:
            offset, parts, _ = SENSOR_CHANNELS[name]
            if arg not in parts:
                raise InputError(f"channel {channel!r}: {arg!r} not known; allowed: {', '.join(parts)}")
            spec.append((E.DC_SENSOR, offset + parts.index(arg), 0))
        else:
            raise InputError(f"channel {channel!r}: variable {name!r} not known; allowed: time, "
                             f"{', '.join(AXIS_VARIABLES)}, {', '.join(SENSOR_CHANNELS)}")
    return np.array(spec, dtype=np.int64)


def channel_unit(channel: str, motor_axes: Sequence[int] = (0, 1, 2, 4, 5, 6)) -> str:
    """Unit of a channel's values as the twin records them."""
    if channel.strip() == "time":
        return "s"
    m = _PREFIXED.match(channel)
    name, arg = (m.group(2), m.group(1)) if m else _CALL.match(channel).groups()
    if name.upper() in ("MST", "FAULT"):
        return "bits"
    if name.upper() in AXIS_VARIABLES:
        axis = _axis(arg, channel)
        rate = "/s" if name.upper() == "FVEL" else ""
        if name.upper() == "APOS" and axis in (4, 5, 6):
            return "deg" + rate
        return "mm" + rate
    offset, parts, unit = SENSOR_CHANNELS[name]
    if unit:
        return unit
    k = parts.index(arg)
    if name == "pose":
        return "m" if k < 3 else "rad"
    return "m/s" if k < 3 else "rad/s"


class Recording:
    """Samples of named channels, in memory and optionally in an HDF5 file.

    Attributes
    ----------
    channels : list of str
    period : float
        s between samples.
    path : Path or None
    flush_every : int
        Samples between writes to the file.
    """

    def __init__(self, channels: list[str], period: float, path: str | Path | None,
                 on_stop: Callable[["Recording"], None], flush_every: int = 1000):
        if flush_every < 1:
            raise InputError(f"record: flush_every {flush_every} samples; give a whole number ≥ 1")
        self.channels = channels
        self.period = period
        self.path = Path(path) if path is not None else None
        self.flush_every = int(flush_every)
        self._blocks: list[NDArray[np.float64]] = []
        self._unwritten = 0     # samples at the end of _blocks not yet in the file
        self._on_stop = on_stop
        self._file = None
        self.active = True
        if self.path is not None:
            import h5py

            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._file = h5py.File(self.path, "w")
            self._file.attrs["period_s"] = period
            self._file.attrs["channels"] = list(channels)
            self._datasets = []
            for name in channels:
                ds = self._file.create_dataset(name, shape=(0,), maxshape=(None,), dtype="f8", chunks=(4096,))
                ds.attrs["unit"] = channel_unit(name)
                self._datasets.append(ds)
            self._file.flush()

    def append(self, block: NDArray[np.float64]) -> None:
        """Add samples (n_channels, n); write and flush them once ``flush_every`` are waiting."""
        block = np.array(block, dtype=np.float64)
        self._blocks.append(block)
        self._unwritten += block.shape[1]
        if self._unwritten >= self.flush_every:
            self._write()

    def _write(self) -> None:
        """Write the unwritten samples to the file and flush it."""
        if self._file is None or self._unwritten == 0:
            self._unwritten = 0
            return
        waiting, count = [], 0
        for block in reversed(self._blocks):
            if count >= self._unwritten:
                break
            waiting.append(block)
            count += block.shape[1]
        pending = np.concatenate(waiting[::-1], axis=1)[:, -self._unwritten:]
        n = self._datasets[0].shape[0]
        for k, ds in enumerate(self._datasets):
            ds.resize((n + pending.shape[1],))
            ds.write_direct(np.ascontiguousarray(pending[k]), dest_sel=np.s_[n:])
        self._file.flush()
        self._unwritten = 0

    def stop(self) -> None:
        """End data collection and close the file."""
        if not self.active:
            return
        self._on_stop(self)
        self.active = False
        self._write()
        if self._file is not None:
            self._file.close()
            self._file = None

    @property
    def data(self) -> dict[str, NDArray[np.float64]]:
        """Channel name → samples."""
        if not self._blocks:
            return {name: np.zeros(0) for name in self.channels}
        joined = np.concatenate(self._blocks, axis=1)
        return {name: joined[k] for k, name in enumerate(self.channels)}

    def __len__(self) -> int:
        return sum(b.shape[1] for b in self._blocks)

    def __enter__(self) -> "Recording":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def read_recording(path: str | Path) -> tuple[dict[str, NDArray[np.float64]], dict[str, str], float]:
    """Read an HDF5 recording: (channel → samples, channel → unit, period in s)."""
    import h5py

    with h5py.File(path, "r") as f:
        channels = [str(c) for c in f.attrs["channels"]]
        n = min(f[c].shape[0] for c in channels)
        data = {c: f[c][:n] for c in channels}
        units = {c: str(f[c].attrs["unit"]) for c in channels}
        return data, units, float(f.attrs["period_s"])
