"""The scope: live samples of chosen channels with every frame, and recording them to HDF5.

Channel names are those of the twin's data collection (``ctl.record``) — ``band_force(1..6)`` (N),
``PE(i)`` ``FPOS(i)`` ``APOS(i)`` ``RPOS(i)`` ``FVEL(i)`` (or ``X_PE``; user units, mm or deg),
``accel(x|y|z)`` (m/s², twin only), ``pose(x..c)`` (m, rad: the true pose on the twin, the feedback
pose elsewhere) — plus any ACSPL+ variable or global the controller can read (``read(name)``).
Live samples are taken once per frame (the console's frame rate); a recording is the controller's
own data collection, every controller cycle, into a file in the console's record folder (the
browser cannot choose a path).
"""

from __future__ import annotations

import re
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..control.state import ControllerState
from ..errors import HexabandError
from ..control.codes import AXIS_LETTERS
from .commands import CommandRefusedError

__all__ = ["Scope", "DEFAULT_CHANNELS"]

DEFAULT_CHANNELS = ("PE(0)", "PE(1)", "band_force(1)", "band_force(2)")
_AXIS_VARIABLES = ("APOS", "RPOS", "FPOS", "FVEL", "PE")
_CALL = re.compile(r"^\s*([A-Za-z_]+)\s*\(\s*([A-Za-z0-9]+)\s*\)\s*$")
_PREFIXED = re.compile(r"^\s*([XYZTABCD])_([A-Z]+)\s*$")
_SENSOR_INDEX = {"accel": ("x", "y", "z"), "pose": ("x", "y", "z", "a", "b", "c")}

Sampler = Callable[[Any, ControllerState], float]


def _axis(token: str) -> int | None:
    if token.isdigit() and 0 <= int(token) <= 7:
        return int(token)
    if len(token) == 1 and token.upper() in AXIS_LETTERS:
        return AXIS_LETTERS.index(token.upper())
    return None


def _twin_accel(k: int) -> Sampler:
    def sample(ctl: Any, state: ControllerState) -> float:
        from ..sim import engine as E

        sensors = getattr(ctl, "sensors", None)
        if sensors is None:
            raise CommandRefusedError("accel(...) needs the twin's accelerometer; this controller has none")
        return float(sensors[E.SENSOR_ACCEL + k])
    return sample


def _sampler(channel: str) -> Sampler:
    """How to read ``channel`` once, from the controller and this frame's state."""
    m = _PREFIXED.match(channel)
    name, arg = (m.group(2), m.group(1)) if m else (None, None)
    if m is None and (m := _CALL.match(channel)):
        name, arg = m.group(1), m.group(2)
    if name is not None and arg is not None:
        key = name.lower() if name.lower() in ("band_force", "accel", "pose") else name.upper()
        if key == "band_force" and arg.isdigit() and 1 <= int(arg) <= 6:
            k = int(arg) - 1
            return lambda ctl, state: float(state.band_force[k])
        if key in _SENSOR_INDEX and arg.lower() in _SENSOR_INDEX[key]:
            k = _SENSOR_INDEX[key].index(arg.lower())
            if key == "accel":
                return _twin_accel(k)
            return lambda ctl, state: float((state.pose_true if state.pose_true is not None
                                             else state.pose_feedback)[k])
        axis = _axis(arg)
        if key in _AXIS_VARIABLES and axis is not None:
            return lambda ctl, state: float(ctl.variable(key, axis))
    return lambda ctl, state: float(np.asarray(ctl.read(channel)).ravel()[0])


class Scope:
    """The chosen channels, their samplers and the running recording.

    Parameters
    ----------
    record_dir : Path
        Folder for recordings (created on first use).
    """

    def __init__(self, record_dir: Path):
        self.record_dir = Path(record_dir)
        self.channels: list[str] = []
        self._samplers: list[Sampler] = []
        self.recording: Any = None
        self.recording_path: Path | None = None

    def choose(self, ctl: Any, state: ControllerState, channels: list[str]) -> None:
        """Take new channels, each checked by sampling it once; refused (naming the channel) otherwise."""
        if self.recording is not None:
            raise CommandRefusedError("scope channels cannot change while recording; stop the recording first")
        samplers = []
        for channel in dict.fromkeys(c.strip() for c in channels):
            sampler = _sampler(channel)
            try:
                sampler(ctl, state)
            except CommandRefusedError:
                raise
            except (HexabandError, ValueError, KeyError, IndexError) as exc:
                raise CommandRefusedError(f"scope channel {channel!r} cannot be read: {exc}") from None
            samplers.append(sampler)
        self.channels, self._samplers = list(dict.fromkeys(c.strip() for c in channels)), samplers

    def sample(self, ctl: Any, state: ControllerState) -> dict[str, Any]:
        """This frame's values (None where a channel failed to read)."""
        values: list[float | None] = []
        for sampler in self._samplers:
            try:
                v = sampler(ctl, state)
                values.append(v if np.isfinite(v) else None)
            except (HexabandError, ValueError, KeyError, IndexError):
                values.append(None)
        return {"channels": self.channels, "values": values, "time_s": state.time,
                "recording": str(self.recording_path) if self.recording is not None else None}

    def start_recording(self, ctl: Any) -> Path:
        """Record ``time`` and the chosen channels every controller cycle to a new HDF5 file; returns its path."""
        if self.recording is not None:
            raise CommandRefusedError(f"already recording to {self.recording_path}")
        if not self.channels:
            raise CommandRefusedError("choose scope channels before recording")
        from ..sim.recording import resolve_channels

        bad = []
        for channel in self.channels:
            try:
                resolve_channels([channel])
            except HexabandError:
                bad.append(channel)
        if bad:
            raise CommandRefusedError(f"not recordable by the controller's data collection: {', '.join(bad)}")
        self.record_dir.mkdir(parents=True, exist_ok=True)
        path = self.record_dir / time.strftime("scope-%Y%m%d-%H%M%S.h5")
        n = 1
        while path.exists():
            path = self.record_dir / time.strftime(f"scope-%Y%m%d-%H%M%S-{n}.h5")
            n += 1
        try:
            self.recording = ctl.record(["time", *self.channels], path=str(path))
        except HexabandError as exc:
            raise CommandRefusedError(f"recording refused: {exc}") from None
        self.recording_path = path
        return path

    def stop_recording(self) -> Path | None:
        """Stop the recording (flushing the file); returns its path, None when none ran."""
        if self.recording is None:
            return None
        self.recording.stop()
        path, self.recording, self.recording_path = self.recording_path, None, None
        return path
