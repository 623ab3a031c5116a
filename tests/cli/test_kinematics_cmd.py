"""`hexaband ik`, `fk` and `check` at the command line (mm and degrees, negative numbers as arguments)."""

from __future__ import annotations

import numpy as np
import pytest

POSE = ["10", "0", "-600", "0", "0", "-5"]


@pytest.fixture(scope="module")
def ik_data(invoke_json):
    code, data = invoke_json("ik", *POSE)
    assert code == 0
    return data


def test_ik_takes_negative_numbers_and_gives_six_lengths(ik_data):
    assert ik_data["position_mm"] == pytest.approx([10.0, 0.0, -600.0])
    assert ik_data["angles_deg"] == pytest.approx([0.0, 0.0, -5.0])
    for key in ("point_to_point_lengths_mm", "motor_lengths_mm", "counts", "free_lengths_mm", "hinge_angles_deg",
                "wrap_angles_deg"):
        assert len(ik_data[key]) == 6, key
    lengths = np.array(ik_data["point_to_point_lengths_mm"])
    assert np.all((lengths > 600.0) & (lengths < 700.0))
    assert np.all(np.abs(np.array(ik_data["motor_lengths_mm"]) - lengths) < 5.0)
    assert all(isinstance(c, int) for c in ik_data["counts"])
    assert ik_data["reachable"] is True and ik_data["violations"] == []


def test_ik_table(invoke):
    result = invoke("ik", *POSE)
    assert result.exit_code == 0 and "reachable" in result.stdout


def test_fk_of_point_to_point_lengths_returns_the_pose(invoke_json, ik_data):
    code, data = invoke_json("fk", *[repr(v) for v in ik_data["point_to_point_lengths_mm"]])
    assert code == 0 and data["converged"] is True and data["input"] == "lengths"
    assert np.max(np.abs(np.array(data["position_mm"]) - [10.0, 0.0, -600.0])) < 1e-6
    assert np.max(np.abs(np.array(data["angles_deg"]) - [0.0, 0.0, -5.0])) < 1e-6


def test_fk_of_counts_returns_the_pose_to_encoder_resolution(invoke_json, ik_data):
    code, data = invoke_json("fk", *map(str, ik_data["counts"]), "--input", "counts")
    assert code == 0 and data["converged"] is True and data["input"] == "counts" and data["level"] == "full"
    # One count is ~0.05 µm of band; the pose is good to well under a micrometre.
    assert np.max(np.abs(np.array(data["position_mm"]) - [10.0, 0.0, -600.0])) < 1e-3
    assert np.max(np.abs(np.array(data["angles_deg"]) - [0.0, 0.0, -5.0])) < 1e-3


def test_check_reachable_pose_exits_0(invoke_json):
    code, data = invoke_json("check", *POSE)
    assert code == 0 and data["reachable"] is True and data["violated"] == []


def test_check_unreachable_pose_exits_1_naming_band_force(invoke_json):
    code, data = invoke_json("check", "0", "0", "0", "30", "0", "0", "--relative")
    assert code == 1
    assert data["reachable"] is False
    assert "band_force" in data["violated"]
    assert data["angles_deg"] == pytest.approx([30.0, 0.0, 0.0])
    assert min(data["band_forces_n"]) < 1.0 and data["violations"]
