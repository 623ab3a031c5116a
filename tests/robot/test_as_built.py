"""As-built robots drawn from tolerances, and a robot at a temperature."""

from __future__ import annotations

import numpy as np
import pytest

from hexaband.analysis.calibration.params import pinned_dict
from hexaband.errors import ConfigError, InputError
from hexaband.robot import robot_from_dict
from hexaband.robot.tolerances import load_tolerances, perturb_raw


def test_default_tolerances_draw_one_machine_per_seed(robot):
    tolerances = load_tolerances()
    assert {"base_joint", "platform_joint", "core_radius", "thickness", "zero_offset", "youngs_modulus", "mass",
            "centre_of_mass"} <= set(tolerances)
    raw = pinned_dict(robot)
    built = robot_from_dict(perturb_raw(raw, tolerances, 7), "as built")
    again = robot_from_dict(perturb_raw(raw, tolerances, 7), "as built")
    other = robot_from_dict(perturb_raw(raw, tolerances, 8), "as built")
    assert np.array_equal(built.base_joints, again.base_joints)
    assert not np.array_equal(built.base_joints, other.base_joints)
    joints = np.abs(built.base_joints - robot.base_joints)
    assert 0.1e-3 < joints.max() <= 0.3e-3
    assert np.abs(built.core_radius - robot.core_radius).max() <= 0.02e-3
    assert np.abs(built.thickness / robot.thickness - 1).max() <= 0.02
    assert np.abs(built.youngs_modulus / robot.youngs_modulus - 1).max() <= 0.05
    assert np.abs(built.zero_offset - robot.zero_offset).max() <= 0.5e-3
    assert np.array_equal(built.nominal_radius, robot.nominal_radius)    # the count scale is the controller's
    assert built.mass != robot.mass and np.array_equal(built.axes, robot.axes)


def test_tolerance_file_errors_name_the_entry(tmp_path):
    bad = tmp_path / "tol.toml"
    bad.write_text('[base_joint]\ndistribution = "triangle"\nabsolute = 1e-3\n[hinge]\nabsolute = 1\n'
                   '[thickness]\nabsolute = 1e-6\nrelative = 0.01\n')
    with pytest.raises(ConfigError) as info:
        load_tolerances(bad)
    text = str(info.value)
    assert "base_joint.distribution" in text and "hinge" in text and "exactly one of absolute" in text
    with pytest.raises(InputError, match="seed"):
        perturb_raw({}, {}, -1)


def test_robot_at_temperature_expands_bands_and_drums(robot):
    assert robot.at_temperature(20.0) is robot
    warm = robot.at_temperature(22.0)
    assert warm.total_length == pytest.approx(robot.total_length * (1 + 11.5e-6 * 2))
    assert warm.core_radius == pytest.approx(robot.core_radius * (1 + 23e-6 * 2))
    assert np.array_equal(warm.nominal_radius, robot.nominal_radius)
    # Longer bands on fatter drums: the motor must wind in to hold the pose, micrometres per kelvin.
    change = (warm.transmission("full").motor_lengths(robot.home_pose)
              - robot.transmission("full").motor_lengths(robot.home_pose)) / 2.0
    assert np.all((1e-6 < np.abs(change)) & (np.abs(change) < 20e-6))
    with pytest.raises(InputError, match="temperature"):
        robot.at_temperature(float("nan"))
