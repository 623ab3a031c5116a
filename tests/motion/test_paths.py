"""Paths: geometry helpers, chained ruckig segments (stops, pass-through, blends) and curve timing."""

from __future__ import annotations

import numpy as np
import pytest

from hexaband import InputError
from hexaband.motion import PoseLimits, arc, circle, line, pivot_rotation, plan_curve, plan_path
from hexaband.robot.rotation import matrix_from_angles

from .test_ptp import assert_within_limits

CORNERS = np.array([[0, 0, 0, 0, 0, 0], [0.03, 0, 0, 0, 0, 0], [0.03, 0.03, 0, 0, 0, 0], [0, 0.03, 0.01, 0, 0, 0.1]])
CURVE_LIMITS = PoseLimits(0.3, 3.0, 60.0, 1.0, 10.0, 200.0)


def distance_to_segment(points, a, b):
    d = b - a
    s = np.clip((points - a) @ d / (d @ d), 0, 1)
    return np.linalg.norm(points - (a + s[:, None] * d), axis=1)


def test_stopping_path_runs_straight_through_every_waypoint(robot):
    wp = robot.home_pose + CORNERS
    plan = plan_path(robot, wp)
    assert plan.ok and plan.kind == "path"
    assert_within_limits(robot, plan)
    for k in range(1, len(wp) - 1):
        hit = np.flatnonzero(np.all(np.abs(plan.poses - wp[k]) < 1e-12, axis=1))
        assert len(hit) and np.allclose(plan.rates[hit[0]], 0.0, atol=1e-12)      # stops there
    # Every sample lies on one of the straight segments.
    dist = np.min([distance_to_segment(plan.poses, wp[k], wp[k + 1]) for k in range(len(wp) - 1)], axis=0)
    assert dist.max() < 1e-12


def test_pass_through_keeps_moving_and_is_faster(robot):
    wp = robot.home_pose + CORNERS
    stop = plan_path(robot, wp)
    through = plan_path(robot, wp, pass_fraction=0.5)
    assert through.ok and through.duration < stop.duration
    assert_within_limits(robot, through)
    for k in (1, 2):
        hit = int(np.argmin(np.linalg.norm(through.poses - wp[k], axis=1)))
        assert np.linalg.norm(through.poses[hit] - wp[k]) < 1e-12
        assert np.linalg.norm(through.rates[hit, :3]) > 0.01      # m/s: it does not stop


def test_blend_cuts_each_corner_within_the_radius(robot):
    wp = robot.home_pose + CORNERS[:3]
    blend = 0.008
    plan = plan_path(robot, wp, blend=blend, pass_fraction=0.5)
    assert plan.ok
    assert_within_limits(robot, plan)
    corner = np.linalg.norm(plan.poses[:, :3] - wp[1, :3], axis=1)
    assert 0.0005 < corner.min() < blend                          # misses the corner, but not by more
    # Outside the blend zone the path is on the straight segments.
    far = corner > blend * 1.001
    dist = np.minimum(distance_to_segment(plan.poses[far], wp[0], wp[1]),
                      distance_to_segment(plan.poses[far], wp[1], wp[2]))
    assert dist.max() < 1e-9
    assert plan.duration < plan_path(robot, wp).duration


def test_circle_and_arc_geometry(robot):
    c = circle(robot.home_pose, 0.02)
    p = c.at(np.linspace(0, 1, 50))
    assert np.allclose(np.linalg.norm(p[:, :2] - robot.home_pose[:2], axis=1), 0.02)
    assert np.allclose(p[:, 2:], robot.home_pose[2:]) and np.allclose(c.start, c.end)
    tilted = circle(robot.home_pose, 0.02, normal=[1, 0, 0])
    assert np.allclose(tilted.at(np.linspace(0, 1, 9))[:, 0], robot.home_pose[0])
    a = arc(robot.home_pose + [0.02, 0, 0, 0, 0, 0], robot.home_pose[:3], np.pi / 2)
    assert np.allclose(a.end[:3], robot.home_pose[:3] + [0, 0.02, 0])
    turning = arc(robot.home_pose + [0.02, 0, 0, 0, 0, 0], robot.home_pose[:3], np.pi / 4, rotate_orientation=True)
    assert turning.end[3] == pytest.approx(np.pi / 4)
    assert np.allclose(line(robot.home_pose, robot.home_pose + 0.01).at(np.array([0.5]))[0], robot.home_pose + 0.005)


def test_pivot_rotation_keeps_the_pivot_fixed(robot):
    tip = np.array([0.0, 0.0, -0.1])          # platform frame
    rot = pivot_rotation(robot.home_pose, tip, [1, 0, 0], 0.2)
    poses = rot.at(np.linspace(0, 1, 21))
    R = matrix_from_angles(poses[:, 3:])
    tips = poses[:, :3] + R @ tip
    assert np.allclose(tips, tips[0], atol=1e-15)
    assert poses[-1, 5] == pytest.approx(0.2)            # a pure rotation about base x at home
    base = pivot_rotation(robot.home_pose, robot.home_pose[:3] + tip, [0, 0, 1], 0.3, frame="base")
    assert np.allclose(base.end[:3], robot.home_pose[:3]) and base.end[3] == pytest.approx(0.3)


@pytest.mark.parametrize("make", [lambda h: circle(h, 0.03), lambda h: arc(h, h[:3] + [0.02, 0, 0], np.pi / 2),
                                  lambda h: pivot_rotation(h, [0, 0, -0.1], [1, 0, 0], 0.3)],
                         ids=["circle", "arc", "pivot"])
def test_curves_are_timed_within_every_limit_and_stay_on_the_curve(robot, make):
    curve = make(robot.home_pose)
    plan = plan_curve(robot, curve, CURVE_LIMITS)
    assert plan.ok and plan.kind == "curve"
    assert_within_limits(robot, plan)
    assert np.allclose(plan.poses[0], curve.start) and np.allclose(plan.poses[-1], curve.end)
    # Each sample is the curve at some parameter: compare with a fine sampling of the curve.
    fine = curve.at(np.linspace(0, 1, 20001))
    gap = np.min(np.linalg.norm(plan.poses[::25, None, :] - fine[None], axis=2), axis=1)
    assert gap.max() < 2e-5


def test_bad_paths(robot):
    with pytest.raises(InputError, match="coincide"):
        plan_path(robot, [robot.home_pose, robot.home_pose])
    with pytest.raises(InputError, match="pass_fraction"):
        plan_path(robot, robot.home_pose + CORNERS, blend=0.01, pass_fraction=0.0)
    with pytest.raises(InputError, match="radius"):
        circle(robot.home_pose, -1.0)


def test_chained_segments_have_no_step_where_they_join(robot):
    """Out and back along one line with a blend: at every joint of two segments the sampled poses move
    on at the planned rate (a segment that ended past its target once left a one-cycle step of
    ~25 µm there, which slackened two bands on the twin)."""
    start = robot.home_pose
    offset = np.array([0.03, 0.01, 0.02, 0.1, 0.05, 0.0])
    plan = plan_path(robot, [start, start + offset, start + 0.5 * offset], blend=0.003)
    stepped = np.diff(plan.poses, axis=0) / plan.cycle_time
    planned = 0.5 * (plan.rates[1:] + plan.rates[:-1])
    assert np.abs(stepped - planned).max() < 2e-3         # m/s, rad/s: the rate change within one cycle
