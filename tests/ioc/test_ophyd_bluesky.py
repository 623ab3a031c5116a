"""ophyd EpicsMotor on every pose axis and bluesky plans over the pose IOC; refusals raise."""

from __future__ import annotations

import time

import pytest

from .conftest import caget, epics, message

ophyd = pytest.importorskip("ophyd")
bluesky = pytest.importorskip("bluesky")

from bluesky import RunEngine  # noqa: E402
from bluesky.plans import grid_scan, scan  # noqa: E402
from ophyd import EpicsMotor  # noqa: E402
from ophyd.sim import det  # noqa: E402
from ophyd.utils.errors import LimitError  # noqa: E402

UM = 1e-3   # mm


# ophyd finishes a move's status before it drops its done-subscription; a plan that moves the same
# motor again at once can slip in between and lose the next status. A settle time of a few ms
# (a timer thread finishing the status) closes that window.
SETTLE_S = 0.02


@pytest.fixture(scope="module")
def motors(ioc):
    out = {axis: EpicsMotor(ioc + axis, name=axis.lower(), settle_time=SETTLE_S) for axis in "XYZABC"}
    for m in out.values():
        m.wait_for_connection(timeout=10)
    return out


def _events(plan):
    rows = []
    RunEngine({})(plan, lambda name, doc: rows.append(doc) if name == "event" else None)
    return rows


@pytest.mark.parametrize("axis,step", [("X", 1.0), ("Y", -1.0), ("Z", 1.0), ("A", 0.2), ("B", -0.2), ("C", 0.2)])
def test_each_axis_moves_and_reads_back_the_measured_pose(motors, axis, step):
    m = motors[axis]
    start = m.user_setpoint.get()
    m.set(start + step).wait(timeout=20)
    tolerance = UM if axis in "XYZ" else 1e-3     # deg: the settle rule bounds the joints' motion to 1 µm
    assert abs(m.position - (start + step)) <= tolerance
    m.set(start).wait(timeout=20)


def test_scan_over_x_reads_back_within_a_micrometre(motors):
    rows = _events(scan([det], motors["X"], -4, 4, 5))
    assert len(rows) == 5
    for row in rows:
        assert abs(row["data"]["x"] - row["data"]["x_user_setpoint"]) <= UM


def test_grid_scan_over_x_and_a(motors):
    x, a = motors["X"], motors["A"]
    rows = _events(grid_scan([det], x, -2, 2, 3, a, -0.5, 0.5, 3))
    assert len(rows) == 9
    for row in rows:
        assert abs(row["data"]["x"] - row["data"]["x_user_setpoint"]) <= UM
        assert abs(row["data"]["a"] - row["data"]["a_user_setpoint"]) <= 1e-3
    x.set(0.0).wait(timeout=20)
    a.set(0.0).wait(timeout=20)


def test_a_move_beyond_the_workspace_is_refused_before_it_is_sent(motors):
    a = motors["A"]
    with pytest.raises(LimitError):
        a.set(a.high_limit_travel.get() + 1.0)


def test_a_move_the_controller_refuses_raises_with_the_reason(ioc, motors):
    x = motors["X"]
    before = x.position
    epics.caput(ioc + "ENABLE", 0, wait=True)
    try:
        status = x.set(before + 1.0)
        t0 = time.monotonic()
        with pytest.raises(Exception) as info:
            status.wait(timeout=20)
        assert "Timeout" not in type(info.value).__name__ and time.monotonic() - t0 < 5
        assert "enabled" in message(ioc)
        assert caget(ioc + "X.SEVR", use_monitor=False) == 2
        assert abs(x.position - before) < UM
    finally:
        epics.caput(ioc + "ENABLE", 1, wait=True)
    x.set(before).wait(timeout=20)        # the next accepted move clears the alarm
    assert caget(ioc + "X.SEVR", use_monitor=False) == 0
    assert message(ioc) == ""


def test_emergency_stop_latches_until_cleared(ioc, motors):
    x = motors["X"]
    epics.caput(ioc + "ESTOP", 1, wait=True)
    time.sleep(0.3)
    assert caget(ioc + "ESTOP", use_monitor=False) == 1
    assert caget(ioc + "FAULT", use_monitor=False) > 0
    assert "emergency stop" in str(caget(ioc + "FAULT:MSG", as_string=True, use_monitor=False))
    with pytest.raises(Exception):
        x.set(x.position + 1.0).wait(timeout=20)
    assert "emergency stop" in message(ioc)
    epics.caput(ioc + "CLEAR", 1, wait=True)
    epics.caput(ioc + "ENABLE", 1, wait=True)
    time.sleep(0.3)
    assert caget(ioc + "ESTOP", use_monitor=False) == 0
    assert caget(ioc + "FAULT", use_monitor=False) == 0
    x.set(x.user_setpoint.get() + 0.5).wait(timeout=20)
    x.set(x.user_setpoint.get() - 0.5).wait(timeout=20)
