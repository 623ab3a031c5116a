"""Referencing on the twin (hexaband.motion.homing): index pulses from the encoder position, the search,
the latch and the zero offsets written to a copy of the robot file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import hexaband
from hexaband.errors import HexabandError
from hexaband.motion.homing import IndexEncoders, ReferencingError, reference, write_zero_offsets


@pytest.fixture(scope="module")
def robot():
    return hexaband.load_robot()


def test_index_pulses_sit_one_motor_turn_apart_at_the_set_angle(robot):
    enc = IndexEncoders(robot, np.radians([0, 30, 60, 90, 120, 150]))
    k = np.full(6, 12)
    m = enc.pulse_length(k)
    assert np.allclose(np.mod(enc.shaft_angle(m), 2 * np.pi), np.radians([0, 30, 60, 90, 120, 150]), atol=1e-9)
    turn = enc.pulse_length(k + 1) - m
    assert np.allclose(turn, 2 * np.pi * robot.nominal_radius / 3.0)        # belt ratio 3: 54.8 mm of band
    passed, which = enc.crossed(m - 1e-4, m + 1e-4)
    assert passed.all() and np.array_equal(which, k)
    passed, _ = enc.crossed(m + 1e-4, m + 2e-4)
    assert not passed.any()
    passed, which = enc.crossed(m + 1e-4, m - 1e-4)                         # also moving down
    assert passed.all() and np.array_equal(which, k)


def test_reference_latches_each_motor_at_its_index_and_returns_home(robot, tmp_path):
    angles = np.radians([10, 50, 90, 130, 170, 210])
    enc = IndexEncoders(robot, angles)
    ctl = hexaband.connect("sim", robot=robot, realtime=False)
    ctl.enable()
    seen = []
    result = reference(ctl, robot, enc, on_progress=seen.append)
    assert {s["phase"] for s in seen} >= {"approach", "search", "return"}
    zero = np.array(result.zero_offset_m)
    assert np.allclose(np.mod(enc.shaft_angle(zero), 2 * np.pi), angles, atol=1e-9)    # count 0 at the index
    # The latch pose: the model's motor lengths there are the pulse's (to the servo's following error).
    tx = robot.transmission("full")
    at_latch = np.array([tx.motor_lengths(np.array(p))[i] for i, p in enumerate(result.latch_pose)])
    assert np.allclose(at_latch, zero, atol=2e-5)
    assert np.allclose(ctl.state().pose_command, robot.home_pose, atol=1e-9) and not ctl.faults
    copy = write_zero_offsets(Path(robot.source), result.zero_offset_m, tmp_path / "robot.toml")
    again = hexaband.load_robot(copy)
    assert np.allclose(again.zero_offset, zero, atol=1e-12)
    assert np.allclose(again.base_joints, robot.base_joints)               # nothing else changed
    rewritten = write_zero_offsets(copy, list(zero + 1e-3), tmp_path / "robot2.toml")   # replaces, no duplicates
    assert np.allclose(hexaband.load_robot(rewritten).zero_offset, zero + 1e-3, atol=1e-12)


def test_a_sweep_too_short_names_the_bands_without_an_index(robot):
    ctl = hexaband.connect("sim", robot=robot, realtime=False)
    ctl.enable()
    with pytest.raises(ReferencingError, match="no index pulse on band"):
        reference(ctl, robot, travel=0.001)


def test_write_zero_offsets_needs_one_per_band(robot, tmp_path):
    with pytest.raises(HexabandError, match="offsets"):
        write_zero_offsets(Path(robot.source), [0.0] * 5, tmp_path / "robot.toml")
