"""pyepics caget/caput against the pose IOC: readback, limits, put-callback moves, the coordinated
move, bands, frames and refusals with their alarm and reason."""

from __future__ import annotations

import time

import numpy as np
import pytest

import hexaband
from hexaband.robot.reachability import check

from .conftest import caget, epics, message, wait_done

UM = 1e-3   # mm


def test_positioners_carry_units_limits_and_the_measured_pose(ioc):
    for axis, unit in zip("XYZABC", ["mm"] * 3 + ["deg"] * 3):
        assert caget(f"{ioc}{axis}.EGU", as_string=True) == unit
        lo, hi, rbv = caget(f"{ioc}{axis}.LLM"), caget(f"{ioc}{axis}.HLM"), caget(f"{ioc}{axis}.RBV")
        assert lo < rbv < hi
        assert caget(f"{ioc}{axis}.DMOV") == 1
        assert caget(f"{ioc}{axis}.MSTA") & 0x2          # DONE
    home = hexaband.load_robot().home_pose
    rbv = np.asarray(caget(ioc + "POSE:RBV"))
    assert np.allclose(rbv[:3], home[:3] * 1e3, atol=0.05)      # mm: the measured pose near home


def test_workspace_limit_is_where_the_pose_stops_being_reachable(ioc, robot):
    hi = caget(ioc + "X.HLM", use_monitor=False)
    pose = robot.home_pose.copy()
    pose[0] = (hi - 0.01) * 1e-3
    assert bool(check(robot, pose).ok)
    pose[0] = (hi + 0.01) * 1e-3
    assert not bool(check(robot, pose).ok)


def test_caput_with_callback_returns_once_settled_within_a_micrometre(ioc):
    start = caget(ioc + "X.RBV")
    assert epics.caput(ioc + "X.VAL", start + 1.5, wait=True, timeout=20) == 1
    assert caget(ioc + "X.DMOV", use_monitor=False) == 1
    assert abs(caget(ioc + "X.RBV", use_monitor=False) - (start + 1.5)) <= UM
    assert caget(ioc + "X.SEVR", use_monitor=False) == 0
    epics.caput(ioc + "X.VAL", start, wait=True, timeout=20)


def test_coordinated_move_and_bands(ioc, robot):
    target = np.asarray(caget(ioc + "POSE:RBV")).round(3)
    target[1] += 2.0
    target[3] += 0.5
    epics.caput(ioc + "POSE", target, wait=True)
    assert epics.caput(ioc + "GO", 1, wait=True, timeout=20) == 1
    wait_done(ioc)
    rbv = np.asarray(caget(ioc + "POSE:RBV", use_monitor=False))
    assert np.all(np.abs(rbv[:3] - target[:3]) <= UM)
    assert caget(ioc + "Y.VAL") == pytest.approx(target[1])
    lengths = np.asarray(caget(ioc + "BAND:LEN", use_monitor=False))
    pose = np.concatenate([rbv[:3] * 1e-3, np.radians(rbv[3:])])
    assert np.allclose(lengths, check(robot, pose).values["free_length"] * 1e3, atol=0.01)
    forces = np.asarray(caget(ioc + "BAND:FORCE", use_monitor=False))
    assert np.all(forces > robot.force_limits[:, 0]) and np.all(forces < robot.force_limits[:, 1])
    target[1] -= 2.0
    target[3] -= 0.5
    epics.caput(ioc + "POSE", target, wait=True)
    epics.caput(ioc + "GO", 1, wait=True, timeout=20)


def test_a_put_outside_the_workspace_is_refused_with_alarm_and_reason(ioc):
    before, hi = caget(ioc + "Z.RBV", use_monitor=False), caget(ioc + "Z.HLM", use_monitor=False)
    epics.caput(ioc + "Z.VAL", hi + 5.0, wait=True, timeout=10)
    assert caget(ioc + "Z.SEVR", use_monitor=False) == 2            # MAJOR
    assert caget(ioc + "Z.LVIO", use_monitor=False) == 1
    assert "outside its workspace range" in message(ioc)
    assert caget(ioc + "Z.VAL", use_monitor=False) == pytest.approx(before, abs=2 * UM)
    assert caget(ioc + "Z.RBV", use_monitor=False) == pytest.approx(before, abs=2 * UM)


def test_settings_out_of_range_are_refused_with_the_reason(ioc):
    epics.caput(ioc + "OVERRIDE", 400.0, wait=True)
    assert "1..150" in message(ioc)
    assert caget(ioc + "OVERRIDE", use_monitor=False) == 100.0
    vmax = caget(ioc + "X.VMAX")
    epics.caput(ioc + "X.VELO", 2 * vmax, wait=True)
    assert "VMAX" in message(ioc)
    assert caget(ioc + "X.SEVR", use_monitor=False) == 2
    assert caget(ioc + "X.VELO", use_monitor=False) <= vmax


def test_pivot_point_moves_the_tool_readback(ioc):
    x0 = caget(ioc + "X.RBV", use_monitor=False)
    epics.caput(ioc + "PIVOT", [20.0, 0.0, 0.0], wait=True)
    try:
        assert caget(ioc + "X.RBV", use_monitor=False) == pytest.approx(x0 + 20.0, abs=0.01)
        assert caget(ioc + "X.VAL", use_monitor=False) == pytest.approx(x0 + 20.0, abs=0.01)
    finally:
        epics.caput(ioc + "PIVOT", [0.0, 0.0, 0.0], wait=True)
    assert caget(ioc + "X.RBV", use_monitor=False) == pytest.approx(x0, abs=0.01)


def test_feed_override_slows_the_moves_started_after_it(ioc):
    start = caget(ioc + "X.RBV")

    def move_time(value: float) -> float:
        t0 = time.monotonic()
        assert epics.caput(ioc + "X.VAL", value, wait=True, timeout=30) == 1
        return time.monotonic() - t0

    fast = move_time(start + 10.0)
    epics.caput(ioc + "OVERRIDE", 10.0, wait=True)
    try:
        slow = move_time(start)
    finally:
        epics.caput(ioc + "OVERRIDE", 100.0, wait=True)
    # 10 mm at VELO 100 mm/s is 0.1 s of motion; at 10 % it is about 1 s more.
    assert slow > fast + 0.5
    assert abs(caget(ioc + "X.RBV", use_monitor=False) - start) <= UM


def test_tweak_moves_by_the_tweak_step(ioc):
    start = caget(ioc + "Y.VAL", use_monitor=False)
    epics.caput(ioc + "Y.TWV", 0.5, wait=True)
    assert epics.caput(ioc + "Y.TWF", 1, wait=True, timeout=20) == 1
    assert caget(ioc + "Y.VAL", use_monitor=False) == pytest.approx(start + 0.5)
    assert abs(caget(ioc + "Y.RBV", use_monitor=False) - (start + 0.5)) <= UM
    assert epics.caput(ioc + "Y.TWR", 1, wait=True, timeout=20) == 1
    assert caget(ioc + "Y.VAL", use_monitor=False) == pytest.approx(start)


def test_an_unreachable_coordinated_move_is_refused_for_every_positioner(ioc):
    before = np.asarray(caget(ioc + "POSE:RBV", use_monitor=False))
    vals = [caget(f"{ioc}{axis}.VAL", use_monitor=False) for axis in "XYZABC"]
    target = before.copy()
    target[0] += 150.0         # out of the workspace: POSE is not held to the ranges, the controller refuses
    epics.caput(ioc + "POSE", target, wait=True)
    epics.caput(ioc + "GO", 1, wait=True, timeout=20)
    assert "move_to" in message(ioc)
    assert caget(ioc + "DMOV", use_monitor=False) == 1
    for axis, val in zip("XYZABC", vals):
        assert caget(f"{ioc}{axis}.SEVR", use_monitor=False) == 2
        assert caget(f"{ioc}{axis}.VAL", use_monitor=False) == pytest.approx(val)
    assert np.allclose(caget(ioc + "POSE:RBV", use_monitor=False), before, atol=2 * UM)


def test_home_and_the_work_frame(ioc, robot):
    x0 = caget(ioc + "X.VAL", use_monitor=False)
    epics.caput(ioc + "X.VAL", x0 + 3.0, wait=True, timeout=20)
    assert epics.caput(ioc + "X.HOMF", 1, wait=True, timeout=20) == 1
    assert caget(ioc + "X.RBV", use_monitor=False) == pytest.approx(robot.home_pose[0] * 1e3, abs=UM)
    assert caget(ioc + "X.ATHM", use_monitor=False) == 1
    z0 = caget(ioc + "Z.RBV", use_monitor=False)
    epics.caput(ioc + "WORK", [0.0, 0.0, -600.0, 0.0, 0.0, 0.0], wait=True)
    try:
        assert caget(ioc + "Z.RBV", use_monitor=False) == pytest.approx(z0 + 600.0, abs=0.01)
    finally:
        epics.caput(ioc + "WORK", [0.0] * 6, wait=True)
