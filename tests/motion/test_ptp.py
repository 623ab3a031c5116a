"""Point-to-point plans: every sampled limit holds, lines stay straight, violations are refused or scaled."""

from __future__ import annotations

import numpy as np
import pytest

from hexaband import InputError
from hexaband.motion import BandLimits, InfeasibleMotionError, PoseLimits, plan_ptp
from hexaband.motion.feasibility import check_motion

OFFSETS = [np.array([0.04, 0.0, 0.0, 0.0, 0.0, 0.0]), np.array([0.02, -0.015, 0.03, 0.1, -0.05, 0.08]),
           np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.25])]
FAST = PoseLimits(1.0, 30.0, 2000.0, 5.0, 100.0, 5000.0)


def assert_within_limits(robot, plan, band_limits=None):
    """Every sample against every pose-space and band-space limit, measured independently of the plan's own check."""
    vel, acc, jerk = plan.limits.arrays()
    dt = plan.cycle_time
    assert np.allclose(np.diff(plan.times), dt)
    assert np.all(np.abs(plan.rates) <= vel * (1 + 1e-9))
    assert np.all(np.abs(plan.accelerations) <= acc * (1 + 1e-9))
    assert np.all(np.abs(np.diff(plan.accelerations, axis=0)) / dt <= jerk * (1 + 1e-6))
    assert np.all(robot.check(plan.poses).ok)
    band = band_limits or BandLimits.from_robot(robot)
    m = robot.transmission("full").motor_lengths(plan.poses)
    speed = np.diff(m, axis=0) / dt
    assert np.all(np.abs(speed) <= band.band_speed * 1.01)
    assert np.all(np.abs(np.diff(speed, axis=0)) / dt <= band.band_acceleration * 1.01)
    f = plan.feasibility
    assert np.all((f.band_force >= band.force_min - 1e-9) & (f.band_force <= band.force_max + 1e-9))
    assert np.all(np.abs(f.motor_torque) <= band.motor_torque + 1e-9)
    assert np.all(np.abs(f.motor_speed) <= band.motor_speed)


@pytest.mark.parametrize("offset", OFFSETS, ids=["x40", "mixed", "c14deg"])
def test_default_ptp_is_feasible_and_respects_every_limit(robot, offset):
    plan = plan_ptp(robot, robot.home_pose, robot.home_pose + offset)
    assert plan.ok and plan.scale == 1.0 and plan.violations == ()
    assert np.allclose(plan.poses[0], robot.home_pose) and np.allclose(plan.poses[-1], robot.home_pose + offset)
    assert np.all(np.abs(plan.rates[[0, -1]]) < 1e-12) and np.all(np.abs(plan.accelerations[[0, -1]]) < 1e-9)
    assert plan.duration == pytest.approx(round(plan.duration / plan.cycle_time) * plan.cycle_time)
    assert_within_limits(robot, plan)


@pytest.mark.parametrize("offset", OFFSETS, ids=["x40", "mixed", "c14deg"])
def test_straight_lines_stay_straight_in_pose_space(robot, offset):
    plan = plan_ptp(robot, robot.home_pose, robot.home_pose + offset)
    d = offset / np.linalg.norm(offset)
    rel = plan.poses - robot.home_pose
    along = rel @ d
    off_line = np.linalg.norm(rel - along[:, None] * d, axis=1)
    assert off_line.max() < 1e-12                      # m and rad: on the line to rounding
    assert np.all(np.diff(along) >= -1e-15)            # and never going back


def test_refuse_reports_reason_limit_and_time(robot):
    plan = plan_ptp(robot, robot.home_pose, robot.home_pose + OFFSETS[1], FAST, on_violation="refuse")
    assert not plan.ok and plan.scale == 1.0
    names = {v.constraint for v in plan.violations}
    assert {"band_force", "motor_torque", "band_acceleration"} <= names
    for v in plan.violations:
        assert 0.0 <= v.time <= plan.duration and np.isfinite(v.limit)
        assert v.item.startswith("band ")
        assert "limit" in str(v) and "t = " in str(v)
    force = next(v for v in plan.violations if v.constraint == "band_force")
    assert force.value < force.limit                  # a slack band: below f_min
    with pytest.raises(InfeasibleMotionError, match="band_force"):
        plan.require("move")


def test_scale_slows_down_until_every_check_passes(robot):
    """Where ruckig's line breaks a band limit, the plan passes, slower than the refused line and no
    slower than the line slowed down as a whole (the line re-timed or scaled, whichever is faster)."""
    refused = plan_ptp(robot, robot.home_pose, robot.home_pose + OFFSETS[1], FAST, on_violation="refuse")
    plan = plan_ptp(robot, robot.home_pose, robot.home_pose + OFFSETS[1], FAST, on_violation="scale")
    assert plan.ok and plan.duration > refused.duration
    assert_within_limits(robot, plan)
    lo, hi = 0.0, 1.0          # bisection: the largest scale at which the whole line passes
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if plan_ptp(robot, robot.home_pose, robot.home_pose + OFFSETS[1], FAST.scaled(mid),
                                       on_violation="refuse").ok else (lo, mid)
    together = plan_ptp(robot, robot.home_pose, robot.home_pose + OFFSETS[1], FAST.scaled(lo), on_violation="refuse")
    # (the planner's own scaling steps down from the check's root, a little below the bisection's edge)
    assert together.ok and 0.05 < lo < 1.0 and plan.duration <= together.duration * 1.03
    assert 0.05 < plan.scale <= 1.0


def test_band_limits_are_planner_settings(robot):
    slow_bands = BandLimits.from_robot(robot, band_speed=0.02)
    plan = plan_ptp(robot, robot.home_pose, robot.home_pose + OFFSETS[0], band_limits=slow_bands,
                    on_violation="refuse")
    assert {v.constraint for v in plan.violations} == {"band_speed"}
    scaled = plan_ptp(robot, robot.home_pose, robot.home_pose + OFFSETS[0], band_limits=slow_bands)
    assert scaled.ok and np.abs(scaled.feasibility.band_speed).max() <= 0.02


def test_unreachable_targets_are_refused_with_the_reachability_reason(robot):
    plan = plan_ptp(robot, robot.home_pose, robot.home_pose + [0, 0, 0, 0.7, 0, 0])
    assert not plan.ok and plan.scale == 1.0            # slowing down cannot help
    v = plan.violations[0]
    assert v.constraint == "reachability:band_force" and "static tension" in v.detail
    assert 0 < v.time < plan.duration


def test_check_motion_flags_pose_limits(robot):
    plan = plan_ptp(robot, robot.home_pose, robot.home_pose + OFFSETS[0])
    tight = PoseLimits(translation_velocity=0.05)
    f = check_motion(robot, plan.times, plan.poses, plan.rates, plan.accelerations, tight)
    assert not f.ok and f.violations[0].constraint == "pose_velocity" and f.violations[0].item == "axis x"
    assert f.max_scale == pytest.approx(0.5, rel=1e-3)


def test_bad_input(robot):
    with pytest.raises(InputError, match="on_violation"):
        plan_ptp(robot, robot.home_pose, robot.home_pose, on_violation="ignore")
    with pytest.raises(InputError, match="target"):
        plan_ptp(robot, robot.home_pose, [0, 0, 0])
    with pytest.raises(InputError, match="translation_jerk"):
        PoseLimits(translation_jerk=0)


@pytest.mark.parametrize("kind", ["zv", "zvd", "ei"])
def test_shaped_plans_stay_straight_and_within_limits(robot, kind):
    from hexaband.motion import shape_plan, shaper

    offset = OFFSETS[1]
    plan = plan_ptp(robot, robot.home_pose, robot.home_pose + offset)
    a, t = shaper(kind, 31.4, 0.12)
    shaped = shape_plan(robot, plan, a, t)
    assert shaped.ok and shaped.kind == "shaped"
    assert shaped.duration == pytest.approx(plan.duration + np.ceil(t[-1] / plan.cycle_time - 1e-9) * plan.cycle_time)
    assert_within_limits(robot, shaped)
    d = offset / np.linalg.norm(offset)
    rel = shaped.poses - robot.home_pose
    assert np.linalg.norm(rel - (rel @ d)[:, None] * d, axis=1).max() < 1e-12
