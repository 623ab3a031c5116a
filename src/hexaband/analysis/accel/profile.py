"""The jerk-limited rest-to-rest move (double-S, seven segments) in one coordinate, vectorised.

For a distance D with limits v, a, j it is the time-optimal profile a one-axis ruckig plan gives:
jerk +j, 0, −j (accelerate), 0 (cruise), −j, 0, +j (decelerate), with the peaks lowered where D is too
short to reach them (Biagiotti & Melchiorri, *Trajectory Planning for Automatic Machines*, §3.4, for
the symmetric case v0 = v1 = 0). Units are whatever D is in (m or rad) per s, s², s³.

Every function broadcasts over its array arguments, so a population of candidate limits is one call.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...errors import InputError

__all__ = ["SCurve", "scurve", "scurve_samples"]


@dataclass(frozen=True)
class SCurve:
    """Segment timing of double-S moves; arrays broadcast from the inputs.

    Attributes
    ----------
    jerk_time : s, each jerk ramp (T_j).
    accel_time : s, the whole acceleration phase (T_a ≥ 2·T_j); deceleration is the same.
    cruise_time : s (T_v ≥ 0).
    peak_acceleration, peak_velocity : reached values (≤ the limits).
    jerk : the jerk used (the limit).
    duration : s, 2·T_a + T_v.
    """

    jerk_time: NDArray[np.float64]
    accel_time: NDArray[np.float64]
    cruise_time: NDArray[np.float64]
    peak_acceleration: NDArray[np.float64]
    peak_velocity: NDArray[np.float64]
    jerk: NDArray[np.float64]
    duration: NDArray[np.float64]

    def segments(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Durations (..., 7) s and jerks (..., 7) of the seven segments."""
        tj, ta, tv, j = self.jerk_time, self.accel_time, self.cruise_time, self.jerk
        flat = ta - 2 * tj
        durations = np.stack([tj, flat, tj, tv, tj, flat, tj], axis=-1)
        z = np.zeros_like(j)
        jerks = np.stack([j, z, -j, z, -j, z, j], axis=-1)
        return durations, jerks


def scurve(distance: ArrayLike, velocity: ArrayLike, acceleration: ArrayLike, jerk: ArrayLike) -> SCurve:
    """Timing of the time-optimal rest-to-rest double-S move.

    Parameters
    ----------
    distance : array-like
        Travel D > 0 (m or rad).
    velocity, acceleration, jerk : array-like
        Limits > 0 (per s, s², s³).
    """
    D, v, a, j = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in (distance, velocity, acceleration,
                                                                                  jerk)))
    if not (np.all(np.isfinite([D, v, a, j])) and np.all(D > 0) and np.all(v > 0) and np.all(a > 0)
            and np.all(j > 0)):
        raise InputError("scurve: distance, velocity, acceleration and jerk must be finite and > 0")
    # Peak velocity v reachable? Acceleration phase to v: with or without a constant-acceleration part.
    a_peak = np.where(v * j >= a * a, a, np.sqrt(v * j))
    tj = a_peak / j
    ta = np.where(v * j >= a * a, tj + v / a, 2 * tj)
    tv = D / v - ta
    cruise = tv >= 0
    # Too short to cruise: D = a(T_a − T_j)·T_a with T_j = a/j, valid while T_a ≥ 2·T_j ...
    tj_s = a / j
    ta_s = 0.5 * (tj_s + np.sqrt(tj_s * tj_s + 4 * D / a))
    trapezoid = ta_s >= 2 * tj_s
    # ... else a triangular acceleration: D = 2·j·T_j³.
    tj_t = np.cbrt(D / (2 * j))
    tj = np.where(cruise, tj, np.where(trapezoid, tj_s, tj_t))
    ta = np.where(cruise, ta, np.where(trapezoid, ta_s, 2 * tj_t))
    tv = np.where(cruise, tv, 0.0)
    a_peak = j * tj
    v_peak = a_peak * (ta - tj)
    return SCurve(tj, ta, tv, a_peak, v_peak, j, 2 * ta + tv)


def scurve_samples(profile: SCurve, times: ArrayLike) -> tuple[NDArray[np.float64], ...]:
    """Position, velocity and acceleration of one move (scalar timing) at the given times (s).

    Times before 0 give the start, after the end the end (at rest).
    """
    durations, jerks = (np.ravel(x) for x in profile.segments())
    if durations.size != 7:
        raise InputError("scurve_samples: give the timing of one move (scalar inputs to scurve)")
    starts = np.concatenate([[0.0], np.cumsum(durations)])
    s, v, a = [0.0], [0.0], [0.0]
    for h, jk in zip(durations, jerks):
        s.append(s[-1] + v[-1] * h + a[-1] * h * h / 2 + jk * h ** 3 / 6)
        v.append(v[-1] + a[-1] * h + jk * h * h / 2)
        a.append(a[-1] + jk * h)
    t = np.clip(np.asarray(times, dtype=np.float64), 0.0, starts[-1])
    k = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, 6)
    u = t - starts[k]
    s0, v0, a0, jk = np.array(s)[k], np.array(v)[k], np.array(a)[k], jerks[k]
    return (s0 + v0 * u + a0 * u * u / 2 + jk * u ** 3 / 6, v0 + a0 * u + jk * u * u / 2, a0 + jk * u)
