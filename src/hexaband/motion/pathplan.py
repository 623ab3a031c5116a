"""Timing paths: waypoints chained as state-to-state ruckig segments, and curves by path parameterisation.

``plan_path`` — through a list of poses. Without a blend or pass-through speed the platform stops at
each waypoint (straight segments). With ``pass_fraction`` it passes each waypoint without stopping,
at that share of the fastest speed the per-coordinate velocity limits allow along the mean of the
two neighbouring directions. With ``blend`` (m, in the metric where rotations count times the
robot's characteristic length) it runs straight up to ``blend`` before each corner and ``blend``
after it, and the corner in between is one ruckig segment from the incoming to the outgoing
velocity (it stays within about ``blend`` of the corner).

``plan_curve`` — along a ``Curve`` p(u) exactly: a one-dimensional ruckig profile of u(t) whose
velocity, acceleration and jerk limits are chosen from the curve's derivatives so that every pose
coordinate stays within its limits (|p''|·u̇² ≤ a/2 and |p'|·ü ≤ a/2, and similar thirds for the jerk).

Both are checked at every cycle in band space and time-scaled or refused as ``plan_ptp`` is.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..robot import Robot
from ..robot.arrays import as_batch
from .limits import BandLimits, PoseLimits
from .paths import Curve
from .plan import Plan, Samples, resolve
from .profile import jerk_limited
from .ptp import ruckig_segment

__all__ = ["plan_path", "plan_curve", "CURVE_SAMPLES"]

CURVE_SAMPLES = 2001   # u-grid on which a curve's derivatives are bounded


def _metric(robot: Robot) -> NDArray[np.float64]:
    return np.array([1.0, 1.0, 1.0] + [robot.characteristic_length] * 3)


def _passing_velocity(direction: NDArray[np.float64], vel: NDArray[np.float64], fraction: float) -> NDArray[np.float64]:
    """Velocity (6,) along ``direction`` at ``fraction`` of the fastest the per-coordinate limits allow."""
    peak = np.max(np.abs(direction) / vel)
    return np.zeros(6) if peak <= 0 else fraction * direction / peak


def plan_path(robot: Robot, waypoints: ArrayLike, limits: PoseLimits | None = None, blend: float = 0.0,
              pass_fraction: float | None = None, band_limits: BandLimits | None = None,
              on_violation: str = "scale", cycle_time: float | None = None) -> Plan:
    """Plan a path through poses by chaining state-to-state ruckig segments.

    Parameters
    ----------
    robot : Robot
    waypoints : array-like (k, 6)
        Poses, m and rad, k ≥ 2; the first is the start, the path ends at rest at the last.
    limits : PoseLimits, optional
    blend : float
        m (rotations weighted by the characteristic length): corner blend radius; 0 = none.
    pass_fraction : float, optional
        In (0, 1]: speed through waypoints (or blend points) as a share of the fastest the velocity
        limits allow along the path; default 0 (stop) without a blend, 0.5 with one.
    band_limits, on_violation, cycle_time
        As for ``plan_ptp``.

    Returns
    -------
    Plan
        ``kind = "path"``.
    """
    points = as_batch(waypoints, "waypoints", unit="m and rad")
    if points.ndim != 2 or len(points) < 2:
        raise InputError(f"waypoints: shape {points.shape}; give (k, 6) poses with k ≥ 2")
    if not (np.isfinite(blend) and blend >= 0):
        raise InputError(f"blend: {blend} m; give a finite radius ≥ 0")
    fraction = (0.5 if blend > 0 else 0.0) if pass_fraction is None else float(pass_fraction)
    if not (0 <= fraction <= 1):
        raise InputError(f"pass_fraction: {pass_fraction}; give a share in [0, 1]")
    if blend > 0 and fraction == 0:
        raise InputError("blend needs a pass_fraction > 0 (the platform does not stop at a blended corner)")
    steps = np.diff(points, axis=0)
    lengths = np.linalg.norm(steps * _metric(robot), axis=1)
    if np.any(lengths < 1e-12):
        k = int(np.flatnonzero(lengths < 1e-12)[0])
        raise InputError(f"waypoints[{k}] and waypoints[{k + 1}] coincide; remove repeated poses")
    directions = steps / lengths[:, None]          # pose change per metre of path
    limits = limits or PoseLimits()
    dt = float(cycle_time or robot.config.controller.cycle_time)
    vel = limits.arrays()[0]

    # States (pose, velocity direction or None for rest) the segments run between.
    states: list[tuple[NDArray[np.float64], NDArray[np.float64] | None]] = [(points[0], None)]
    for j in range(1, len(points) - 1):
        if blend > 0:
            r_in, r_out = min(blend, 0.5 * lengths[j - 1]), min(blend, 0.5 * lengths[j])
            states.append((points[j] - r_in * directions[j - 1], directions[j - 1]))
            states.append((points[j] + r_out * directions[j], directions[j]))
        elif fraction > 0:
            mean = directions[j - 1] + directions[j]
            states.append((points[j], mean if np.linalg.norm(mean * _metric(robot)) > 1e-9 else None))
        else:
            states.append((points[j], None))
    states.append((points[-1], None))

    def generate(scale: float) -> Samples:
        scaled = limits.scaled(scale)
        v = [None if d is None else _passing_velocity(d, vel, fraction) * scale for _, d in states]
        out = None
        for (a, _), (b, _), va, vb in zip(states[:-1], states[1:], v[:-1], v[1:]):
            seg = ruckig_segment(a, b, scaled, dt, va, vb)
            out = seg if out is None else out.then(seg)
        return out

    return resolve("path", robot, generate, dt, limits, band_limits, on_violation)


def _curve_limits(curve: Curve, limits: PoseLimits) -> tuple[float, float, float]:
    """(u̇, ü, u⃛) limits that keep every pose coordinate within ``limits`` along the curve."""
    # Central differences on a grid that runs three steps past both ends (the helpers' p(u) are
    # analytic; one-sided differences at the ends would overstate the derivatives).
    h = 1.0 / (CURVE_SAMPLES - 1)
    p = curve.at(h * np.arange(-3, CURVE_SAMPLES + 3))
    d1 = np.abs(p[2:] - p[:-2]).max(axis=0) / (2 * h)
    d2 = np.abs(p[2:] - 2 * p[1:-1] + p[:-2]).max(axis=0) / h**2
    d3 = np.abs(p[4:] - 2 * p[3:-1] + 2 * p[1:-3] - p[:-4]).max(axis=0) / (2 * h**3)
    vel, acc, jerk = limits.arrays()
    tiny = 1e-12
    v = min(np.min(vel / np.maximum(d1, tiny)), np.min(np.sqrt(acc / 2 / np.maximum(d2, tiny))),
            np.min(np.cbrt(jerk / 3 / np.maximum(d3, tiny))))
    a = min(np.min(acc / 2 / np.maximum(d1, tiny)), np.min(jerk / 9 / np.maximum(d2 * v, tiny)))
    j = np.min(jerk / 3 / np.maximum(d1, tiny))
    if not np.isfinite(v * a * j) or v <= 0:
        raise InputError(f"{curve.name}: the curve does not move (zero length); nothing to plan")
    return float(v), float(a), float(j)


def plan_curve(robot: Robot, curve: Curve, limits: PoseLimits | None = None, band_limits: BandLimits | None = None,
               on_violation: str = "scale", cycle_time: float | None = None) -> Plan:
    """Plan a motion along a ``Curve`` exactly, from rest at p(0) to rest at p(1).

    Parameters
    ----------
    robot : Robot
    curve : Curve
        From ``line``, ``arc``, ``circle``, ``pivot_rotation`` or your own p(u) (defined a little
        beyond [0, 1] too: its derivatives are bounded by central differences).
    limits, band_limits, on_violation, cycle_time
        As for ``plan_ptp``.

    Returns
    -------
    Plan
        ``kind = "curve"``; every sample lies on the curve.
    """
    limits = limits or PoseLimits()
    dt = float(cycle_time or robot.config.controller.cycle_time)
    v, a, j = _curve_limits(curve, limits)

    def generate(scale: float) -> Samples:
        profile = jerk_limited(np.zeros(1), np.ones(1), np.array([v * scale]), np.array([a * scale**2]),
                               np.array([j * scale**3]), dt)
        times, u = profile.times, profile.poses[:, 0]
        if len(times) < 3:       # one cycle: hold the end for a second so that both ends are at rest
            times, u = np.arange(3) * dt, np.append(u, 1.0)
        s = np.clip(u, 0.0, 1.0)
        s[0], s[-1] = 0.0, 1.0
        samples = Samples.from_poses(curve.at(s), dt)
        rates, accelerations = samples.rates.copy(), samples.accelerations.copy()
        rates[[0, -1]] = 0.0          # at rest at both ends (the profile says so exactly)
        accelerations[[0, -1]] = 0.0
        return Samples(times, samples.poses, rates, accelerations)

    return resolve("curve", robot, generate, dt, limits, band_limits, on_violation)
