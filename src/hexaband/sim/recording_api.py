"""The recording side of the twin's Controller API: data collection of named channels.

:class:`RecordingAPI` is a base of ``SimController``. It needs from the controller ``glob`` (the DC
counters the engine advances), ``dc_spec`` and ``dc_buf`` (the sources the engine samples and the
buffer it fills), ``cycle_time`` (s) and ``_recordings`` (at most one running); the controller calls
``_after_chunk`` after every engine call to drain the buffer into the recording.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..control.recording import Recording
from ..errors import InputError
from ..control import codes as B
from . import engine as E
from .recording import resolve_channels
from .refusal import ControllerError
from .settings import CHUNK_CYCLES, FAST_CHUNK_CYCLES
from .twin_base import TwinBase

__all__ = ["RecordingAPI"]


class RecordingAPI(TwinBase):
    """Data collection of a controller with the engine's DC counters and buffer."""

    _recordings: list[Recording]

    def record(self, channels: Sequence[str], period: float | None = None, path: str | None = None,
               capacity: int | None = None, flush_every: int = 1000) -> Recording:
        """Start data collection of named channels every ``period`` s (default every cycle).

        Channels: ``time``, ``APOS(i)``, ``RPOS(i)``, ``FPOS(i)``, ``FVEL(i)``, ``PE(i)``, ``MST(i)``,
        ``FAULT(i)`` for axes i = 0..7 (or letters, ``X_FPOS``), ``band_force(k)`` for bands 1..6,
        ``accel(x|y|z)``, ``pose(x|y|z|a|b|c)``, ``velocity(vx|vy|vz|wx|wy|wz)``. Values are in the
        controller's user units (mm, deg) for axis variables and SI for sensors. With ``path`` the
        samples also go to an HDF5 file, written and flushed every ``flush_every`` samples. With
        ``capacity`` the collection ends after that many samples (default: unbounded). Stop with
        ``recording.stop()``.
        """
        if self._recordings:
            raise ControllerError(B.MOTION_IN_PROGRESS, "data collection already running; stop it first")
        if period is None:
            period = self.cycle_time
        cycles = period / self.cycle_time
        if not np.isfinite(cycles) or cycles < 1 - 1e-9 or abs(cycles - round(cycles)) > 1e-6:
            raise InputError(f"record: period {period} s must be a whole number of cycles of {self.cycle_time} s")
        spec = resolve_channels(channels)
        recording = Recording(list(channels), period, path, self._stop_recording, flush_every, capacity)
        self.dc_spec = spec
        # The engine fills dc_buf within one call of at most FAST_CHUNK_CYCLES cycles; _after_chunk drains it.
        self.dc_buf = np.zeros((len(spec), max(CHUNK_CYCLES, FAST_CHUNK_CYCLES)))
        self.glob[E.DC_PERIOD] = round(cycles)
        self.glob[E.DC_COUNT] = 0
        self.glob[E.DC_PHASE] = 0
        self._recordings.append(recording)
        return recording

    def _after_chunk(self) -> None:
        if not self._recordings:
            return
        n = int(self.glob[E.DC_COUNT])
        if n:
            self._recordings[0].append(self.dc_buf[:, :n])
            self.glob[E.DC_COUNT] = 0

    def _stop_recording(self, recording: Recording) -> None:
        self._after_chunk()
        self.glob[E.DC_PERIOD] = 0
        self._recordings.remove(recording)
