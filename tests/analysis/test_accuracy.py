"""The accuracy map on the twin: the full level leaves the bands' elastic stretch, and the map says so."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

import hexaband as hb
from hexaband.analysis.accuracy import accuracy_map, accuracy_poses, pose_error, twin_levels
from hexaband.analysis.accuracy.map import twin_can_rest
from hexaband.analysis.stiffness import band_stiffness, linearise_bands
from hexaband.cli import app
from hexaband.errors import InputError

OFFSETS = np.array([[0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                    [0.05, -0.04, 0.03, 0.0, 0.0, 0.0],
                    [0.0, 0.0, 0.0, 0.1, -0.1, 0.05]])


@pytest.fixture(scope="module")
def robot():
    return hb.load_robot()


@pytest.fixture(scope="module")
def full_map(robot):
    return accuracy_map(robot, robot.home_pose + OFFSETS, levels=("full",), settle=1.0)


def test_full_level_leaves_the_static_stretch(robot, full_map):
    # The bands stretch by f·l/EA under their static tension; the platform sits J⁻¹·stretch away.
    poses = robot.home_pose + OFFSETS
    bands = linearise_bands(robot, poses)
    stretch = bands.tension / band_stiffness(robot, bands.free_length)
    twist = np.linalg.solve(bands.jacobian, stretch[..., None])[..., 0]
    acc = full_map.levels["full"]
    assert acc.faults == []
    np.testing.assert_allclose(acc.position_error, np.linalg.norm(twist[:, :3], axis=1), rtol=0.05, atol=0.5e-6)
    np.testing.assert_allclose(acc.angle_error, np.linalg.norm(twist[:, 3:], axis=1), rtol=0.05, atol=2e-6)
    assert 10e-6 < acc.position_error.max() < 40e-6          # the 14–17 µm, more off home


def test_elastic_level_reaches_the_micrometre(robot):
    # Compensating the stretch leaves friction and the model's linearisation: the 2 µm, 10 µrad.
    result = accuracy_map(robot, robot.home_pose + OFFSETS, levels=("full", "elastic"), settle=1.0,
                          hysteresis=False)
    elastic, full = result.levels["elastic"], result.levels["full"]
    assert elastic.faults == [] and "elastic" in twin_levels()
    assert elastic.position_error.max() < 2e-6 and elastic.angle_error.max() < 10e-6
    assert np.all(elastic.position_error < 0.2 * full.position_error)


def test_figures_and_json_keys(full_map):
    d = full_map.as_dict()
    full = d["levels"]["full"]
    err = full_map.levels["full"].position_error
    assert full["max_position_um"] == pytest.approx(err.max() * 1e6)
    assert full["rms_position_um"] == pytest.approx(np.sqrt(np.mean(err ** 2)) * 1e6)
    assert full["max_position_mm"] == pytest.approx(full["max_position_um"] / 1e3)
    assert full["max_angle_deg"] == pytest.approx(np.degrees(full["max_angle_urad"] * 1e-6))
    assert full["max_angle_urad"] >= full["rms_angle_urad"] > 0
    json.dumps(d)


def test_hysteresis_is_the_friction_band(full_map):
    # Approached from the other side, the same command rests within about a micrometre: drum friction.
    loop = full_map.hysteresis
    assert loop is not None and loop.faults == []
    assert np.all(loop.position_error < 2e-6) and loop.position_error.max() > 0


def test_pose_error_is_frame_free():
    a = np.array([0.1, 0.2, 0.3, 0.2, -0.1, 0.4])
    b = a + np.array([3e-6, -4e-6, 0.0, 0.0, 0.0, 0.0])
    d, ang = pose_error(a, b)
    assert d == pytest.approx(5e-6) and ang == pytest.approx(0.0, abs=1e-12)
    c = a.copy()
    c[5] += 1e-5
    assert pose_error(a, c)[1] == pytest.approx(1e-5, rel=1e-6)


def test_grid_and_bad_input(robot):
    poses = accuracy_poses(robot, 0.06, np.radians(8.0), 2)
    assert 6 <= len(poses) <= 8 + 6 + 8 and np.all(twin_can_rest(robot, poses))
    assert len(accuracy_poses(robot)) >= 20
    with pytest.raises(InputError):
        accuracy_poses(robot, 0.06, 0.1, 1)
    with pytest.raises(InputError, match="not reachable"):
        accuracy_map(robot, robot.home_pose + [1.0, 0, 0, 0, 0, 0])
    with pytest.raises(InputError, match="twin accepts"):
        accuracy_map(robot, robot.home_pose, levels=("nonsense",))
    assert "full" in twin_levels()


def test_cli_accuracy_json(tmp_path):
    result = CliRunner().invoke(app, ["accuracy", "--points", "2", "--angle-range", "0", "--settle", "0.3",
                                      "--levels", "full", "--no-hysteresis", "--workers", "1", "--json",
                                      "--plots", str(tmp_path)])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    full = data["levels"]["full"]
    assert full["max_position_um"] > 5 and full["max_angle_urad"] > 5
    assert len(data["poses_mm_deg"]) == full["poses_measured"] >= 4 and "hysteresis" not in data
    assert all((tmp_path / name).exists() for name in ("accuracy_full.png",))


def test_a_skipped_pose_is_not_a_fault():
    from hexaband.analysis.accuracy.map import TwinReading, _faults_and_skips

    nan, zero = np.full(6, np.nan), np.zeros(6, dtype=np.int64)
    readings = [TwinReading(np.zeros(6), zero, ()), TwinReading(nan, zero, ("no room beyond the pose",), True),
                TwinReading(nan, zero, ("axis 0 (band 1): BAND_SLACK (MERR 5101: band slack)",))]
    faults, skipped = _faults_and_skips(readings)
    assert faults == ["axis 0 (band 1): BAND_SLACK (MERR 5101: band slack)"] and skipped == ["no room beyond the pose"]
