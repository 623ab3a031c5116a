"""The time scaling of ``check_motion``: the largest s that passes, solved from the scaling laws
(velocities ·s, accelerations and dynamic tensions ·s², jerks ·s³), against a bisection that runs
the whole check again on the samples re-timed by each s."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hexaband.motion import BandLimits, PoseLimits, plan_ptp
from hexaband.motion.feasibility import SCALE_MIN, check_motion

FAST = PoseLimits(1.0, 30.0, 2000.0, 5.0, 100.0, 5000.0)
MOVES = [np.array([0.04, 0.0, 0.0, 0.0, 0.0, 0.0]), np.array([0.02, -0.015, 0.03, 0.1, -0.05, 0.08]),
         np.array([0.0, 0.0, -0.03, 0.0, 0.12, -0.2])]


def bisection(check, lo=SCALE_MIN, hi=1.0, steps=60):
    """The largest s in [lo, hi] with check(s) true, to 2⁻⁶⁰; 0 if check(lo) fails."""
    if not check(lo):
        return 0.0
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if check(mid) else (lo, mid)
    return lo


def scaled_passes(robot, plan, band, pose_limits):
    """A predicate s ↦ passes, re-checking the plan's samples as if run s times as fast."""
    def check(s):
        times = plan.times / s
        f = check_motion(robot, times, plan.poses, plan.rates * s, plan.accelerations * s * s, pose_limits, band,
                         reachability=False)
        return f.ok
    return check


@pytest.mark.parametrize("limit", ["band_speed", "band_acceleration", "motor_speed", "motor_torque", "force_max",
                                   "pose"])
@pytest.mark.parametrize("move", range(len(MOVES)))
def test_largest_scale_is_where_the_rescaled_trajectory_starts_to_fail(robot, limit, move):
    plan = plan_ptp(robot, robot.home_pose, robot.home_pose + MOVES[move], FAST, on_violation="refuse")
    band = BandLimits.from_robot(robot)
    pose_limits = None
    free = check_motion(robot, plan.times, plan.poses, plan.rates, plan.accelerations, None, band,
                        reachability=False)
    if limit == "pose":
        # Half the peak translation speed, the rest of the plan's own limits kept.
        pose_limits = dataclasses.replace(FAST, translation_velocity=0.5 * np.abs(plan.rates[:, :3]).max() + 1e-6)
    elif limit == "force_max":
        static = robot.check(plan.poses).values["band_force"]
        peak = free.band_force.max(axis=0)
        band = dataclasses.replace(band, force_max=np.maximum(static.max(axis=0) + 0.4 * (peak - static.max(axis=0)),
                                                              static.max(axis=0) + 1e-3))
    else:
        peak = {"band_speed": np.abs(free.band_speed), "band_acceleration": np.abs(free.band_acceleration),
                "motor_speed": np.abs(free.motor_speed), "motor_torque": np.abs(free.motor_torque)}[limit].max(axis=0)
        if limit == "motor_torque":
            # Below the peak but above what holding the platform at rest takes.
            rest = check_motion(robot, plan.times, plan.poses, 0 * plan.rates, 0 * plan.accelerations, None, band,
                                reachability=False)
            hold = np.abs(rest.motor_torque).max(axis=0)
            band = dataclasses.replace(band, motor_torque=hold + 0.5 * (peak - hold))
        else:
            band = dataclasses.replace(band, **{limit: 0.6 * peak})
    f = check_motion(robot, plan.times, plan.poses, plan.rates, plan.accelerations, pose_limits, band,
                     reachability=False)
    assert not f.ok and 0.0 < f.max_scale < 1.0
    reference = bisection(scaled_passes(robot, plan, band, pose_limits))
    # The check's laws hold the sampled geometry fixed; only the jerk, a finite difference of the
    # accelerations over rescaled times, is recomputed, and it scales exactly as s³ too.
    assert f.max_scale == pytest.approx(reference, rel=1e-5)
    assert scaled_passes(robot, plan, band, pose_limits)(f.max_scale)
    assert not scaled_passes(robot, plan, band, pose_limits)(f.max_scale * (1 + 1e-4))


def test_a_trajectory_no_slowing_down_helps_has_scale_zero(robot):
    plan = plan_ptp(robot, robot.home_pose, robot.home_pose + MOVES[1], FAST, on_violation="refuse")
    band = BandLimits.from_robot(robot)
    static = robot.check(plan.poses).values["band_force"]
    # Even at rest some band's tension is above this ceiling.
    band = dataclasses.replace(band, force_max=static.max(axis=0) - 1e-3)
    band = dataclasses.replace(band, force_min=np.minimum(band.force_min, band.force_max - 1.0))
    f = check_motion(robot, plan.times, plan.poses, plan.rates, plan.accelerations, None, band, reachability=False)
    assert not f.ok and f.max_scale == 0.0
