"""A recording: samples of named channels, in memory and optionally in an HDF5 file, whichever back
end collected them.

An HDF5 recording has one resizable dataset per channel (float64, unit in its ``unit`` attribute)
and the period in the file's ``period_s`` attribute; it is written and flushed every ``flush_every``
samples (default 1000: one second at the 1 ms cycle), so a run that is interrupted keeps what was
recorded up to the last flush.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from .channels import SENSOR_CHANNELS, parse_channel

__all__ = ["Recording", "read_recording", "channel_unit"]

_SENSOR_UNITS = {"band_force": ("N", "N"), "accel": ("m/s^2", "m/s^2"), "pose": ("m", "rad"),
                 "velocity": ("m/s", "rad/s"), "temperature": ("degC", "degC")}


def channel_unit(channel: str, rotation_axes: tuple[int, ...] = (4, 5, 6)) -> str:
    """Unit of a channel's values as recorded: user units (mm, deg) for axis variables, SI for sensors."""
    family, index = parse_channel(channel)
    if family == "time":
        return "s"
    if family in ("MST", "FAULT"):
        return "bits"
    if family in SENSOR_CHANNELS:
        translation, rotation = _SENSOR_UNITS[family]
        return translation if family in ("band_force", "temperature") or index < 3 else rotation
    rate = "/s" if family == "FVEL" else ""
    return ("deg" if family == "APOS" and index in rotation_axes else "mm") + rate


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
    capacity : int or None
        Samples kept at most; later ones are dropped (None: no limit).
    """

    def __init__(self, channels: list[str], period: float, path: str | Path | None,
                 on_stop: Callable[["Recording"], None], flush_every: int = 1000, capacity: int | None = None):
        if isinstance(flush_every, bool) or not float(flush_every).is_integer() or flush_every < 1:
            raise InputError(f"record: flush_every {flush_every} samples; give a whole number ≥ 1")
        if capacity is not None and (isinstance(capacity, bool) or not float(capacity).is_integer()
                                     or not 1 <= capacity <= 100_000_000):
            raise InputError(f"record: capacity {capacity} samples; give a whole number 1..100000000 or None")
        self.capacity = None if capacity is None else int(capacity)
        repeated = sorted({name for name in channels if list(channels).count(name) > 1})
        if repeated:
            raise InputError(f"record: channels {repeated} given more than once; name each channel once")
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
            self._datasets = _create_channels(self._file, channels)
            self._file.flush()

    def append(self, block: NDArray[np.float64]) -> None:
        """Add samples (n_channels, n); write and flush them once ``flush_every`` are waiting."""
        block = np.array(block, dtype=np.float64)
        if self.capacity is not None:
            block = block[:, :max(self.capacity - len(self), 0)]
            if block.shape[1] == 0:
                return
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
        import h5py

        # h5py's low-level calls: the high-level resize and slice assignment build their selections
        # in Python, about 0.15 ms per channel and write, four times the whole write here.
        n, m = self._datasets[0].shape[0], pending.shape[1]
        memory = h5py.h5s.create_simple((m,))
        for k, ds in enumerate(self._datasets):
            ds.id.set_extent((n + m,))
            space = ds.id.get_space()
            space.select_hyperslab((n,), (m,))
            ds.id.write(memory, space, np.ascontiguousarray(pending[k]))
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


def _create_channels(file, channels: list[str]) -> list:
    """One resizable float64 dataset per channel (chunks of 4096 samples) with its ``unit``
    attribute (a UTF-8 string), through h5py's low-level calls: the high-level ``create_dataset``
    and ``attrs`` take three times as long, most of a short recording's file cost."""
    import h5py

    chunked = h5py.h5p.create(h5py.h5p.DATASET_CREATE)
    chunked.set_chunk((4096,))
    growing = h5py.h5s.create_simple((0,), (h5py.h5s.UNLIMITED,))
    text = h5py.string_dtype("utf-8")
    text_type, scalar = h5py.h5t.py_create(text, logical=True), h5py.h5s.create(h5py.h5s.SCALAR)
    datasets = []
    for name in channels:
        dataset = h5py.h5d.create(file.id, name.encode(), h5py.h5t.IEEE_F64LE, growing, dcpl=chunked)
        h5py.h5a.create(dataset, b"unit", text_type, scalar).write(np.array(channel_unit(name), dtype=text))
        datasets.append(h5py.Dataset(dataset))
    return datasets


def read_recording(path: str | Path) -> tuple[dict[str, NDArray[np.float64]], dict[str, str], float]:
    """Read an HDF5 recording: (channel → samples, channel → unit, period in s)."""
    import h5py

    with h5py.File(path, "r") as f:
        channels = [str(c) for c in f.attrs["channels"]]
        n = min(f[c].shape[0] for c in channels)
        data = {c: f[c][:n] for c in channels}
        units = {c: str(f[c].attrs["unit"]) for c in channels}
        return data, units, float(f.attrs["period_s"])
