"""The twin's temperature: the plant's schedule, the controller's temperature channel, expanded geometry.

The plant's temperature (°C) is a function of controller time: a number, a callable or a CSV
schedule (``time_s,temperature_c``, linear in between, held beyond its ends). The controller reads
it through a temperature channel as an ACS analog input would carry a sensor: a first-order lag
(``[controller] temperature_lag``) and Gaussian noise (``temperature_noise``), seeded, so runs
repeat. Temperature expands each band's lengths and each drum's core (``Robot.at_temperature``);
the twin applies it to the packed geometry of the plant, and at the ``thermal`` level to the
controller's model from the channel's reading.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Callable

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from .plant import GEO_CORE, GEO_THICK, GEO_TOTAL

__all__ = ["Temperature", "temperature_schedule", "read_schedule", "TemperatureChannel", "expand_geometry"]

Temperature = float | Callable[[float], float] | str | Path


def read_schedule(path: str | Path) -> Callable[[float], float]:
    """A temperature schedule from a CSV with columns ``time_s`` and ``temperature_c``.

    Raises
    ------
    InputError
        Naming the file and what is wrong (unreadable, a column missing, a value not a number, times
        not increasing).
    """
    path = Path(path)
    try:
        lines = [ln for ln in path.read_text(encoding="utf-8").splitlines()
                 if ln.strip() and not ln.lstrip().startswith("#")]
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"temperature schedule {path}: cannot read the file ({exc})") from None
    rows = list(csv.reader(lines))
    header = [h.strip() for h in rows[0]] if rows else []
    if "time_s" not in header or "temperature_c" not in header:
        raise InputError(f"temperature schedule {path}: the header must name time_s and temperature_c "
                         f"(found {header})")
    it, ic = header.index("time_s"), header.index("temperature_c")
    try:
        data = np.array([[float(r[it]), float(r[ic])] for r in rows[1:]])
    except (ValueError, IndexError):
        raise InputError(f"temperature schedule {path}: every row must hold a time (s) and a temperature "
                         "(°C)") from None
    if len(data) == 0 or not np.all(np.isfinite(data)) or np.any(np.diff(data[:, 0]) <= 0):
        raise InputError(f"temperature schedule {path}: give at least one row of finite values with times "
                         "strictly increasing")
    times, values = data[:, 0].copy(), data[:, 1].copy()
    return lambda t: float(np.interp(t, times, values))


def temperature_schedule(value: Temperature) -> Callable[[float], float]:
    """The plant's temperature (°C) as a function of controller time (s), from a number, a callable
    or a CSV path (``read_schedule``)."""
    if isinstance(value, (str, Path)):
        return read_schedule(value)
    if callable(value):
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not math.isfinite(float(value)):
        raise InputError(f"temperature {value!r}: give a number (°C), a function of controller time or a CSV "
                         "schedule (time_s,temperature_c)")
    constant = float(value)
    return lambda t: constant


class TemperatureChannel:
    """The controller's temperature reading: a first-order lag of the plant's temperature plus noise.

    Parameters
    ----------
    lag : float
        s, time constant (0: none).
    noise : float
        K, standard deviation of each reading.
    start : float
        °C, the plant's temperature when the channel starts (the sensor has settled to it).
    seed : int
    """

    def __init__(self, lag: float, noise: float, start: float, seed: int = 0):
        self.lag, self.noise = float(lag), float(noise)
        self._filtered = float(start)
        self._rng = np.random.default_rng(seed)
        self.value = float(start)

    def update(self, temperature: float, dt: float) -> float:
        """Advance the sensor by dt (s) toward the plant's ``temperature`` (°C); returns the reading, °C."""
        if self.lag > 0.0:
            self._filtered += (temperature - self._filtered) * (1.0 - math.exp(-dt / self.lag))
        else:
            self._filtered = float(temperature)
        self.value = self._filtered + (self.noise * float(self._rng.normal()) if self.noise > 0.0 else 0.0)
        return self.value


def expand_geometry(base: NDArray[np.float64], robot, temperature: float, out: NDArray[np.float64]) -> None:
    """Packed band geometry ``base`` (``plant.pack_geometry`` at the reference temperature) expanded to
    ``temperature`` (°C) into ``out``: core radius by the drum's coefficient, thickness and total
    length by the band's (as ``Robot.at_temperature``)."""
    delta = float(temperature) - robot.config.controller.reference_temperature
    band, drum = robot.band_expansion, robot.drum_expansion
    out[:] = base
    out[:, GEO_CORE] = base[:, GEO_CORE] * (1.0 + drum * delta)
    out[:, GEO_THICK] = base[:, GEO_THICK] * (1.0 + band * delta)
    out[:, GEO_TOTAL] = base[:, GEO_TOTAL] * (1.0 + band * delta)
