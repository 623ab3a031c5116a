"""Timing paths: waypoints with blends and curves time-optimally, stops and pass-through speeds by ruckig.

``plan_path`` — through a list of poses. With ``blend`` (m, in the metric where rotations count
times the robot's characteristic length) the waypoints become one curve (``paths.blended``: straight
up to ``blend`` before each corner, a curvature-continuous blend, straight from ``blend`` after it),
timed time-optimally under every limit (``hexaband.motion.timing``): each corner is taken as fast as
its curvature and the limits allow, and the path slows down only where a limit binds. A
``pass_fraction`` with a blend caps the speed at each blend's middle to that share of the fastest the
pose speed limits allow there. Without a blend the platform stops at each waypoint — each segment
ruckig's straight line, re-timed along the line where a band limit binds (as ``plan_ptp``) — or,
with ``pass_fraction``, passes each waypoint at that share of the fastest speed the per-coordinate
velocity limits allow along the mean of the two neighbouring directions (chained state-to-state
ruckig segments, slowed down together where a limit binds).

``plan_curve`` — along a ``Curve`` p(u) exactly, timed by ``hexaband.motion.timing``.

Every plan is checked at every cycle in band space; see ``plan_ptp`` for ``on_violation``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..robot import Robot
from ..robot.arrays import as_batch
from .limits import BandLimits, PoseLimits
from .feasibility import check_motion
from .paths import Curve, blended
from .plan import Plan, Samples, resolve
from .ptp import plan_ptp, ruckig_segment
from .timing import path_constraints, plan_timed

__all__ = ["plan_path", "plan_curve"]


def _metric(robot: Robot) -> NDArray[np.float64]:
    return np.array([1.0, 1.0, 1.0] + [robot.characteristic_length] * 3)


def _passing_velocity(direction: NDArray[np.float64], vel: NDArray[np.float64], fraction: float) -> NDArray[np.float64]:
    """Velocity (6,) along ``direction`` at ``fraction`` of the fastest the per-coordinate limits allow."""
    peak = np.max(np.abs(direction) / vel)
    return np.zeros(6) if peak <= 0 else fraction * direction / peak


def plan_path(robot: Robot, waypoints: ArrayLike, limits: PoseLimits | None = None, blend: float = 0.0,
              pass_fraction: float | None = None, band_limits: BandLimits | None = None,
              on_violation: str = "scale", cycle_time: float | None = None) -> Plan:
    """Plan a path through poses: blended and time-optimal, or stopping / passing at each waypoint.

    Parameters
    ----------
    robot : Robot
    waypoints : array-like (k, 6)
        Poses, m and rad, k ≥ 2; the first is the start, the path ends at rest at the last.
    limits : PoseLimits, optional
    blend : float
        m (rotations weighted by the characteristic length): corner blend length on either side of
        each corner; 0 = none.
    pass_fraction : float, optional
        In (0, 1]. With a blend: a cap on the speed at each blend's middle, as a share of the fastest
        the pose speed limits allow there (default: none, the corner as fast as the limits allow).
        Without one: the speed through each waypoint as a share of the fastest the velocity limits
        allow along the path (default 0: stop).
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
    fraction = None if pass_fraction is None else float(pass_fraction)
    if fraction is not None and not (0 <= fraction <= 1):
        raise InputError(f"pass_fraction: {pass_fraction}; give a share in [0, 1]")
    if blend > 0 and fraction == 0:
        raise InputError("blend needs a pass_fraction > 0 (the platform does not stop at a blended corner)")
    steps = np.diff(points, axis=0)
    lengths = np.linalg.norm(steps * _metric(robot), axis=1)
    if np.any(lengths < 1e-12):
        k = int(np.flatnonzero(lengths < 1e-12)[0])
        raise InputError(f"waypoints[{k}] and waypoints[{k + 1}] coincide; remove repeated poses")
    limits = limits or PoseLimits()
    band_limits = band_limits or BandLimits.from_robot(robot)
    dt = float(cycle_time or robot.config.controller.cycle_time)
    if blend > 0 and len(points) > 2:
        curve, middles = blended(points, blend, _metric(robot))
        constraints = path_constraints(robot, curve, limits, band_limits)
        cap = None
        if fraction is not None:
            cap = np.full(len(constraints.u), np.inf)
            at = np.clip(np.rint(middles * (len(constraints.u) - 1)).astype(int), 0, len(constraints.u) - 1)
            cap[at] = fraction**2 * constraints.cap[at]
        return plan_timed("path", robot, curve, limits, band_limits, on_violation, dt, cap, constraints)
    if not fraction:
        return _stopping(robot, points, limits, band_limits, on_violation, dt)
    return _passing(robot, points, steps / lengths[:, None], limits, band_limits, fraction, on_violation, dt)


def _chain(segments: list[Samples]) -> Samples:
    out = segments[0]
    for seg in segments[1:]:
        out = out.then(seg)
    return out


def _stopping(robot: Robot, points: NDArray[np.float64], limits: PoseLimits, band_limits: BandLimits,
              on_violation: str, dt: float) -> Plan:
    """Straight segments from rest to rest: ruckig's lines, each re-timed along itself (``plan_ptp``)
    if the chain breaks a limit."""
    pairs = list(zip(points[:-1], points[1:]))
    plan = resolve("path", robot, lambda _: _chain([ruckig_segment(a, b, limits, dt) for a, b in pairs]), dt,
                   limits, band_limits, "refuse")
    if plan.ok or on_violation == "refuse" or plan.feasibility.max_scale <= 0:
        return plan
    parts = [plan_ptp(robot, a, b, limits, band_limits, on_violation, dt) for a, b in pairs]
    joined = _chain([Samples(p.times, p.poses, p.rates, p.accelerations) for p in parts])
    f = check_motion(robot, joined.times, joined.poses, joined.rates, joined.accelerations, limits, band_limits)
    return Plan("path", joined.times, joined.poses, joined.rates, joined.accelerations, f.ok, f.violations,
                min(p.scale for p in parts), dt, limits, f)


def _passing(robot: Robot, points: NDArray[np.float64], directions: NDArray[np.float64], limits: PoseLimits,
             band_limits: BandLimits, fraction: float, on_violation: str, dt: float) -> Plan:
    """Chained state-to-state ruckig segments passing each inner waypoint along the mean of its two
    directions at ``fraction`` of the fastest the velocity limits allow; scaled together."""
    vel = limits.arrays()[0]
    states: list[tuple[NDArray[np.float64], NDArray[np.float64] | None]] = [(points[0], None)]
    for j in range(1, len(points) - 1):
        mean = directions[j - 1] + directions[j]
        states.append((points[j], mean if np.linalg.norm(mean * _metric(robot)) > 1e-9 else None))
    states.append((points[-1], None))

    def generate(scale: float) -> Samples:
        scaled = limits.scaled(scale)
        v = [None if d is None else _passing_velocity(d, vel, fraction) * scale for _, d in states]
        return _chain([ruckig_segment(a, b, scaled, dt, va, vb)
                       for (a, _), (b, _), va, vb in zip(states[:-1], states[1:], v[:-1], v[1:])])

    return resolve("path", robot, generate, dt, limits, band_limits, on_violation)


def plan_curve(robot: Robot, curve: Curve, limits: PoseLimits | None = None, band_limits: BandLimits | None = None,
               on_violation: str = "scale", cycle_time: float | None = None) -> Plan:
    """Plan a motion along a ``Curve`` exactly, from rest at p(0) to rest at p(1), time-optimally.

    The timing is ``hexaband.motion.timing``'s: the fastest jerk-limited u(t) under every pose and
    band limit, slowed down only around the points where a limit binds.

    Parameters
    ----------
    robot : Robot
    curve : Curve
        From ``line``, ``arc``, ``circle``, ``pivot_rotation`` or your own p(u) (defined a little
        beyond [0, 1] too: its derivatives are taken by central differences).
    limits, band_limits, on_violation, cycle_time
        As for ``plan_ptp``; the plan is at the asked limits (``scale = 1``) unless its local slow-downs
        leave a sample failing (then ``"scale"`` slows it down as a whole).

    Returns
    -------
    Plan
        ``kind = "curve"``; every sample lies on the curve.
    """
    limits = limits or PoseLimits()
    dt = float(cycle_time or robot.config.controller.cycle_time)
    return plan_timed("curve", robot, curve, limits, band_limits, on_violation, dt)
