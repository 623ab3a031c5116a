"""The as-built chain: a campaign on a plant the controller does not know, calibration at the level it
will run at, and the accuracy of the corrected file on that plant."""

from __future__ import annotations

import numpy as np
import pytest

from hexaband.analysis.accuracy import accuracy_map, accuracy_poses
from hexaband.analysis.calibration.campaign import campaign, campaign_poses
from hexaband.analysis.calibration.campaign import _sensitivity
from hexaband.analysis.calibration.files import read_campaign, write_measurements
from hexaband.analysis.calibration.fit import calibrate, cross_validate
from hexaband.analysis.calibration.params import DEFAULT_GROUPS, pinned_dict
from hexaband.robot import robot_from_dict, sample_poses
from hexaband.robot.tolerances import load_tolerances, perturb_raw


@pytest.fixture(scope="module")
def plant(robot):
    return robot_from_dict(perturb_raw(pinned_dict(robot), load_tolerances(), 23), "as built")


def test_campaign_poses_are_more_informative_than_random_ones(robot):
    chosen = campaign_poses(robot, 12, seed=4)
    random = sample_poses(robot, 12, seed=4, position_range=0.06, angle_range=float(np.radians(8.0)))

    def logdet(poses):
        J = _sensitivity(robot, poses, DEFAULT_GROUPS, "full").reshape(-1, 54)
        return np.linalg.slogdet(J.T @ J)[1]

    assert chosen.shape == (12, 6) and logdet(chosen) > logdet(random) + 6.0


def test_campaign_calibration_and_accuracy_on_the_plant(robot, plant, tmp_path):
    poses = campaign_poses(robot, 30, seed=1)
    data = campaign(robot, plant, poses, 5e-6, 10e-6, seed=1)
    path = tmp_path / "meas.csv"
    write_measurements(path, data.counts, data.poses, data.temperatures, {"sigma_position_mm": 0.005})
    counts, measured, temperatures, notes = read_campaign(path)
    assert np.array_equal(counts, data.counts) and notes == {"sigma_position_mm": 0.005}
    assert temperatures == pytest.approx(20.0, abs=0.05)
    result = calibrate(robot, data, level="elastic")
    assert result.converged and result.level == "elastic" and not result.warnings
    assert 0.5 < result.chi2_per_dof < 2.0
    grid = accuracy_poses(robot, points=2)[:8]
    before = accuracy_map(robot, grid, ("elastic",), hysteresis=False, plant=plant).levels["elastic"].figures()
    after = accuracy_map(result.robot, grid, ("elastic",), hysteresis=False, plant=plant).levels["elastic"].figures()
    assert before["rms_position_um"] > 300 and after["rms_position_um"] < 10 and after["rms_angle_urad"] < 30
    held = cross_validate(result.robot, data, level="elastic", folds=3)
    assert held["predicted_position_rms_m"] < 15e-6
