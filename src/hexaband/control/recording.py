"""A recording: samples of named channels, in memory and optionally in an HDF5 file, whichever back
end collected them.

An HDF5 recording has one resizable dataset per channel (float64, unit in its ``unit`` attribute)
and the period in the file's ``period_s`` attribute; it is written and flushed every ``flush_every``
samples (default 1000: one second at the 1 ms cycle), so a run that is interrupted keeps what was
recorded up to the last flush. A recording into a file keeps only the samples not yet written in
memory (at most ``flush_every``), so its memory stays bounded however long it runs; ``data`` reads
the file back.

A write that fails (a full disk, an I/O error, a removed file) stops the recording and raises
:class:`~hexaband.errors.RecordingError` naming the file and the cause, once, from the call that
brought the samples (``ctl.sleep()``, a wait); the controller goes on, what was flushed before stays
in the file, and ``stop()`` afterwards does nothing more.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import Callable

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError, RecordingError
from .channels import SENSOR_CHANNELS, parse_channel

__all__ = ["Recording", "read_recording", "channel_unit"]

CHUNK_SAMPLES = 4096               # samples per HDF5 chunk of a channel
CHUNK_CACHE_BYTES = 1 << 16        # HDF5 chunk cache of each dataset: two chunks of float64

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
        self._blocks: list[NDArray[np.float64]] = []    # with a file: only the samples not yet written
        self._unwritten = 0     # samples at the end of _blocks not yet in the file
        self._written = 0       # samples in the file
        self.error: RecordingError | None = None
        self._stopping = False  # stop() has called on_stop: a failure then must not call it again
        self._on_stop = on_stop
        self._file = None
        self.active = True
        if self.path is not None:
            import h5py

            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                # A small chunk cache (the chunk being filled, per dataset): with HDF5's default the
                # process grew by the whole recording's size however often it was flushed.
                self._file = h5py.File(self.path, "w", rdcc_nbytes=CHUNK_CACHE_BYTES)
                self._file.attrs["period_s"] = period
                self._file.attrs["channels"] = list(channels)
                self._datasets = _create_channels(self._file, channels)
                self._file.flush()
            except (OSError, RuntimeError) as exc:       # h5py raises either for a failed write
                self._close_quietly()
                raise RecordingError(str(self.path), _cause(exc)) from None

    def append(self, block: NDArray[np.float64]) -> None:
        """Add samples (n_channels, n); write and flush them once ``flush_every`` are waiting."""
        if not self.active:
            return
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
        n, m = self._written, pending.shape[1]
        failure = None
        try:
            memory = h5py.h5s.create_simple((m,))
            for k, ds in enumerate(self._datasets):
                ds.id.set_extent((n + m,))
                space = ds.id.get_space()
                space.select_hyperslab((n,), (m,))
                ds.id.write(memory, space, np.ascontiguousarray(pending[k]))
            self._file.flush()
        except (OSError, RuntimeError) as exc:           # h5py raises either for a failed write
            failure = _cause(exc)
        if failure is not None:
            # Outside the handler, with no HDF5 object left in this frame: an exception that kept one
            # alive (through its traceback) would have it freed after HDF5 has shut down, a crash.
            del memory, space, ds
            self._fail(failure)
        self._written += m
        self._unwritten = 0
        self._blocks = []       # in the file now: memory holds only what waits for the next write

    def _fail(self, cause: str) -> None:
        """Stop after a failed write: close the file as far as it can be, raise RecordingError."""
        self.error = RecordingError(str(self.path), cause)
        self.active = False                  # the controller's last samples no longer come here
        if not self._stopping:
            self._stopping = True
            self._on_stop(self)
        self._blocks, self._unwritten = [], 0
        self._close_quietly(failed=True)
        raise RecordingError(str(self.path), cause)     # not self.error: its traceback would hold frames

    def _close_quietly(self, failed: bool = False) -> None:
        """Close the datasets and the file now, whatever their errors. After a failed write HDF5 cannot
        flush them, keeps them open and tries again at interpreter exit, which crashes the process: so
        its file descriptor is first pointed at a scratch file in memory, where the last flushes go
        (the file on disk keeps what its last good flush wrote)."""
        file, self._file = self._file, None
        if file is None:
            return
        # Closing is best effort: the write error already raised is the one reported, and a second
        # failure of h5py's close (the disk still full) must not replace it.
        with contextlib.suppress(Exception):
            if failed:
                scratch = os.memfd_create("hexaband-failed-recording") if hasattr(os, "memfd_create") \
                    else os.open(os.devnull, os.O_RDWR)
                os.dup2(scratch, file.id.get_vfd_handle())
                os.close(scratch)
            self._datasets = []              # their close flushes too: after the descriptor moved
            file.close()
        self._datasets = []

    def stop(self) -> None:
        """End data collection and close the file."""
        if not self.active:
            return
        self._stopping = True
        self._on_stop(self)
        if not self.active:                  # the last samples' write failed (and raised) already
            return
        self.active = False
        self._write()
        if self._file is not None:
            failure = None
            try:
                self._file.close()
            except (OSError, RuntimeError) as exc:
                failure = _cause(exc)
            self._file = None
            if failure is not None:
                self._fail(failure)

    @property
    def data(self) -> dict[str, NDArray[np.float64]]:
        """Channel name → samples (of a recording into a file: read back from it, with the samples
        not yet written; after a failed write, what the file holds)."""
        blocks = self._blocks
        if self.path is not None and self._written:
            blocks = [self._read_file()] + blocks
        if not blocks:
            return {name: np.zeros(0) for name in self.channels}
        joined = np.concatenate(blocks, axis=1)
        return {name: joined[k] for k, name in enumerate(self.channels)}

    def _read_file(self) -> NDArray[np.float64]:
        if self._file is not None:
            return np.stack([ds[:self._written] for ds in self._datasets])
        try:
            data, _, _ = read_recording(self.path)
        except (OSError, RuntimeError, KeyError):       # a file its failure left unreadable
            return np.zeros((len(self.channels), 0))
        n = min(len(data[c]) for c in self.channels)
        return np.stack([data[c][:n] for c in self.channels])

    def __len__(self) -> int:
        if self.error is not None:
            return len(next(iter(self.data.values())))
        return self._written + sum(b.shape[1] for b in self._blocks)

    def __enter__(self) -> "Recording":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def _cause(exc: BaseException) -> str:
    """The operating system's words for a failed write (HDF5's long message cut to its errno text)."""
    text = str(exc)
    for key in ("error message = '", "errmsg = '"):
        if key in text:
            return text.split(key, 1)[1].split("'", 1)[0]
    return text.split("\n", 1)[0][:200] or type(exc).__name__


def _create_channels(file, channels: list[str]) -> list:
    """One resizable float64 dataset per channel (chunks of 4096 samples) with its ``unit``
    attribute (a UTF-8 string), through h5py's low-level calls: the high-level ``create_dataset``
    and ``attrs`` take three times as long, most of a short recording's file cost."""
    import h5py

    chunked = h5py.h5p.create(h5py.h5p.DATASET_CREATE)
    chunked.set_chunk((CHUNK_SAMPLES,))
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
