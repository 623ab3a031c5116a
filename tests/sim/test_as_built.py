"""The twin as built: a plant that differs from the robot file, the enable ramp, temperature."""

from __future__ import annotations

import numpy as np
import pytest

import hexaband
from hexaband.analysis.calibration.params import pinned_dict
from hexaband.control.recording import channel_unit
from hexaband.errors import InputError
from hexaband.robot import robot_from_dict
from hexaband.robot.tolerances import load_tolerances, perturb_raw
from hexaband.sim import engine as E


@pytest.fixture(scope="module")
def as_built(robot):
    return robot_from_dict(perturb_raw(pinned_dict(robot), load_tolerances(), 5), "as built")


def test_default_plant_is_the_robot(robot):
    ctl = hexaband.connect("sim", robot=robot)
    assert ctl.plant is robot and ctl.belief.record is ctl.machine.record


def test_controller_knows_only_its_file(robot, as_built):
    """Counts pass, the belief does not: the feedback pose is the file's reading of the plant's counts,
    far from the true pose; enabling neither moves the platform nor slackens a band."""
    ctl = hexaband.connect("sim", robot=robot, plant=as_built, compensation="elastic")
    before = ctl.state()
    assert np.linalg.norm(before.pose_feedback[:3] - before.pose_true[:3]) > 100e-6
    ctl.enable()
    lowest = np.inf
    for _ in range(10):
        ctl.sleep(0.05)
        lowest = min(lowest, float(ctl.state().band_force.min()))
    state = ctl.state()
    assert not state.faults and lowest > robot.force_limits[:, 0].max()
    assert np.linalg.norm(state.pose_true[:3] - before.pose_true[:3]) < 5e-6
    read = robot.transmission("elastic").pose_from_counts(state.motor_counts, guess=state.pose_feedback)
    assert np.abs(read.pose - state.pose_feedback).max() < 1e-9
    target = robot.home_pose + [0.02, -0.01, 0.01, 0.05, 0.0, 0.03]
    ctl.move_to(target)
    ctl.wait()
    ctl.sleep(0.5)
    state = ctl.state()
    assert np.abs(state.pose_feedback - target).max() < 5e-6          # it believes it got there
    assert np.linalg.norm(state.pose_true[:3] - target[:3]) > 100e-6   # the machine as built did not


def test_plant_must_keep_the_wiring(robot):
    raw = pinned_dict(robot)
    raw["bands"][0]["axis"], raw["bands"][1]["axis"] = raw["bands"][1]["axis"], raw["bands"][0]["axis"]
    with pytest.raises(InputError, match="wiring"):
        hexaband.connect("sim", robot=robot, plant=robot_from_dict(raw, "rewired"))


def test_enabling_a_motor_after_the_others_ramps_its_reference(robot):
    ctl = hexaband.connect("sim", robot=robot)
    ctl.enable()
    ctl.move_to(robot.home_pose + [0.01, 0.0, 0.0, 0.0, 0.0, 0.0])
    ctl.wait()
    ctl.disable(axes=[int(robot.axes[0])], force=True)
    ctl.theta[0] += 4e-4        # its braked drum turned by hand: about 10 µm of band
    ctl.sleep(0.05)
    off = ctl.mot[0, E.FPOS_PREV]
    ctl.enable(axes=[int(robot.axes[0])])
    ramp = float(ctl.mot[0, E.RAMP])
    assert abs(ramp) > 1e-6
    assert ctl.axr[robot.axes[0], E.RPOS] * 1e-3 == pytest.approx(off, abs=1e-12)   # no step at enable
    ctl.sleep(0.001)
    assert abs(ctl.mot[0, E.RAMP]) == pytest.approx(abs(ramp) - E.ENABLE_RAMP_RATE * ctl.cycle_time, abs=1e-12)
    ctl.sleep(abs(ramp) / E.ENABLE_RAMP_RATE + 0.2)
    assert ctl.mot[0, E.RAMP] == 0.0 and not ctl.state().faults


def test_warm_plant_drifts_and_the_thermal_level_follows_it(robot):
    """At 25 °C the bands and drums expand: elastic commands leave the platform micrometres off, the
    thermal level (from the temperature channel) puts it back."""
    target = robot.home_pose + [0.01, 0.0, -0.01, 0.0, 0.02, 0.0]
    errors = {}
    for level in ("elastic", "thermal"):
        ctl = hexaband.connect("sim", robot=robot, compensation=level, temperature=25.0)
        ctl.enable()
        ctl.move_to(target)
        ctl.wait()
        ctl.sleep(1.0)
        state = ctl.state()
        assert state.temperature == pytest.approx(25.0, abs=0.05)
        errors[level] = float(np.linalg.norm(state.pose_true[:3] - target[:3]))
    assert errors["elastic"] > 10e-6 and errors["thermal"] < 2e-6


def test_temperature_channel_lags_and_schedules_are_checked(robot, tmp_path):
    """The channel follows a 2 K step with its first-order lag (2 s): half a second on it reads a
    fraction 1 − e^(−t/τ) of the way, after ten lags the step."""
    ctl = hexaband.connect("sim", robot=robot, temperature=lambda t: 20.0 if t < 0.5 else 22.0)
    for _ in range(10):
        ctl.sleep(0.1)
    lag = robot.config.controller.temperature_lag
    assert ctl.temperature == 22.0
    assert 22.0 - 2.0 * np.exp(-0.4 / lag) < ctl.state().temperature < 22.0 - 2.0 * np.exp(-0.7 / lag)
    ctl.sleep(10 * lag)
    assert ctl.state().temperature == pytest.approx(22.0, abs=0.03)
    schedule = tmp_path / "t.csv"
    schedule.write_text("time_s,temperature_c\n0,20\n10,21\n")
    ctl = hexaband.connect("sim", robot=robot, temperature=schedule)
    ctl.sleep(5.0)
    assert ctl.temperature == pytest.approx(20.5)
    schedule.write_text("time_s,temperature_c\n0,20\n0,21\n")
    with pytest.raises(InputError, match="increasing"):
        hexaband.connect("sim", robot=robot, temperature=schedule)
    with pytest.raises(InputError, match="temperature"):
        hexaband.connect("sim", robot=robot, temperature="warm")


def test_temperature_channel_is_recorded(robot):
    ctl = hexaband.connect("sim", robot=robot, temperature=lambda t: 20.0 + 0.1 * t)
    rec = ctl.record(["time", "temperature(1)"])
    ctl.sleep(15.0)
    rec.stop()
    data = rec.data
    assert channel_unit("temperature(1)") == "degC"
    t, reading = np.asarray(data["time"]), np.asarray(data["temperature(1)"])
    # The reading trails the ramp by its lag (2 s: 0.2 K) and carries 5 mK of noise.
    lag = robot.config.controller.temperature_lag
    late = t > 10.0
    assert np.abs(reading[late] - (20.0 + 0.1 * (t[late] - lag))).max() < 0.2
