"""Point-to-point motion in pose space with ruckig: jerk-limited, phase-synchronised, checked in band space.

``plan_ptp`` plans all six pose coordinates with ruckig (``Synchronization.Phase``: every coordinate
runs the same normalised profile, so the pose moves along the straight line from start to target in
pose space; ``DurationDiscretization.Discrete``: the move ends on a controller cycle), samples it
every cycle, and checks every sample after inverse kinematics (``check_motion``); where a band limit
binds along it, the line is re-timed by ``hexaband.motion.timing``, slower only there. ``ruckig_segment``
is the state-to-state building block the path planner chains. ``plan_pose_ptp`` is the same move under
per-coordinate limits (a controller's per-axis VEL, ACC, JERK): the check every motion entry point of
the twin and the link runs before anything moves. The profiles come from ``hexaband.motion.profile``.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..robot import Robot
from ..robot.arrays import as_batch
from .limits import BandLimits, PoseLimits
from .paths import line
from .plan import Plan, Samples, resolve
from .profile import jerk_limited
from .timing import plan_timed

__all__ = ["plan_ptp", "plan_pose_ptp", "plan_ptp_lasting", "ruckig_segment", "DEFAULT_CYCLE"]

DEFAULT_CYCLE = None   # None: the robot file's [controller] cycle_time


def _pose(value: ArrayLike, name: str) -> NDArray[np.float64]:
    pose = as_batch(value, name, unit="m and rad")
    if pose.shape != (6,):
        raise InputError(f"{name}: shape {pose.shape}; give one pose of 6 values (m, rad)")
    return pose


def ruckig_segment(start: NDArray[np.float64], target: NDArray[np.float64], limits: PoseLimits, cycle_time: float,
                   start_velocity: NDArray[np.float64] | None = None,
                   target_velocity: NDArray[np.float64] | None = None) -> Samples:
    """One state-to-state ruckig profile of the six pose coordinates (m, rad) under ``limits``, sampled
    every cycle: ``jerk_limited`` with the pose limits per coordinate (see ``hexaband.motion.profile``)."""
    vel, acc, jerk = limits.arrays()
    return jerk_limited(start, target, vel, acc, jerk, cycle_time, start_velocity, target_velocity)


def plan_ptp(robot: Robot, start: ArrayLike, target: ArrayLike, limits: PoseLimits | None = None,
             band_limits: BandLimits | None = None, on_violation: str = "scale",
             cycle_time: float | None = DEFAULT_CYCLE) -> Plan:
    """Plan a straight, jerk-limited point-to-point move in pose space, checked at every cycle.

    Parameters
    ----------
    robot : Robot
    start, target : array-like (6,)
        Poses [x, y, z, a, b, c], m and rad; the move starts and ends at rest.
    limits : PoseLimits, optional
        Per-coordinate velocity, acceleration, jerk (default ``PoseLimits()``).
    band_limits : BandLimits, optional
        Default ``BandLimits.from_robot(robot)``.
    on_violation : {"scale", "refuse"}
        ``scale``: where ruckig's line breaks a limit, time the same line again time-optimally
        (``hexaband.motion.timing``), slower only around where the limit binds (``scale`` stays 1),
        or slow ruckig's line down as a whole (all pose limits scaled together, by the largest
        scaling that passes; ``scale`` < 1), whichever is faster; ``refuse``: return ruckig's plan
        with ``ok = False`` and the violations.
    cycle_time : float, optional
        s between samples; default the robot file's controller cycle.

    Returns
    -------
    Plan
        ``kind = "ptp"``; ``plan.require()`` raises InfeasibleMotionError if it was refused.
    """
    start, target = _pose(start, "start"), _pose(target, "target")
    limits = limits or PoseLimits()
    dt = float(cycle_time or robot.config.controller.cycle_time)
    def generate(scale: float) -> Samples:
        return ruckig_segment(start, target, limits.scaled(scale), dt)

    first = "refuse" if on_violation == "scale" else on_violation      # ruckig's line at the asked limits
    plan = resolve("ptp", robot, generate, dt, limits, band_limits, first)
    if plan.ok or on_violation == "refuse" or plan.feasibility.max_scale <= 0:
        return plan
    # A limit binds somewhere along the line: the same line re-timed, slower only around there —
    # or, where the optimum's tensions swing from limit to limit so fast that its filter window
    # (``timing.TENSION_LAG``) costs more than it saves, ruckig's line slowed down as a whole.
    timed = plan_timed("ptp", robot, line(start, target), limits, band_limits, on_violation, dt)
    scaled = resolve("ptp", robot, generate, dt, limits, band_limits, on_violation)
    return timed if timed.ok and (not scaled.ok or timed.duration <= scaled.duration) else scaled


def plan_pose_ptp(robot: Robot, start: ArrayLike, target: ArrayLike, velocity: ArrayLike, acceleration: ArrayLike,
                  jerk: ArrayLike, band_limits: BandLimits | None = None, on_violation: str = "scale",
                  cycle_time: float | None = DEFAULT_CYCLE) -> Plan:
    """The straight PTP of ``plan_ptp`` under per-coordinate limits, checked in band space and time-scaled.

    Parameters
    ----------
    robot : Robot
    start, target : array-like (6,)
        Poses, m and rad.
    velocity, acceleration, jerk : array-like (6,)
        Limits per pose coordinate: m/s, m/s², m/s³ for x y z; rad/s, rad/s², rad/s³ for a b c.
    band_limits, on_violation, cycle_time
        As for ``plan_ptp``.

    Returns
    -------
    Plan
        ``kind = "ptp"``, ``limits = None`` (the per-coordinate limits hold by construction).
    """
    start, target = _pose(start, "start"), _pose(target, "target")
    vel, acc, jrk = (_positive_six(v, name) for v, name in
                     ((velocity, "velocity"), (acceleration, "acceleration"), (jerk, "jerk")))
    dt = float(cycle_time or robot.config.controller.cycle_time)
    return resolve("ptp", robot, lambda s: jerk_limited(start, target, vel * s, acc * s**2, jrk * s**3, dt), dt,
                   None, band_limits, on_violation)


def _positive_six(value: ArrayLike, name: str) -> NDArray[np.float64]:
    limit = np.asarray(value, dtype=np.float64)
    if limit.shape != (6,) or not np.all(np.isfinite(limit) & (limit > 0)):
        raise InputError(f"{name}: {np.asarray(value).tolist()}; give 6 finite limits > 0 (SI, per pose coordinate)")
    return limit


def plan_ptp_lasting(robot: Robot, start: ArrayLike, target: ArrayLike, duration: float,
                     limits: PoseLimits | None = None, band_limits: BandLimits | None = None,
                     cycle_time: float | None = DEFAULT_CYCLE) -> Plan:
    """The straight PTP of ``plan_ptp`` slowed down (limits scaled, bisection) to last ``duration`` s
    (rounded up to a whole cycle) — e.g. the unshaped move as long as a shaped one, for a fair comparison.

    Raises
    ------
    InputError
        If ``duration`` is shorter than the move at ``limits``.
    """
    limits = limits or PoseLimits()
    fastest = plan_ptp(robot, start, target, limits, band_limits, "refuse", cycle_time)
    if fastest.duration > duration + 1e-9:
        raise InputError(f"duration: {duration} s is shorter than the move at these limits ({fastest.duration} s)")
    lo, hi = 1e-3, 1.0        # scale: lo gives a move too long, hi one that is not long enough
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        plan = plan_ptp(robot, start, target, limits.scaled(mid), band_limits, "refuse", cycle_time)
        lo, hi = (mid, hi) if plan.duration >= duration - 1e-9 else (lo, mid)
    plan = plan_ptp(robot, start, target, limits.scaled(lo), band_limits, "refuse", cycle_time)
    return replace(plan, limits=limits, scale=lo)
