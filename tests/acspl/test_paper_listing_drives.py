"""The paper's program (rebuilt for the robot's numbers, ``hexaband.acspl.paper``) drives the robot in the twin.

The robot is the packaged one with its platform joints moved into the platform plane (the listing
leaves out every z term of the joints). The listing writes point-to-point band lengths into RPOS —
the ideal model — so the platform lands where the full band model says those motor lengths put
it; that prediction, not the commanded pose, is what the test holds it to.
"""

from __future__ import annotations

import copy
import tomllib

import numpy as np
import pytest

import hexaband
from hexaband.robot import default_robot_path, robot_from_dict

from hexaband.acspl.paper import paper_program

TARGETS = np.array([[30.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0, -25.0, 40.0, 0.0, 0.0, 0.0],
                    [15.0, 10.0, 20.0, 8.0, -6.0, 10.0]])      # mm and deg from home


@pytest.fixture(scope="module")
def planar_robot() -> hexaband.Robot:
    raw = copy.deepcopy(tomllib.loads(default_robot_path().read_text(encoding="utf-8")))
    for band in raw["bands"]:
        band["platform_joint"][2] = 0.0
    return robot_from_dict(raw, source="default robot, planar platform joints")


def test_the_listing_moves_the_platform_to_commanded_poses(planar_robot):
    """Each move ends where full.forward(ideal motor lengths of the command) predicts, within 2 µm
    and 0.0005°, and within 1 mm / 0.1° of the command, with no fault.

    Measured: predicted vs feedback 0.06 µm / 3e-5°; command vs feedback 0.07–0.12 mm / up to
    0.012° — the winding and tangent-departure terms the listing leaves out, which the generated
    program compensates."""
    robot = planar_robot
    ideal, full = robot.transmission("ideal"), robot.transmission("full")
    with hexaband.connect("sim", robot=robot) as ctl:
        ctl.load_program(0, paper_program(robot.platform_joints[:, :2] * 1e3, robot.base_joints[:, :2] * 1e3))
        ctl.start(0)
        ctl.sleep(0.05)
        assert ctl.program_status(0)["running"]
        ctl.enable()
        ctl.sleep(0.1)
        assert not ctl.faults
        for offset in TARGETS:
            command = robot.home_pose + np.concatenate([offset[:3] * 1e-3, np.radians(offset[3:])])
            ctl.move_to(command)
            ctl.wait()
            ctl.sleep(0.5)
            assert not ctl.faults, ctl.faults
            predicted = full.forward(ideal.motor_lengths(command), guess=command)
            assert predicted.converged
            feedback = ctl.state().pose_feedback
            assert np.abs(feedback[:3] - predicted.pose[:3]).max() < 2e-6
            assert np.degrees(np.abs(feedback[3:] - predicted.pose[3:])).max() < 5e-4
            assert np.abs(feedback[:3] - command[:3]).max() < 1e-3
            assert np.degrees(np.abs(feedback[3:] - command[3:])).max() < 0.1


def test_read_and_write_by_name_on_the_twin():
    """read/write of axis variables, bits, globals, elements and whole arrays; bad values refused."""
    with hexaband.connect("sim") as ctl:
        ctl.write("VEL(X)", 42.0)
        assert ctl.read("VEL(0)") == 42.0 == ctl.variable("VEL", 0)
        assert ctl.read("X_APOS") == pytest.approx(ctl.robot.home_pose[0] * 1e3)
        assert ctl.read("MST(0).#ENABLED") == 0.0
        ctl.programs.immediate("GLOBAL REAL G(2)(2)")
        ctl.write("G(1)(0)", 7.5)
        assert ctl.read("G(1)(0)") == 7.5
        assert ctl.read("G").tolist() == [[0.0, 0.0], [7.5, 0.0]]
        with pytest.raises(hexaband.errors.InputError):
            ctl.write("VEL(X)", float("inf"))
        with pytest.raises(hexaband.errors.InputError):
            ctl.write("VEL(X); KILL ALL", 1.0)
