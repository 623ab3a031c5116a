"""Calibration (issue 6, item 5): recovery on synthetic data within the noise bound, the
identifiability report, the corrected robot file and the measurement CSV."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

import hexaband as hb
from hexaband.analysis.calibration import Measurements, calibrate, recovery, synthetic_case
from hexaband.analysis.calibration.files import read_measurements, write_measurements, write_robot_file
from hexaband.analysis.calibration.params import DEFAULT_GROUPS, ParameterSet, pinned_dict
from hexaband.cli import app
from hexaband.errors import InputError


def cal_cli(*args):
    """Run ``hexaband ARGS --json`` in-process: (exit code, parsed stdout, result)."""
    result = CliRunner().invoke(app, [str(a) for a in args] + ["--json"])
    parsed = json.loads(result.stdout) if result.exit_code in (0, 1) and result.stdout.strip() else None
    return result.exit_code, parsed, result


@pytest.fixture(scope="module")
def cal_robot() -> hb.Robot:
    return hb.load_robot()


@pytest.fixture(scope="module")
def cal_fit(cal_robot):
    """The default synthetic case (seeded) and its calibration."""
    case = synthetic_case(cal_robot, n_poses=40, seed=0)
    return case, calibrate(cal_robot, case.measurements, case.groups)


def test_recovers_parameters_within_noise_bound(cal_fit):
    case, result = cal_fit
    assert result.converged
    assert result.identifiability.rank == len(result.names) == 54
    assert np.all(np.isfinite(result.std)) and np.all(result.std > 0)
    error = np.abs(result.estimate - case.truth)
    bound = result.bound(4.0)                    # 4σ from the covariance σ²(JᵀJ)⁻¹, per parameter
    assert np.all(error <= bound), [result.names[i] for i in np.flatnonzero(error > bound)]
    # The perturbation was much larger than the bound: the fit really moved the parameters.
    assert np.abs(case.truth - result.nominal).max() > 5 * np.median(bound)
    # The noise model is right: χ²/dof near 1, and the residual down to the pose noise.
    assert 0.7 < result.chi2_per_dof < 1.4
    assert result.residual_rms_after < 0.02 * result.residual_rms_before
    assert result.pose_error_after["position_rms_m"] < 3 * case.measurements.sigma_position * np.sqrt(3)
    summary = recovery(result, case.truth)
    assert summary["within_bound"] and summary["parameter_error_max"] <= summary["noise_bound"]


def test_report_finds_total_length_unidentifiable(cal_robot):
    # A band's total length and its core radius trade exactly (a shift of the drum angle's origin):
    # six null directions, one per band, each naming that band's two parameters.
    groups = ("zero_offset", "core_radius", "total_length")
    case = synthetic_case(cal_robot, n_poses=12, seed=4, groups=groups)
    result = calibrate(cal_robot, case.measurements, groups)
    report = result.identifiability
    assert report.rank == report.n_parameters - 6 == 12
    assert report.condition_number > 1e6
    named = []
    for combo in report.unidentifiable:
        names = set(combo["combination"])
        band = next(iter(names)).split(".")[0]
        assert names == {f"{band}.total_length", f"{band}.core_radius"}
        # δr0 / δL = −t / (2π·r): the radius moves by about a thousandth of the length.
        ratio = combo["combination"][f"{band}.core_radius"] / combo["combination"][f"{band}.total_length"]
        assert -2e-3 < ratio < -0.8e-3
        named.append(band)
    assert sorted(named) == [f"bands[{i}]" for i in range(6)]
    zero = [n.endswith("zero_offset") for n in result.names]
    assert np.all(report.identifiable[zero]) and not np.any(report.identifiable[~np.array(zero)])
    assert np.all(np.isinf(result.std[~np.array(zero)]))


def test_corrected_file_round_trips(cal_fit, tmp_path):
    case, result = cal_fit
    path = write_robot_file(tmp_path / "corrected.toml", result.raw, "calibrated\nby the test")
    loaded = hb.load_robot(path)                 # loads and validates, home reachable
    params = ParameterSet(DEFAULT_GROUPS)
    assert np.array_equal(params.vector(pinned_dict(loaded)), result.estimate)
    assert np.array_equal(loaded.nominal_radius, result.robot.nominal_radius)
    poses = case.measurements.poses[:5]
    np.testing.assert_array_equal(loaded.transmission("full").counts(poses),
                                  result.robot.transmission("full").counts(poses))
    assert path.read_text(encoding="utf-8").startswith("# calibrated\n# by the test\n")


def test_measurement_csv_round_trip_and_errors(cal_fit, tmp_path):
    case, _ = cal_fit
    data = case.measurements
    path = tmp_path / "m.csv"
    write_measurements(path, data.counts, data.poses)
    counts, poses = read_measurements(path)
    np.testing.assert_array_equal(counts, data.counts)
    np.testing.assert_allclose(poses, data.poses, rtol=0, atol=1e-15)
    text = path.read_text().splitlines()
    (tmp_path / "bad.csv").write_text("\n".join([text[0].replace("c_deg", "c")] + text[1:]))
    with pytest.raises(InputError, match="c_deg"):
        read_measurements(tmp_path / "bad.csv")
    (tmp_path / "frac.csv").write_text(text[0] + "\n1.5,2,3,4,5,6,0,0,-600,0,0,0\n")
    with pytest.raises(InputError, match="whole numbers"):
        read_measurements(tmp_path / "frac.csv")


def test_too_few_poses_is_an_input_error(cal_robot, cal_fit):
    case, _ = cal_fit
    few = Measurements(case.measurements.counts[:3], case.measurements.poses[:3], 1e-5, 2e-5)
    with pytest.raises(InputError, match="at least 9 poses"):
        calibrate(cal_robot, few)


def test_cli_synthetic_json_and_real_data(tmp_path):
    csv = tmp_path / "m.csv"
    code, data, _ = cal_cli("calibrate", "--synthetic", "--poses", "30", "--seed", "2",
                             "--save-measurements", csv)
    assert code == 0
    assert data["within_bound"] and data["parameter_error_max"] <= data["noise_bound"]
    assert data["rank"] == data["parameters"] == 54 and data["unidentifiable"] == []
    out = tmp_path / "corrected.toml"
    code, real, _ = cal_cli("calibrate", csv, "--out", out)
    assert code == 0 and real["corrected_file"] == str(out) and "parameter_error_max" not in real
    assert real["residual_rms_after_um"] == pytest.approx(data["residual_rms_after_um"], rel=1e-6)
    hb.load_robot(out)


def test_cli_needs_one_source():
    code, _, result = cal_cli("calibrate")
    assert code == 2 and "give one of a MEASUREMENTS.csv file, --synthetic or --twin" in result.output
