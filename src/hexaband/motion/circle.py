"""A smooth circle in the base xy plane, sampled at the controller cycle, for ``move_along``."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError

__all__ = ["QUINTIC_PEAK_RATE", "quintic", "circle_duration", "circle_poses"]

# max over τ in [0, 1] of ds/dτ for s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ (reached at τ = ½).
QUINTIC_PEAK_RATE = 15.0 / 8.0


def quintic(tau: NDArray[np.float64]) -> NDArray[np.float64]:
    """Quintic time scaling s(τ) = 10τ³ − 15τ⁴ + 6τ⁵.

    Parameters
    ----------
    tau : ndarray
        Normalised time in [0, 1] (dimensionless; values outside are clipped).

    Returns
    -------
    ndarray
        Path parameter s in [0, 1]; s, ds/dτ and d²s/dτ² are 0 / 1, 0, 0 at both ends, so a path
        scaled by it starts and ends at rest with zero acceleration.
    """
    t = np.clip(np.asarray(tau, dtype=np.float64), 0.0, 1.0)
    return t**3 * (10.0 + t * (-15.0 + 6.0 * t))


def circle_duration(radius: float, max_speed: float, turns: float = 1.0) -> float:
    """Shortest duration (s) of a quintic-scaled circle whose x and y speeds stay ≤ ``max_speed``.

    Parameters
    ----------
    radius : float
        m.
    max_speed : float
        m/s, the bound on each of |ẋ| and |ẏ| (and on the path speed, which peaks at the same value).
    turns : float
        Number of revolutions.
    """
    if not (math.isfinite(radius) and radius > 0):
        raise InputError(f"radius: {radius} m; give a finite radius > 0")
    if not (math.isfinite(max_speed) and max_speed > 0):
        raise InputError(f"max_speed: {max_speed} m/s; give a finite speed > 0")
    if not (math.isfinite(turns) and turns > 0):
        raise InputError(f"turns: {turns}; give a finite number of turns > 0")
    return 2.0 * math.pi * turns * radius * QUINTIC_PEAK_RATE / max_speed


def circle_poses(centre: ArrayLike, radius: float, cycle_time: float, max_speed: float, turns: float = 1.0,
                 start_angle: float = 0.0) -> NDArray[np.float64]:
    """Poses of a circle around ``centre`` in the base xy plane, one per controller cycle.

    The angle along the circle is φ(t) = start_angle + 2π·turns·s(t/T) with the quintic s, so the
    platform starts and ends at rest at ``centre + radius·[cos start_angle, sin start_angle, 0]``
    and the orientation and z stay those of ``centre``. T is ``circle_duration`` rounded up to a
    whole number of cycles, so no x or y speed exceeds ``max_speed``.

    Parameters
    ----------
    centre : array-like (6,)
        Centre pose [x, y, z, a, b, c], m and rad.
    radius : float
        m.
    cycle_time : float
        s between samples (the controller cycle).
    max_speed : float
        m/s, bound on |ẋ| and |ẏ|.
    turns : float
        Revolutions.
    start_angle : float
        rad, where on the circle the path starts and ends (0: on +x of the centre).

    Returns
    -------
    ndarray (n, 6)
        Poses in m and rad at t = 0, cycle_time, ..., T.
    """
    centre = np.asarray(centre, dtype=np.float64)
    if centre.shape != (6,) or not np.all(np.isfinite(centre)):
        raise InputError(f"centre: {centre.tolist()}; give one finite pose of 6 values (m, rad)")
    if not (math.isfinite(cycle_time) and cycle_time > 0):
        raise InputError(f"cycle_time: {cycle_time} s; give a finite time > 0")
    cycles = max(math.ceil(circle_duration(radius, max_speed, turns) / cycle_time - 1e-9), 2)
    tau = np.arange(cycles + 1) / cycles
    phi = start_angle + 2.0 * math.pi * turns * quintic(tau)
    poses = np.tile(centre, (cycles + 1, 1))
    poses[:, 0] += radius * np.cos(phi)
    poses[:, 1] += radius * np.sin(phi)
    return poses
