"""Time-optimal timing along a path: the acceleration-level solve against toppra, the jerk-limited
result against ruckig on a line, slowing down only where a limit binds, blends as fast as the corner allows."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hexaband.motion import BandLimits, PoseLimits, circle, line, pivot_rotation, plan_curve, plan_path, plan_ptp
from hexaband.motion.feasibility import check_motion
from hexaband.motion.paths import blended
from hexaband.motion.plan import resolve
from hexaband.motion.profile import jerk_limited
from hexaband.motion.ptp import ruckig_segment
from hexaband.motion.timing import optimal_profile, path_constraints, time_curve

from .test_ptp import assert_within_limits

LIMITS = PoseLimits()


def ring(robot):
    return circle(robot.home_pose - [0.02, 0, 0, 0, 0, 0], 0.02)


def test_acceleration_level_optimum_equals_toppra_on_the_same_constraints(robot):
    toppra = pytest.importorskip("toppra")
    from toppra.constraint import DiscretizationType, LinearConstraint

    c = path_constraints(robot, ring(robot), LIMITS, BandLimits.from_robot(robot))

    class Rows(LinearConstraint):
        def __init__(self):
            super().__init__()
            self.discretization_type = DiscretizationType.Collocation

        def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
            k = c.a.shape[1]
            F = np.vstack([np.eye(k), -np.eye(k)])
            return (c.a, c.b, np.zeros_like(c.a), np.broadcast_to(F, (len(c.u), 2 * k, k)),
                    np.hstack([c.hi, -c.lo]), None, np.stack([np.zeros_like(c.top), c.top], axis=1))

    path = toppra.SplineInterpolator(c.u, ring(robot).at(c.u))
    algorithm = toppra.algorithm.TOPPRA([Rows()], path, gridpoints=c.u, solver_wrapper="seidel")
    sd = algorithm.compute_parameterization(0, 0)[1]
    theirs = float(np.sum(2 * (c.u[1] - c.u[0]) / (sd[1:] + sd[:-1])))
    ours = optimal_profile(c)
    # Ours adds the geometric jerk's bound; without it the two solve one problem.
    assert ours.times[-1] == pytest.approx(theirs, rel=0.02)
    assert ours.times[-1] >= theirs * (1 - 1e-6)


def test_rest_to_rest_along_a_line_is_the_jerk_limited_optimum(robot):
    """One pose coordinate moving: the box-filtered optimum is ruckig's profile (to a few cycles)."""
    start = robot.home_pose
    target = start + [0.0, 0.0, 0.0, 0.0, 0.0, math.radians(10)]
    vel, acc, jerk = LIMITS.arrays()
    ruckig = jerk_limited(start, target, vel, acc, jerk, 0.001)
    timed = time_curve(robot, line(start, target), LIMITS, BandLimits.from_robot(robot), 0.001)
    assert timed.feasibility.ok
    assert abs(timed.samples.times[-1] - ruckig.times[-1]) <= 0.003


def test_curves_run_as_fast_as_each_point_allows(robot):
    """The circle is not one speed: it runs faster on the diagonals, where two axes share the speed,
    than where it crosses an axis, and comes within 3 % of the axis speed limit; every sample passes the check."""
    plan = plan_curve(robot, ring(robot), LIMITS)
    assert plan.ok and plan.scale == 1.0
    assert_within_limits(robot, plan)
    speed = np.linalg.norm(plan.rates[:, :2], axis=1)
    assert speed.max() > 1.15 * LIMITS.translation_velocity
    assert np.abs(plan.rates[:, :2]).max() > 0.97 * LIMITS.translation_velocity
    pivot = plan_curve(robot, pivot_rotation(robot.home_pose, [0, 0, -0.1], [1, 0, 0], math.radians(10)), LIMITS)
    assert pivot.ok and np.abs(pivot.rates[:, 5]).max() == pytest.approx(LIMITS.rotation_velocity, rel=1e-3)


def test_a_band_limit_slows_the_line_only_where_it_binds(robot):
    start, target = robot.home_pose, robot.home_pose + [0.04, 0, 0, 0, 0, 0]
    slow_bands = BandLimits.from_robot(robot, band_speed=0.03)
    refused = plan_ptp(robot, start, target, band_limits=slow_bands, on_violation="refuse")
    assert not refused.ok
    timed = plan_ptp(robot, start, target, band_limits=slow_bands)
    # The whole line slowed down until it passes (the planner's fallback), for comparison.
    scaled = resolve("ptp", robot, lambda s: ruckig_segment(start, target, LIMITS.scaled(s), 0.001), 0.001, LIMITS,
                     slow_bands, "scale")
    assert timed.ok and timed.scale == 1.0 and scaled.ok
    assert_within_limits(robot, timed, slow_bands)
    assert timed.duration < scaled.duration                       # slower only where a band binds
    assert np.abs(timed.feasibility.band_speed).max() > 0.98 * 0.03
    d = target - start
    off_line = np.linalg.norm((timed.poses - start) - np.outer((timed.poses - start) @ d / (d @ d), d), axis=1)
    assert off_line.max() < 1e-12                                 # still ruckig's straight line


def test_blends_are_curvature_continuous_and_taken_as_fast_as_allowed(robot):
    wp = robot.home_pose + np.array([[0, 0, 0, 0, 0, 0], [0.03, 0, 0, 0, 0, 0], [0.03, 0.03, 0, 0, 0, 0]])
    metric = np.array([1.0, 1, 1] + [robot.characteristic_length] * 3)
    curve, middles = blended(wp, 0.005, metric)
    u = np.linspace(0, 1, 40001)
    p = curve.at(u)
    second = np.diff(p, 2, axis=0) / (u[1] - u[0]) ** 2
    assert np.abs(np.diff(second, axis=0)).max() < 0.05 * np.abs(second).max()   # no curvature step
    assert np.linalg.norm(curve.at(middles)[0, :3] - wp[1, :3]) < 0.005
    free = plan_path(robot, wp, blend=0.005)
    capped = plan_path(robot, wp, blend=0.005, pass_fraction=0.1)
    assert free.ok and capped.ok and free.scale == 1.0
    assert_within_limits(robot, free)
    f = check_motion(robot, free.times, free.poses, free.rates, free.accelerations, LIMITS)
    assert f.ok
    assert free.duration < capped.duration
    corner = int(np.argmin(np.linalg.norm(free.poses[:, :3] - wp[1, :3], axis=1)))
    assert np.linalg.norm(free.rates[corner, :3]) > 0.3 * LIMITS.translation_velocity


def test_without_local_slow_downs_the_whole_timing_is_stretched(robot, monkeypatch):
    """The circle's optimum, averaged, sits 1.6 % above the axis speed limit where it runs along it:
    one local slow-down fixes it; with none allowed the planner stretches the whole timing instead
    (scale < 1), which passes too, and refusing refuses the averaged optimum naming the limit."""
    import hexaband.motion.timing as timing

    local = plan_curve(robot, ring(robot), LIMITS)
    monkeypatch.setattr(timing, "_RETRIES", 0)
    stretched = plan_curve(robot, ring(robot), LIMITS)
    refused = plan_curve(robot, ring(robot), LIMITS, on_violation="refuse")
    assert local.ok and local.scale == 1.0
    assert stretched.ok and 0.9 < stretched.scale < 1.0
    assert_within_limits(robot, stretched)
    assert not refused.ok and {v.constraint for v in refused.violations} >= {"pose_velocity"}
