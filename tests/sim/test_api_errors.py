"""Bad input to the twin's API: each call raises the right exception with a message that names the
item and the value, and leaves every state array of the twin as it was — nothing moves."""

from __future__ import annotations

import numpy as np
import pytest

from hexaband.errors import InputError
from hexaband.sim import ControllerError
from hexaband.control import codes as B


def home_with(robot, index: int, value) -> np.ndarray:
    """The home pose with one entry replaced (by anything, for bad input)."""
    pose = robot.home_pose.astype(object)
    pose[index] = value
    return pose



def near_home(robot) -> np.ndarray:
    """A reachable target: home + 10 mm in x."""
    return robot.home_pose + np.array([0.01, 0, 0, 0, 0, 0])

BAD_CALLS = [
    # move_to: the pose
    pytest.param(lambda c: c.move_to(home_with(c.robot, 2, np.nan)), ["pose[2] = nan", "not finite"], id="pose-nan"),
    pytest.param(lambda c: c.move_to(home_with(c.robot, 4, -np.inf)), ["pose[4] = -inf", "not finite"], id="pose-inf"),
    pytest.param(lambda c: c.move_to(c.robot.home_pose[:5]), ["pose: shape (5,)", "6 entries"], id="pose-5"),
    pytest.param(lambda c: c.move_to(np.tile(c.robot.home_pose, (2, 1))), ["pose: shape (2, 6)", "one pose"],
                 id="pose-2x6"),
    pytest.param(lambda c: c.move_to(home_with(c.robot, 0, "left")), ["pose: cannot read", "'left'"], id="pose-text"),
    pytest.param(lambda c: c.move_to(5.0), ["pose: shape ()"], id="pose-scalar"),
    # move_to: the limits
    pytest.param(lambda c: c.move_to(near_home(c.robot), limits={"speed": 10.0}), ["limits: 'speed' not known",
                 "translation_velocity"], id="limits-key"),
    pytest.param(lambda c: c.move_to(near_home(c.robot), limits={"translation_velocity": -5.0}),
                 ["translation_velocity = -5.0", "positive"], id="limits-negative"),
    pytest.param(lambda c: c.move_to(near_home(c.robot), limits={"rotation_jerk": np.nan}),
                 ["rotation_jerk = nan"], id="limits-nan"),
    pytest.param(lambda c: c.move_to(near_home(c.robot), limits={"translation_acceleration": 0.0}),
                 ["translation_acceleration = 0.0"], id="limits-zero"),
    # move_axes
    pytest.param(lambda c: c.move_axes([9], [1.0]), ["axes [9]", "0..7"], id="move_axes-axis"),
    pytest.param(lambda c: c.move_axes([0, 0], [1.0, 2.0]), ["axes [0, 0]", "distinct"], id="move_axes-repeated"),
    pytest.param(lambda c: c.move_axes([0, 1], [1.0]), ["axes [0, 1]", "got 1 positions"], id="move_axes-count"),
    pytest.param(lambda c: c.move_axes([3], [np.nan]), ["positions [nan]", "finite"], id="move_axes-nan"),
    # sleep
    pytest.param(lambda c: c.sleep(-0.1), ["sleep: -0.1 s", "≥ 0"], id="sleep-negative"),
    pytest.param(lambda c: c.sleep(np.nan), ["sleep: nan s"], id="sleep-nan"),
    pytest.param(lambda c: c.sleep(np.inf), ["sleep: inf s"], id="sleep-inf"),
    # variable / set_variable: names and axes
    pytest.param(lambda c: c.variable("SPEED", 0), ["variable 'SPEED' not known", "APOS"], id="variable-name"),
    pytest.param(lambda c: c.variable("APOS", 8), ["APOS(8)", "0..7"], id="variable-axis-8"),
    pytest.param(lambda c: c.variable("FPOS", -1), ["FPOS(-1)", "0..7"], id="variable-axis-negative"),
    pytest.param(lambda c: c.variable("PE", "Q"), ["PE('Q')", "XYZTABCD"], id="variable-axis-letter"),
    pytest.param(lambda c: c.variable("PE", "XY"), ["PE('XY')"], id="variable-axis-letters"),
    pytest.param(lambda c: c.set_variable("VEL", 8, 50.0), ["VEL(8)", "0..7"], id="set_variable-axis-8"),
    pytest.param(lambda c: c.set_variable("ACC", -3, 50.0), ["ACC(-3)", "0..7"], id="set_variable-axis-negative"),
    pytest.param(lambda c: c.set_variable("SPEED", 0, 50.0), ["'SPEED' not known"], id="set_variable-name"),
    pytest.param(lambda c: c.variable("APOS", 1.5), ["APOS(1.5)"], id="variable-axis-1.5"),
    pytest.param(lambda c: c.set_variable("VEL", 1.5, 50.0), ["VEL(1.5)"], id="set_variable-axis-1.5"),
    # set_variable: read-only variables and values
    *[pytest.param(lambda c, n=name: c.set_variable(n, 0, 1.0), [f"{name}(0) is read-only", "writable"],
                   id=f"read-only-{name}")
      for name in ("APOS", "RPOS", "FPOS", "FVEL", "PE", "MST", "FAULT", "MERR", "EFAC", "MFLAGS")],
    pytest.param(lambda c: c.set_variable("VEL", 0, 0.0), ["VEL(0) = 0.0", "> 0"], id="VEL-zero"),
    pytest.param(lambda c: c.set_variable("CERRV", 1, -0.5), ["CERRV(1) = -0.5", "> 0"], id="CERRV-negative"),
    pytest.param(lambda c: c.set_variable("KDEC", 2, np.inf), ["KDEC(2) = inf", "finite"], id="KDEC-inf"),
    pytest.param(lambda c: c.set_variable("SLLIMIT", 0, 1200.0), ["SLLIMIT(0) = 1200.0", "below SRLIMIT(0) = 1200.0"],
                 id="SLLIMIT-equal-SRLIMIT"),
    pytest.param(lambda c: c.set_variable("SLLIMIT", 4, 1500.0), ["SLLIMIT(4) = 1500.0", "below SRLIMIT(4) = 1200.0"],
                 id="SLLIMIT-above-SRLIMIT"),
    pytest.param(lambda c: c.set_variable("SRLIMIT", 5, 250.0), ["SRLIMIT(5) = 250.0", "above SLLIMIT(5) = 300.0"],
                 id="SRLIMIT-below-SLLIMIT"),
    # set_connect
    pytest.param(lambda c: c.set_connect(8, None), ["set_connect axis 8", "0..7"], id="set_connect-axis"),
    pytest.param(lambda c: c.set_connect(1.5, None), ["axis 1.5"], id="set_connect-axis-1.5"),
    # inject_fault
    pytest.param(lambda c: c.inject_fault("fire", 1), ["kind 'fire' not known", "drive"], id="fault-kind"),
    pytest.param(lambda c: c.inject_fault("drive", 0), ["band 0", "1..6"], id="fault-band-0"),
    pytest.param(lambda c: c.inject_fault("encoder", 7), ["band 7", "1..6"], id="fault-band-7"),
    pytest.param(lambda c: c.inject_fault("left_limit"), ["band None", "left_limit"], id="fault-band-missing"),
    pytest.param(lambda c: c.inject_fault("drive", 2.5), ["band 2.5"], id="fault-band-2.5"),
    # record
    pytest.param(lambda c: c.record(["time"], period=0.0015), ["period 0.0015 s", "whole number of cycles"],
                 id="record-period"),
    pytest.param(lambda c: c.record(["time"], period=0.0), ["period 0.0 s"], id="record-period-zero"),
    pytest.param(lambda c: c.record(["time"], flush_every=0), ["flush_every 0"], id="record-flush"),
]


@pytest.mark.parametrize("call, fragments", BAD_CALLS)
def test_bad_input_raises_input_error_naming_it(enabled_ctl, snapshot, call, fragments):
    """InputError whose message holds the item and the value given; the twin is left as it was."""
    before = snapshot(enabled_ctl)
    with pytest.raises(InputError) as refused:
        call(enabled_ctl)
    for fragment in fragments:
        assert fragment in str(refused.value)
    before.assert_nothing_moves(enabled_ctl)


def test_set_connect_while_enabled_is_refused_with_1078(enabled_ctl, snapshot):
    """Changing a motor axis's CONNECT while its motor is enabled raises ControllerError ?1078 naming
    MFLAGS of that axis; the default band transmission stays in place."""
    before = snapshot(enabled_ctl)
    with pytest.raises(ControllerError) as refused:
        enabled_ctl.set_connect(4, lambda apos: apos[4])
    assert refused.value.code == B.MFLAGS_WHILE_ENABLED and "MFLAGS(4)" in str(refused.value)
    assert str(refused.value).startswith("?1078")
    assert enabled_ctl.variable("MFLAGS", 4) == 0.0
    before.assert_nothing_moves(enabled_ctl)


def test_motion_on_disabled_motors_is_refused_with_3254(ctl, snapshot):
    """move_to and move_axes of a pose axis with the motors disabled raise ControllerError ?3254
    naming the disabled axes; nothing changes."""
    target = ctl.robot.home_pose + np.array([0.01, 0, 0, 0, 0, 0])
    before = snapshot(ctl)
    for command in (lambda: ctl.move_to(target), lambda: ctl.move_axes([0], [10.0])):
        with pytest.raises(ControllerError) as refused:
            command()
        assert refused.value.code == B.MOTOR_DISABLED and "[0, 1, 2, 4, 5, 6]" in str(refused.value)
    before.assert_nothing_moves(ctl)


def test_move_during_a_move_is_refused_with_3065(enabled_ctl, snapshot):
    """A second move_to while one runs raises ControllerError ?3065 and does not disturb the first,
    which ends on its own target."""
    ctl = enabled_ctl
    first = ctl.robot.home_pose + np.array([0.01, 0, 0, 0, 0, 0])
    ctl.move_to(first)
    ctl.sleep(0.05)
    before = snapshot(ctl)
    with pytest.raises(ControllerError) as refused:
        ctl.move_to(ctl.robot.home_pose + np.array([0, 0.01, 0, 0, 0, 0]))
    assert refused.value.code == B.MOTION_IN_PROGRESS and "motion in progress" in str(refused.value)
    assert before.changed(ctl) == []
    ctl.wait()
    assert np.allclose(ctl.state().pose_command, first, rtol=0, atol=1e-12)
    assert not ctl.faults
