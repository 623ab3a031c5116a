"""Calibration of the band stiffness: from the twin's own stretch, and the report when poses do not excite it."""

from __future__ import annotations

import numpy as np
import pytest

import hexaband as hb
from hexaband.analysis.calibration import calibrate, measure, recovery, synthetic_case, write_robot_file
from hexaband.analysis.calibration.twin import twin_measurements
from hexaband.robot import robot_from_dict, sample_poses

E_TRUE = 2.0e11        # Pa, the packaged robot's (and so the twin's) bands


@pytest.fixture(scope="module")
def robot():
    return hb.load_robot()


@pytest.fixture(scope="module")
def twin_data(robot):
    poses = sample_poses(robot, 10, seed=1, position_range=0.06, angle_range=0.14)
    return twin_measurements(robot, poses, sigma_position=1e-7, sigma_angle=1e-7, settle=0.5)


def _softer(robot, modulus):
    raw = robot.config.model_dump()
    raw["bands"] = [{**b, "youngs_modulus": modulus} for b in raw["bands"]]
    return robot_from_dict(raw)


def test_twin_stiffness_recovered_from_a_wrong_file(robot, twin_data, tmp_path):
    nominal = _softer(robot, 1.7e11)                       # the file says 15 % softer than the bands are
    result = calibrate(nominal, twin_data, ("zero_offset", "youngs_modulus"))
    assert result.elastic and result.converged
    moduli = np.array([b["youngs_modulus"] for b in result.raw["bands"]])
    np.testing.assert_allclose(moduli, E_TRUE, rtol=0.02)
    assert result.residual_rms_after < 0.1e-6 < 1e-6 < result.residual_rms_before
    assert result.pose_error_after["position_max_m"] < 0.5e-6
    path = write_robot_file(tmp_path / "calibrated.toml", result.raw)
    np.testing.assert_allclose(hb.load_robot(path).youngs_modulus, moduli)


def test_inextensible_model_cannot_explain_the_twin(robot, twin_data):
    # Zero offsets alone absorb the mean stretch but not its pose-to-pose change (µm against 0.02 µm).
    rigid = calibrate(robot, twin_data, ("zero_offset",))
    elastic = calibrate(robot, twin_data, ("zero_offset", "youngs_modulus"))
    assert not rigid.elastic
    assert rigid.residual_rms_after > 1e-6 > 20 * elastic.residual_rms_after


def test_unexcited_stiffness_is_kept_and_reported(robot):
    # Every pose at home: the tensions never change, so E trades exactly with the zero offset. The fit
    # keeps each modulus as in the file, says why, and identifies the zero offsets alone.
    poses = np.repeat(robot.home_pose[None], 4, axis=0)
    data = measure(robot, poses, 1e-7, 1e-7, seed=0, elastic=True)
    result = calibrate(robot, data, ("zero_offset", "youngs_modulus"))
    assert result.elastic and not any(n.endswith("youngs_modulus") for n in result.names)
    assert result.identifiability.rank == 6 and result.converged
    assert any("youngs_modulus kept as in the file" in w and "bands[5].youngs_modulus" in w
               for w in result.warnings)
    assert result.residual_rms_after < 1e-7
    moduli = [b["youngs_modulus"] for b in result.raw["bands"]]
    assert moduli == list(robot.youngs_modulus)


def test_synthetic_stiffness_recovery(robot):
    case = synthetic_case(robot, n_poses=30, seed=4, sigma_position=1e-6, sigma_angle=2e-6,
                          groups=("zero_offset", "youngs_modulus"))
    result = calibrate(robot, case.measurements, case.groups)
    assert recovery(result, case.truth)["within_bound"]
    stiff = np.array([n.endswith("youngs_modulus") for n in result.names])
    assert np.all(result.std[stiff] < 0.05 * E_TRUE)
