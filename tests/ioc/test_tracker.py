"""The IOC's bookkeeping without Channel Access: queued puts, settling, refusals, stops; and the
mapping from controller state (settle error, workspace range, MSTA)."""

from __future__ import annotations

import numpy as np
import pytest

from hexaband.console.workframes import Session
from hexaband.ioc.mapping import MSTA, SETTLE_M, Refusal, msta, platform_pose, settle_error, workspace_ranges
from hexaband.ioc.tracker import SETTLE_HOLD_S, MoveTracker

HOME_VALUES = np.array([0.0, 0.0, -600.0, 0.0, 0.0, 0.0])


def test_puts_during_a_move_go_together_into_the_next_one():
    t = MoveTracker(HOME_VALUES)
    t.ask({0: 1.0})
    values, axes = t.next_move()
    assert axes == {0} and values[0] == 1.0
    t.started(values, axes, np.zeros(6))
    t.ask({3: 0.2})
    t.ask({1: -1.0})
    assert t.next_move() is None                          # one move at a time
    assert t.update(True, 1.0, "", True, 0.0, HOME_VALUES) is None
    assert t.update(False, 0.1 * SETTLE_M, "", True, 0.1, HOME_VALUES) is None      # within, not yet held
    done = t.update(False, 0.1 * SETTLE_M, "", True, 0.1 + SETTLE_HOLD_S, HOME_VALUES)
    assert done.axes == {0} and done.refusal is None and t.pending == {1, 3}
    values, axes = t.next_move()
    assert axes == {1, 3} and list(values[[0, 1, 3]]) == [1.0, -1.0, 0.2]


def test_done_only_once_settled_and_a_refusal_when_it_never_settles():
    t = MoveTracker(HOME_VALUES, settle_timeout_s=2.0)
    t.ask({2: -599.0})
    t.started(*t.next_move(), np.zeros(6))
    assert t.update(False, 3 * SETTLE_M, "", True, 10.0, HOME_VALUES) is None      # standing, not settled yet
    assert t.update(False, 0.5 * SETTLE_M, "", True, 10.5, HOME_VALUES) is None    # within for an instant
    assert t.update(False, 3 * SETTLE_M, "", True, 11.5, HOME_VALUES) is None      # and out again
    outcome = t.update(False, 3 * SETTLE_M, "", True, 12.5, HOME_VALUES)
    assert outcome.axes == {2} and outcome.refusal.status == "TIMEOUT" and "3.00 um" in outcome.refusal.text


def test_a_fault_ends_the_move_with_its_text_and_the_targets_where_it_stopped():
    t = MoveTracker(HOME_VALUES)
    t.ask({0: 5.0})
    t.started(*t.next_move(), np.zeros(6))
    here = HOME_VALUES + [2.0, 0, 0, 0, 0, 0]
    outcome = t.update(False, 1e-3, "axis 0 (band 1): ES (MERR 5017: emergency stop)", True, 0.0, here)
    assert outcome.refusal.status == "STATE" and "emergency stop" in outcome.refusal.text
    assert outcome.retarget and t.target[0] == 2.0 and not t.pending


def test_a_refused_move_leaves_the_targets_and_a_stop_ends_where_the_platform_stands():
    t = MoveTracker(HOME_VALUES)
    t.ask({0: 5.0})
    values, axes = t.next_move()
    outcome = t.refused(axes, Refusal("?3254: motor must be enabled"))
    assert outcome.axes == {0} and t.asked[0] == 0.0 and not t.pending and t.next_move() is None
    t.ask({0: 5.0})
    t.started(*t.next_move(), np.zeros(6))
    t.ask({1: 3.0})
    t.stop()
    here = HOME_VALUES + [1.5, 0, 0, 0, 0, 0]
    outcome = t.update(False, 1e-3, "", True, 0.0, here)
    assert outcome.refusal is None and outcome.axes == {0, 1} and t.target[0] == 1.5 and t.target[1] == 0.0


def test_settle_error_measures_the_joints_not_only_the_reference_point(robot):
    pose = robot.home_pose
    turned = pose + [0, 0, 0, 0, 0, 1e-5]            # 10 µrad about x: joints move by radius · 1e-5
    radius = np.max(np.linalg.norm(robot.platform_joints[:, 1:], axis=1))
    assert settle_error(robot, turned, pose) == pytest.approx(radius * 1e-5, rel=1e-6)
    assert settle_error(robot, pose + [0.5e-6, 0, 0, 0, 0, 0], pose) == pytest.approx(0.5e-6)


def test_workspace_range_ends_where_check_fails_in_a_work_frame(robot):
    session = Session(pivot_mm=[0.0, 0.0, 50.0], work_mm_deg=[10.0, 0.0, -600.0, 20.0, 0.0, 0.0])
    near = robot.home_pose
    start = np.array([0.0, 0.0, 50.0, 0.0, 0.0, 0.0])
    assert bool(robot.check(platform_pose(start, session, near)).ok)
    ranges = workspace_ranges(robot, start, session, near)
    for i in (0, 3):
        for k, sign in ((0, -1), (1, 1)):
            inside, outside = start.copy(), start.copy()
            inside[i] = ranges[i, k] - sign * 1e-3
            outside[i] = ranges[i, k] + sign * 1e-3
            assert bool(robot.check(platform_pose(inside, session, near)).ok)
            assert not bool(robot.check(platform_pose(outside, session, near)).ok)


def test_msta_bits():
    word = msta(done=True, moving=False, direction_positive=True, enabled=True, homed=False, problem=True)
    assert word == MSTA["DONE"] | MSTA["DIRECTION"] | MSTA["POSITION"] | MSTA["PROBLEM"] | MSTA["PRESENT"]
