"""The generated thermal level: the elastic program on bands and drums expanded to HXTEMP."""

from __future__ import annotations

import numpy as np

import hexaband
from hexaband.acspl.generator import generate_connect_program
from hexaband.robot import sample_poses
from hexaband.control.codes import POSE_AXES
from hexaband.units import user_from_pose


def test_thermal_program_follows_hxtemp():
    """RPOS equals the elastic level of the robot at HXTEMP (to 1e-9 mm), and 5 K move it by micrometres."""
    robot = hexaband.load_robot()
    text = generate_connect_program(robot, "thermal")
    assert "HXTEMP = 20.0" in text and "model level: thermal" in text
    ctl = hexaband.connect("sim", robot=robot)
    ctl.load_program(0, text)
    ctl.start(0)
    ctl.sleep(0.02)
    assert ctl.program_status(0)["error"] is None
    poses = sample_poses(robot, 3, seed=5, position_range=0.05, angle_range=0.1)
    for temperature in (20.0, 25.0):
        ctl.write("HXTEMP", temperature)
        want = robot.at_temperature(temperature).transmission("elastic").motor_lengths(poses) * 1e3
        for pose, w in zip(poses, want):
            for axis, value in zip(POSE_AXES, user_from_pose(pose)):
                ctl.set_position("APOS", axis, float(value))
            ctl.sleep(0.002)
            got = np.array([ctl.state().motor_lengths_command[i] for i in range(6)]) * 1e3
            assert np.abs(got - w).max() <= 1e-9
    cold = robot.transmission("elastic").motor_lengths(poses)
    warm = robot.at_temperature(25.0).transmission("elastic").motor_lengths(poses)
    assert 10e-6 < np.abs(warm - cold).max() < 200e-6


def test_the_temperature_input_feeds_hxtemp_from_the_plant():
    """AIN(0) is the twin's temperature sensor (°C, with its lag): a buffer that copies it into HXTEMP
    makes the generated thermal program command the robot at the plant's temperature; AIN is read-only."""
    robot = hexaband.load_robot()
    ctl = hexaband.connect("sim", robot=robot, temperature=26.0)
    ctl.load_program(0, generate_connect_program(robot, "thermal"))
    ctl.load_program(1, "WHILE 1\n  HXTEMP = AIN(0)\nEND\n")
    ctl.start(0)
    ctl.sleep(0.02)
    ctl.start(1)
    ctl.sleep(30.0)                                   # the sensor's lag is 2 s
    reading = float(ctl.terminal("?AIN(0)"))
    assert abs(reading - 26.0) < 0.05 and abs(reading - ctl.state().temperature) < 0.05
    assert float(ctl.terminal("?AIN(1)")) == 0.0 and ctl.terminal("AIN(0) = 3").startswith("?")
    assert abs(ctl.read("HXTEMP") - 26.0) < 0.05
    want = robot.at_temperature(ctl.read("HXTEMP")).transmission("elastic").motor_lengths(robot.home_pose)
    got = ctl.state().motor_lengths_command
    assert ctl.program_status(0)["error"] is None and np.abs(got - want).max() < 1e-9
