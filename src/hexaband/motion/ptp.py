"""Point-to-point motion in pose space with ruckig: jerk-limited, phase-synchronised, checked in band space.

``plan_ptp`` plans all six pose coordinates with ruckig (``Synchronization.Phase``: every coordinate
runs the same normalised profile, so the pose moves along the straight line from start to target in
pose space; ``DurationDiscretization.Discrete``: the move ends on a controller cycle), samples it
every cycle, and checks every sample after inverse kinematics (``check_motion``). ``ruckig_segment``
is the state-to-state building block the path planner chains; ruckig's own intermediate waypoints
are never used (in the free version they call a web service).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike, NDArray
from ruckig import DurationDiscretization, InputParameter, Result, Ruckig, RuckigError, Synchronization, Trajectory

from ..errors import InputError
from ..robot import Robot
from ..robot.arrays import as_batch
from .limits import BandLimits, PoseLimits
from .plan import Plan, Samples, resolve

__all__ = ["plan_ptp", "plan_ptp_lasting", "ruckig_segment", "DEFAULT_CYCLE"]

DEFAULT_CYCLE = None   # None: the robot file's [controller] cycle_time
_ATTEMPTS = [(Synchronization.Phase, DurationDiscretization.Discrete),
             (Synchronization.Phase, DurationDiscretization.Continuous),
             (Synchronization.Time, DurationDiscretization.Discrete),
             (Synchronization.Time, DurationDiscretization.Continuous)]


def _pose(value: ArrayLike, name: str) -> NDArray[np.float64]:
    pose = as_batch(value, name, unit="m and rad")
    if pose.shape != (6,):
        raise InputError(f"{name}: shape {pose.shape}; give one pose of 6 values (m, rad)")
    return pose


def ruckig_segment(start: NDArray[np.float64], target: NDArray[np.float64], limits: PoseLimits, cycle_time: float,
                   start_velocity: NDArray[np.float64] | None = None,
                   target_velocity: NDArray[np.float64] | None = None) -> Samples:
    """One state-to-state ruckig profile of the six pose coordinates, sampled every cycle.

    Phase synchronisation is asked first (straight in pose space when the boundary velocities lie
    along the move); where ruckig cannot synchronise the phases (boundary velocities across the
    move) it falls back to time synchronisation. Boundary accelerations are zero.

    Parameters
    ----------
    start, target : ndarray (6,)
        m, rad.
    limits : PoseLimits
    cycle_time : float
        s; the duration is a whole number of cycles (where ruckig gives only a continuous duration,
        the last sample, at the next whole cycle, holds the target).
    start_velocity, target_velocity : ndarray (6,), optional
        m/s, rad/s; default at rest.

    Returns
    -------
    Samples
        n = duration / cycle_time + 1 samples, the first at ``start``, the last at ``target``.
    """
    vel, acc, jerk = limits.arrays()
    inp = InputParameter(6)
    # Relative to the start: ruckig 0.19 throws ("error in step 1") on some short moves far from 0,
    # e.g. z from −0.6 to −0.595 m, that it solves from 0 to 0.005 m.
    inp.current_position = [0.0] * 6
    inp.current_velocity = (np.zeros(6) if start_velocity is None else start_velocity).tolist()
    inp.current_acceleration = [0.0] * 6
    inp.target_velocity = (np.zeros(6) if target_velocity is None else target_velocity).tolist()
    inp.target_acceleration = [0.0] * 6
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = vel.tolist(), acc.tolist(), jerk.tolist()
    trajectory = Trajectory(6)
    result: object = None
    # Phase synchronisation and a whole number of cycles first; should ruckig find none (or throw),
    # continuous durations and then time synchronisation follow. ruckig 0.19 also throws ("error in
    # step 1") on a few exact inputs (z from 0 to 0.0050000000000000044 m beside x 0.01 m); the same
    # move stretched by 1e-12 (along itself: still the same line) is solved, and the end sample is
    # put back on the target.
    displacement = target - start
    for sync, discretization in _ATTEMPTS:
        inp.synchronization, inp.duration_discretization = sync, discretization
        for stretch in (1.0, 1.0 + 1e-12, 1.0 - 1e-12):
            inp.target_position = (displacement * stretch).tolist()
            try:
                result = Ruckig(6, cycle_time).calculate(inp, trajectory)
            except RuckigError as exc:
                result = exc
                continue
            break
        if result in (Result.Working, Result.Finished) and _reaches(trajectory, inp):
            break
    else:
        raise InputError(f"ruckig found no profile from {start.tolist()} to {target.tolist()} "
                         f"(velocities {inp.current_velocity} → {inp.target_velocity}): {str(result).strip()[:200]}")
    cycles = max(int(np.ceil(trajectory.duration / cycle_time - 1e-9)), 1)
    moving_end = target_velocity is not None and np.any(target_velocity != 0.0)
    if moving_end and abs(trajectory.duration / cycle_time - cycles) > 1e-6:
        # A segment that ends moving must end on a cycle: held at its target for the rest of a cycle
        # it would stand still while the next segment, starting a fraction of a cycle late, moves on
        # — a one-cycle step in the sampled path that the servo turns into an acceleration spike.
        trajectory = _whole_cycles(inp, cycles * cycle_time, cycle_time, trajectory)
        cycles = max(int(np.ceil(trajectory.duration / cycle_time - 1e-9)), 1)
    times = np.arange(cycles + 1) * cycle_time
    profile = np.array([trajectory.at_time(float(min(t, trajectory.duration))) for t in times])  # (n, 3, 6)
    poses = start + profile[:, 0]
    poses[0], poses[-1] = start, target
    return Samples(times, poses, profile[:, 1], profile[:, 2])


def _whole_cycles(inp: InputParameter, duration: float, cycle_time: float, fallback: Trajectory) -> Trajectory:
    """The same state-to-state profile stretched to ``duration`` (a whole number of cycles) with
    ruckig's minimum duration; ``fallback`` if no synchronisation gives exactly that."""
    inp.minimum_duration = duration
    inp.duration_discretization = DurationDiscretization.Continuous
    for sync in (Synchronization.Phase, Synchronization.Time):
        inp.synchronization = sync
        trajectory = Trajectory(6)
        try:
            result = Ruckig(6, cycle_time).calculate(inp, trajectory)
        except RuckigError:
            continue
        if (result in (Result.Working, Result.Finished) and abs(trajectory.duration - duration) < 1e-9
                and _reaches(trajectory, inp)):
            return trajectory
    return fallback


def _reaches(trajectory: Trajectory, inp: InputParameter) -> bool:
    """True if the profile ends on its target state. ruckig 0.19 returns, for some moves that end
    moving with a discrete duration, a profile that ends past its target position."""
    position, velocity, _ = trajectory.at_time(trajectory.duration)
    return (np.allclose(position, inp.target_position, rtol=0.0, atol=1e-9)
            and np.allclose(velocity, inp.target_velocity, rtol=0.0, atol=1e-9))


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
        ``scale``: slow the move down (all pose limits scaled together, bisection on the scaling)
        until every check passes; ``refuse``: return a plan with ``ok = False`` and the violations.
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
    return resolve("ptp", robot, lambda s: ruckig_segment(start, target, limits.scaled(s), dt), dt, limits,
                   band_limits, on_violation)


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
