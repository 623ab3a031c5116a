"""Default fault responses (FDEF): a software limit kills the motion and keeps the motors enabled,
its bit follows the axis back inside; with its FDEF bit cleared the fault only latches."""

from __future__ import annotations

import numpy as np
import pytest

import hexaband
from hexaband.control import codes as B
from hexaband.sim import engine as E


@pytest.fixture
def ctl(robot):
    c = hexaband.connect("sim", robot=robot)
    c.enable()
    yield c
    c.close()


def _limit_band_one(ctl) -> float:
    """SRLIMIT of motor axis 0 just above its present length (mm); returns that length."""
    length = float(ctl.read("RPOS(0)"))
    ctl.write("SRLIMIT(0)", length + 0.2)
    return length


def _outward(ctl) -> float:
    """An x move (mm) that lengthens band 1 by more than 0.2 mm."""
    for dx in (10.0, -10.0):
        pose = ctl.robot.home_pose + np.array([dx * 1e-3, 0, 0, 0, 0, 0])
        if ctl.robot.transmission("full").motor_lengths(pose)[0] * 1e3 > float(ctl.read("RPOS(0)")) + 1:
            return dx
    raise AssertionError("no x move lengthens band 1")


def test_a_software_limit_kills_the_motion_and_the_motors_stay_enabled(ctl):
    _limit_band_one(ctl)
    dx = _outward(ctl)
    ctl.move_axes([0], [dx])
    ctl.wait()
    assert int(ctl.read("FAULT(0)")) & B.FAULT_SRL and int(ctl.read("MERR(0)")) == B.MERR_SOFT_RIGHT_LIMIT
    assert abs(float(ctl.read("APOS(0)"))) < abs(dx) - 1.0          # killed on the way
    assert ctl.enabled.all()
    ctl.move_axes([0], [0.0])                                      # back inside: allowed
    ctl.wait()
    assert int(ctl.read("FAULT(0)")) & B.FAULT_SRL == 0 and ctl.faults == []
    assert float(ctl.read("APOS(0)")) == pytest.approx(0.0, abs=1e-9)
    assert int(ctl.read("MERR(0)")) == B.MERR_SOFT_RIGHT_LIMIT      # the reason stays until FCLEAR
    ctl.clear_faults()
    assert int(ctl.read("MERR(0)")) == 0


def test_with_its_fdef_bit_cleared_the_fault_only_latches(ctl):
    _limit_band_one(ctl)
    dx = _outward(ctl)
    ctl.terminal("FDEF(0).#SRL = 0")
    assert int(ctl.read("FDEF(0)")) & B.FAULT_SRL == 0 and int(ctl.read("FDEF(1)")) == -1
    ctl.move_axes([0], [dx])
    ctl.wait()
    assert int(ctl.read("FAULT(0)")) & B.FAULT_SRL
    assert float(ctl.read("APOS(0)")) == pytest.approx(dx, abs=1e-9)   # no response: the move ran
    assert ctl.enabled.all() and not ctl.glob[E.STOPPING]


def test_a_fault_that_disables_still_disables(ctl):
    ctl.move_axes([0], [5.0])
    ctl.sleep(0.05)
    ctl.inject_fault("drive", 1)
    ctl.wait()
    ctl.sleep(0.3)
    assert not ctl.enabled.any()
