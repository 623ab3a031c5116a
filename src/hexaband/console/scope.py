"""The scope: live samples of chosen channels with every frame, and recording them to HDF5.

Channel names are those of the twin's data collection (``ctl.record``) — ``band_force(1..6)`` (N),
``PE(i)`` ``FPOS(i)`` ``APOS(i)`` ``RPOS(i)`` ``FVEL(i)`` (or ``X_PE``; user units, mm or deg),
``accel(x|y|z)`` (m/s², twin only), ``pose(x..c)`` (mm, deg: the true pose on the twin, the feedback
pose elsewhere) — plus any ACSPL+ variable or global the controller can read (``read(name)``).
Live samples are taken once per frame (the console's frame rate); a recording is the controller's
own data collection, every controller cycle, into a file in the console's record folder (the
browser cannot choose a path).

Each channel has a unit (:func:`unit_of`: N, mm, deg, mm/s, m/s² or none) so the page draws
one y-axis per unit. The trigger watches one of the chosen channels in the live samples: armed, it
fires when the channel crosses ``level`` on the chosen edge (between two samples), keeps ``pre_s``
of history before the crossing and ``post_s`` after it, and then holds the captured window (time
and every channel) until it is armed again; the window is exported as CSV or HDF5.
"""

from __future__ import annotations

import io
import re
import time
from collections import deque
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..control.state import ControllerState
from ..errors import HexabandError
from ..control.codes import AXIS_LETTERS
from .commands import CommandRefusedError

__all__ = ["Scope", "DEFAULT_CHANNELS", "Trigger", "unit_of", "HISTORY_S"]

HISTORY_S = 60.0       # s of live samples kept for the trigger's pre-trigger window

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
        if not ctl.capabilities.motion_tables:
            raise CommandRefusedError("accel(...) needs the twin's accelerometer; this controller has none")
        return float(ctl.accelerometer()[k])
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
            scale = 1e3 if k < 3 else float(np.degrees(1.0))     # user units beside the mm/deg readouts
            return lambda ctl, state: scale * float((state.pose_true if state.pose_true is not None
                                                     else state.pose_feedback)[k])
        axis = _axis(arg)
        if key in _AXIS_VARIABLES and axis is not None:
            return lambda ctl, state: float(ctl.variable(key, axis))
    return lambda ctl, state: float(np.asarray(ctl.read(channel)).ravel()[0])


def unit_of(channel: str) -> str:
    """The unit of a channel, for its y-axis: ``N``, ``mm``, ``deg``, ``mm/s``, ``m/s²``
    or ``""`` (a plain variable). APOS of A, B, C is the pose angle in deg; RPOS, FPOS, PE and FVEL
    are of the band (mm, mm/s of band at the nominal drum radius) on every axis."""
    m = _PREFIXED.match(channel)
    name, arg = (m.group(2), m.group(1)) if m else (None, None)
    if m is None and (m := _CALL.match(channel)):
        name, arg = m.group(1), m.group(2)
    if name is None or arg is None:
        return ""
    key = name.lower()
    if key == "band_force":
        return "N"
    if key == "accel":
        return "m/s²"
    if key == "pose":
        return "mm" if arg.lower() in ("x", "y", "z") else "deg"
    axis = _axis(arg)
    if key.upper() == "APOS":
        return "deg" if axis in (4, 5, 6) else "mm"      # A, B, C carry the pose angles
    return {"RPOS": "mm", "FPOS": "mm", "PE": "mm", "FVEL": "mm/s"}.get(key.upper(), "")


class Trigger:
    """An armed or fired trigger on one channel (controller time in s)."""

    def __init__(self, channel: str, level: float, edge: str, pre_s: float, post_s: float):
        self.channel, self.level, self.edge, self.pre_s, self.post_s = channel, level, edge, pre_s, post_s
        self.fired_at: float | None = None
        self.state = "armed"              # armed → fired (collecting post_s) → captured

    def crossed(self, before: float | None, after: float | None) -> bool:
        if before is None or after is None:
            return False
        rising = before < self.level <= after
        falling = before > self.level >= after
        return {"rising": rising, "falling": falling, "either": rising or falling}[self.edge]

    def describe(self) -> dict[str, Any]:
        return {"channel": self.channel, "level": self.level, "edge": self.edge, "pre_s": self.pre_s,
                "post_s": self.post_s, "state": self.state, "fired_at_s": self.fired_at}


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
        self.history: deque[tuple[float, list[float | None]]] = deque()
        self.trigger: Trigger | None = None
        self.capture: dict[str, Any] | None = None      # time_s, channels, units, values (columns)
        self.capture_id = 0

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
        self.history.clear()
        if self.trigger is not None and self.trigger.channel not in self.channels:
            self.trigger = None

    # ----- trigger and capture ----------------------------------------------------------------
    def arm(self, channel: str, level: float, edge: str, pre_s: float, post_s: float) -> dict[str, Any]:
        """Arm the trigger on one of the chosen channels."""
        channel = channel.strip()
        if channel not in self.channels:
            raise CommandRefusedError(f"trigger channel {channel!r} is not on the scope; choose from "
                                      f"{', '.join(self.channels)}")
        self.trigger = Trigger(channel, level, edge, pre_s, post_s)
        return self.trigger.describe()

    def disarm(self) -> None:
        self.trigger = None

    def _watch(self, t: float, values: list[float | None]) -> None:
        trig = self.trigger
        if trig is None or trig.state == "captured":
            return
        k = self.channels.index(trig.channel)
        if trig.state == "armed" and len(self.history) >= 2 and trig.crossed(self.history[-2][1][k], values[k]):
            before_t, before_v = self.history[-2][0], self.history[-2][1][k]
            # The crossing between the two samples, interpolated linearly.
            span = values[k] - before_v if values[k] is not None and before_v is not None else 0.0
            fraction = (trig.level - before_v) / span if span else 1.0
            trig.fired_at, trig.state = before_t + fraction * (t - before_t), "fired"
        if trig.state == "fired" and t >= trig.fired_at + trig.post_s:
            window = [(ts, v) for ts, v in self.history if trig.fired_at - trig.pre_s <= ts <= t]
            self.capture = {"time_s": [ts for ts, _ in window], "channels": list(self.channels),
                            "units": [unit_of(c) for c in self.channels],
                            "values": [[v[j] for _, v in window] for j in range(len(self.channels))],
                            "trigger": trig.describe() | {"state": "captured"}}
            self.capture_id += 1
            trig.state = "captured"

    def capture_csv(self) -> str:
        """The captured window as CSV: ``time_s`` then one column per channel, its unit in the header."""
        cap = self.require_capture()
        out = io.StringIO()
        out.write(",".join(["time_s", *(f"{c} [{u}]" if u else c for c, u in zip(cap["channels"], cap["units"]))])
                  + "\n")
        for row in zip(cap["time_s"], *cap["values"]):
            out.write(",".join("" if v is None else repr(float(v)) for v in row) + "\n")
        return out.getvalue()

    def capture_hdf5(self) -> bytes:
        """The captured window as an HDF5 file (datasets ``time`` and one per channel, units as attributes)."""
        import h5py

        cap = self.require_capture()
        buffer = io.BytesIO()
        with h5py.File(buffer, "w") as f:
            f.create_dataset("time", data=np.asarray(cap["time_s"], dtype=np.float64)).attrs["unit"] = "s"
            for name, unit, column in zip(cap["channels"], cap["units"], cap["values"]):
                data = np.array([np.nan if v is None else v for v in column], dtype=np.float64)
                f.create_dataset(name.replace("/", "_"), data=data).attrs["unit"] = unit
            for key, value in cap["trigger"].items():
                f.attrs[f"trigger_{key}"] = "" if value is None else value
        return buffer.getvalue()

    def require_capture(self) -> dict[str, Any]:
        if self.capture is None:
            raise CommandRefusedError("no captured window: arm the trigger and let it fire first")
        return self.capture

    def sample(self, ctl: Any, state: ControllerState) -> dict[str, Any]:
        """This frame's values (None where a channel failed to read)."""
        values: list[float | None] = []
        for sampler in self._samplers:
            try:
                v = sampler(ctl, state)
                values.append(v if np.isfinite(v) else None)
            except (HexabandError, ValueError, KeyError, IndexError):
                values.append(None)
        t = float(state.time)
        if self.history and t < self.history[-1][0]:
            self.history.clear()                  # controller time went back (a new twin)
        self.history.append((t, values))
        while self.history and self.history[0][0] < t - HISTORY_S:
            self.history.popleft()
        self._watch(t, values)
        return {"channels": self.channels, "units": [unit_of(c) for c in self.channels], "values": values,
                "time_s": state.time, "recording": str(self.recording_path) if self.recording is not None else None,
                "trigger": None if self.trigger is None else self.trigger.describe(), "capture_id": self.capture_id}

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
